#pragma once
// The step loop's vector stages: the actuation (command pipeline, Eq. 7–8,
// the air velocity of Eq. 1) one parafoil per lane, and the separation push
// (Eq. 22–23) one pair per lane. Their equations are written once, in
// core/stages.hpp; core/lanes_kernels.cpp instantiates them once per
// instruction set: with a double (`generic`, any x86-64), with four lanes
// (AVX2) and with eight (AVX-512). Every instantiation gives the bits of the
// generic one (tests/test_lanes.cpp), so a record does not depend on the
// processor. The caller picks the set (simulate()'s `isa`); nothing in core
// reads the environment.
//
// The arrays are structure-of-arrays, each padded to a multiple of kWidth
// parafoils (or pairs), so that any set's widest load stays in bounds.

#include <cstdint>

namespace pfmc::lanes {

/// Every array a kernel reads is padded to a multiple of this many entries.
inline constexpr int kWidth = 8;
/// n rounded up to a multiple of kWidth.
inline constexpr int padded(int n) { return (n + kWidth - 1) / kWidth * kWidth; }

/// Actuation of n parafoils: the per-vehicle constants (VehicleLimits), this
/// step's inputs, and the attitude state, updated in place where `active`.
struct ActuateIo {
  int n_parafoils = 0;
  const std::int64_t* active = nullptr;  ///< −1: airborne, 0: leave this parafoil untouched
  // Per vehicle, fixed for the run.
  const double *horizon_s = nullptr;     ///< command horizon T (the response time τ) [s]
  const double *inv_response_time_s = nullptr;
  const double *tan_gamma_steep = nullptr, *tan_gamma_shallow = nullptr;
  const double *min_airspeed_mps = nullptr, *max_airspeed_mps = nullptr;
  const double *max_turn_accel_mps2 = nullptr, *max_turn_rate_rad_s = nullptr;
  const double *max_gamma_rate_rad_s = nullptr, *max_airspeed_rate_mps2 = nullptr;
  // Inputs of this step.
  const double *v_x_mps = nullptr, *v_y_mps = nullptr;        ///< ground velocity
  const double *u_x_mps2 = nullptr, *u_y_mps2 = nullptr;      ///< commanded acceleration
  const double *wind_est_x_mps = nullptr, *wind_est_y_mps = nullptr;
  const double* tan_gamma_cmd = nullptr;
  // State, updated in place.
  double *heading_rad = nullptr, *gamma_rad = nullptr, *airspeed_mps = nullptr, *turn_rate_rad_s = nullptr;
  double *va_x_mps = nullptr, *va_y_mps = nullptr, *va_z_mps = nullptr;  ///< air velocity
  double* va_h_mps = nullptr;                                              ///< its horizontal magnitude
  double* max_turn_accel_seen_mps2 = nullptr;  ///< running maximum of V |φ̇| [m/s²]
};

struct PairParams {
  double cutoff_sq_m2;     ///< repulsion cut-off, squared
  double lookahead_s;      ///< closest-approach horizon T
  double lookahead_sq_s2;
};

/// Separation: for each listed pair (i < j, in increasing (i, j) order, both
/// airborne where `active`), the closest approach within the look-ahead and,
/// inside the cut-off, the push P_ik (x_i − x_k), summed per parafoil in the
/// list's order. Pairs left out of the list must be out of reach: the
/// caller's neighbour search (simulate.cpp) only drops pairs the push itself
/// would reject, so the sums do not depend on it.
struct PairIo {
  int n_parafoils = 0;
  const std::int64_t* active = nullptr;  ///< per parafoil, −1: airborne
  const double *p_x_m = nullptr, *p_y_m = nullptr, *p_z_m = nullptr;
  const double *v_x_mps = nullptr, *v_y_mps = nullptr, *v_z_mps = nullptr;
  int n_pairs = 0;
  const std::int32_t *first = nullptr, *second = nullptr;  ///< the pairs
  double* scratch = nullptr;             ///< 9 · padded(n_pairs) doubles
  std::int64_t* mask_scratch = nullptr;  ///< 2 · padded(n_pairs)
  // Per parafoil, written.
  double *rep_x_m = nullptr, *rep_y_m = nullptr;  ///< Σ_k P_ik (x_i − x_k)
  double* nearest_sq_m2 = nullptr;                ///< squared closest approach to anyone in reach (1e60: none)
};

/// A gust field's random Fourier modes (n_modes, a multiple of kWidth; the
/// padding has zero amplitudes) summed at each of n_points points of the air
/// frame at time t_s. Mode m goes to partial sum m mod kWidth on every set,
/// and the partial sums are added in order, so the bits do not depend on it.
struct GustModesIo {
  int n_modes = 0;
  const double *k_x = nullptr, *k_y = nullptr, *k_z = nullptr;  ///< wavevectors [rad/m]
  const double* omega = nullptr;                              ///< each mode's own frequency [rad/s]
  const double *a_x = nullptr, *a_y = nullptr, *a_z = nullptr;  ///< cosine amplitudes [m/s]
  const double *b_x = nullptr, *b_y = nullptr, *b_z = nullptr;  ///< sine amplitudes [m/s]
  int n_points = 0;
  const double *x_m = nullptr, *y_m = nullptr, *z_m = nullptr;
  double t_s = 0.0;
  double *u_mps = nullptr, *v_mps = nullptr, *w_mps = nullptr;  ///< per point, written
};

enum class Isa : std::uint8_t { generic, avx2, avx512 };
const char* isa_name(Isa isa);
/// The set named `name` ("generic", "avx2", "avx512"); false for any other name.
bool parse_isa(const char* name, Isa& out);

struct Kernels {
  Isa isa;
  int lanes;  ///< doubles per vector register (1 for generic)
  void (*actuate)(const ActuateIo& io, double dt_s);
  void (*pairs)(const PairIo& io, const PairParams& p);
  void (*gust_modes)(const GustModesIo& io);
  // The elementary functions on kWidth values, for the tests.
  void (*sincos)(const double* x, double* s, double* c);
  void (*atan)(const double* x, double* y);
  void (*atan2)(const double* y, const double* x, double* r);
  void (*exp)(const double* x, double* y);
};

/// The kernels for `isa`, or nullptr when this processor cannot run them.
const Kernels* kernels_for(Isa isa);

/// The widest set this processor runs.
Isa widest_isa();

/// kernels_for(isa) when this processor runs it, else the widest it does.
const Kernels& kernels(Isa isa);

}  // namespace pfmc::lanes
