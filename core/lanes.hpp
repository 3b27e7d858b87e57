#pragma once
// Stages of the step loop in SIMD lanes: actuation eight parafoils at a time
// (one per lane; a run with more than eight uses several blocks) and
// separation one pair per lane, on every vector set; and, on AVX-512 for
// formations of up to eight, the guidance (the leader's and followers'
// traction and obstacle range test), the formation's control fused with the
// actuation, and the separation events (the Kernels entries that
// are nullptr elsewhere, where simulate() runs its scalar code).
//
// The kernels are built for AVX-512 and for AVX2 (core/lanes_kernels.cpp),
// and the first two once more as the plain scalar code for other processors
// (core/lanes_scalar.cpp, "generic"); kernels() picks the widest the
// processor runs. The vector builds do each lane's IEEE operations in the
// scalar code's order, with no FMA contraction, so every set gives the scalar
// code's bits (tests/test_lanes.cpp) and a run's record does not depend on
// the machine (tests/test_reproduce.cpp runs under each).

#include <cstdint>

namespace pfmc {
struct VehicleLimits;
}

namespace pfmc::lanes {

inline constexpr int kWidth = 8;

/// Command pipeline, rate limits and air velocity (DESIGN §3, Eq. 1, 7–8):
/// command_from_accel, actuate and air_velocity_mps for eight parafoils.
struct alignas(64) ActuateBlock {
  // Per-lane constants (VehicleParams / VehicleLimits), set once per run.
  double horizon_s[kWidth];          ///< command horizon T (the response time τ) [s]
  double inv_response_time_s[kWidth];
  double tan_gamma_steep[kWidth], tan_gamma_shallow[kWidth];
  double min_airspeed_mps[kWidth], max_airspeed_mps[kWidth];
  double max_turn_accel_mps2[kWidth], max_turn_rate_rad_s[kWidth];
  double max_gamma_rate_rad_s[kWidth], max_airspeed_rate_mps2[kWidth];
  const VehicleLimits* limits[kWidth];  ///< the same as one struct, for the scalar (generic) build
  // Inputs of this step.
  std::int64_t active[kWidth];       ///< −1: airborne, 0: leave this lane untouched
  double v_x_mps[kWidth], v_y_mps[kWidth];          ///< ground velocity
  double u_x_mps2[kWidth], u_y_mps2[kWidth];        ///< commanded acceleration
  double wind_est_x_mps[kWidth], wind_est_y_mps[kWidth];
  double tan_gamma_cmd[kWidth];
  // State, updated in place on active lanes.
  double heading_rad[kWidth], gamma_rad[kWidth], airspeed_mps[kWidth], turn_rate_rad_s[kWidth];
  // Outputs on active lanes: the air velocity and its horizontal magnitude.
  double va_x_mps[kWidth], va_y_mps[kWidth], va_z_mps[kWidth], va_h_mps[kWidth];
  /// Running maximum of V |φ̇| over the run's steps [m/s²].
  double max_turn_accel_seen_mps2[kWidth];
};

/// Sets lane l's per-vehicle constants from the vehicle's limits (which
/// must outlive the block: the generic kernels read them through b.limits).
void set_vehicle(ActuateBlock& b, int l, const VehicleLimits& lim);

/// Separation (Eq. 22–23 at the predicted closest approach): for every
/// airborne pair i < j, the closest approach within the look-ahead and, inside
/// the cut-off, the push P_ik (x_i − x_k) along the horizontal direction
/// simulate() documents, summed per parafoil. Pairs are the lanes here (a
/// formation of six has fifteen), so the square roots, divisions and
/// exponentials of all pairs share a few vector instructions.
struct PairIo {
  int n_parafoils = 0;
  // Per parafoil, filled by the caller.
  const std::int64_t* active = nullptr;  ///< −1: airborne
  const double *p_x_m = nullptr, *p_y_m = nullptr, *p_z_m = nullptr;
  const double *v_x_mps = nullptr, *v_y_mps = nullptr, *v_z_mps = nullptr;
  // Per parafoil, written by the kernel.
  double *rep_x_m = nullptr, *rep_y_m = nullptr;  ///< Σ_k P_ik (x_i − x_k)
  double* nearest_sq_m2 = nullptr;                ///< squared closest approach to anyone (1e60: none in reach)
  double* scratch = nullptr;              ///< 9 · pair_lanes(n_parafoils) doubles
  std::int64_t* mask_scratch = nullptr;   ///< 2 · pair_lanes(n_parafoils) masks
};

/// Number of pair lanes: n(n−1)/2 rounded up to kWidth.
int pair_lanes(int n_parafoils);

struct PairParams {
  double cutoff_sq_m2;     ///< repulsion cut-off, squared
  double lookahead_s;      ///< closest-approach horizon T
  double lookahead_sq_s2;
};

/// Formation control (the followers' Eq. 18–21 with the limits and
/// priorities of docs/model.md, v_svv and the glide-slope command that lands
/// a follower when the leader lands; the leader's velocity term toward v_d
/// and its own glide slope), one parafoil per lane, the leader in lane 0, for
/// formations of at most kWidth while the leader flies; the actuation stage
/// follows in the same call (Kernels::control_actuate). simulate() keeps the
/// scalar code for a formation without its leader, for the other sets, and
/// as the reference these kernels must match bit for bit.
inline constexpr int kMaxInSlots = kWidth - 1;
struct ControlIo {
  int n_parafoils = 0;  ///< at most kWidth
  int n_in_slots = 0;   ///< the largest in-degree of the communication graph
  const char* airborne = nullptr;  ///< per parafoil; the airborne ones are the lanes computed,
                                   ///< and landed neighbours are left out of the consensus
  // (x, y) interleaved per parafoil, as simulate() keeps its 2-D vectors.
  const double* x_m = nullptr;
  const double* v_mps = nullptr;         ///< ground velocity
  const double* svv_mps = nullptr;       ///< SVV resultant V_i
  const double* wind_est_mps = nullptr;
  // Per parafoil.
  const double *rep_x_m = nullptr, *rep_y_m = nullptr;  ///< Σ_k P_ik (x_i − x_k)
  const double* nearest_sq_m2 = nullptr;
  const double* avoid_w = nullptr;       ///< avoidance priority a_i
  const double* trim_h_mps = nullptr;    ///< trim airspeed × cos γ_plan
  const double* height_m = nullptr;      ///< above the aim
  const double* va_h_mps = nullptr;      ///< horizontal airspeed
  const double* heading_rad = nullptr;   ///< for the direction when V_i vanishes; parafoil i's at i · heading_stride
  int heading_stride = 1;
  // In-edges slot by slot: in_from[s·kWidth + i] is parafoil i's s-th neighbour (−1: none),
  // with its weight and h_i − h_j (x then y).
  const std::int32_t* in_from = nullptr;
  const double* in_weight = nullptr;
  const double* in_offset_x_m = nullptr;
  const double* in_offset_y_m = nullptr;
};

struct ControlParams {
  double k_position_s2, max_formation_accel_mps2, lambda_s, eta_s, k_v_s, rho0;
  double separation_full_m, separation_zero_m, separation_full_sq_m2;
  double v_d_x_mps, v_d_y_mps, v_d_dot_x_mps2, v_d_dot_y_mps2;
  double lead_distance_m;         ///< the leader's distance to go s_lead
  double inv_lead_ground_speed;   ///< 1 / max(|v_lead|, 0.5) [s/m]
  // The leader is lane 0: velocity_term_mps2 toward v_d plus the obstacle
  // term, and its glide slope over lead_distance_m, or this fixed slope.
  bool leader_slope_fixed;
  double leader_tan_gamma_cmd;
};

/// The traction for the leader's phase (energy.cpp's loiter_direction or
/// svv.cpp's traction_mps) and the range test of ObstacleFinder::find, one
/// parafoil per lane (the leader in lane 0), for formations of at most
/// kWidth while the leader flies. A lane the range test cannot clear (a peak
/// within reach) is returned in the bits for the scalar obstacle search.
enum class TractionMode : std::int32_t {
  loiter,       ///< ω · loiter_direction(x − landing offset, centre, radius)
  to_offset,    ///< traction toward point + landing offset
  to_aim,       ///< traction toward the parafoil's own aim point
};
struct GuideIo {
  int n_parafoils = 0;
  const char* airborne = nullptr;     ///< only airborne lanes are sent to the search
  const double* p_m = nullptr;        ///< parafoil i's position (x, y, z) at p_m + i · p_stride
  int p_stride = 3;
  const double* land_off_m = nullptr; ///< landing offsets, (x, y) interleaved
  const double* aim_m = nullptr;      ///< aim points, interleaved
  // Per peak: centre, 1/σ, height above h0, s = sqrt(σx σy), the widest obstacle radius.
  int n_peaks = 0;
  const double *peak_x_m = nullptr, *peak_y_m = nullptr, *peak_inv_xs = nullptr, *peak_inv_ys = nullptr;
  const double *peak_height_m = nullptr, *peak_scale_m = nullptr, *peak_widest_m = nullptr;
  double* v_t_x_mps = nullptr;        ///< kWidth: the traction, written on every lane
  double* v_t_y_mps = nullptr;
};
struct GuideParams {
  TractionMode mode;
  double omega_mps;
  double point_x_m, point_y_m;        ///< loiter centre, or the point traction pulls toward
  double radius_m;
  bool counterclockwise;
  double clearance_m, base_m;         ///< TerrainParams::clearance_margin_m and base_m
  double reach_m;                     ///< the SVV buffer
};

/// The separation events on the step's new positions (simulate()'s events
/// loop), one pair per lane, for formations of at most kWidth: the smallest
/// distance of the step and the first pair at it, and the pairs that have
/// just come within the collision and near-miss distances. The pairs are
/// numbered i < j in order, 0 for (0, 1).
struct EventsIo {
  int n_parafoils = 0;
  const double* p_m = nullptr;   ///< parafoil i's position (x, y, z) at p_m + i · p_stride
  int p_stride = 3;
  const char* airborne = nullptr;
  double collision_sq_m2 = 0.0, near_miss_sq_m2 = 0.0;
  /// Bit s: pair s was within the collision (near-miss) distance at its last
  /// airborne step; carried from step to step.
  std::uint32_t in_collision = 0, in_near = 0;
  // Results of each call.
  double min_sq_m2 = 0.0;  ///< smallest squared distance over the airborne pairs (+inf: none)
  int min_pair = -1;       ///< the first pair at it
  int new_collisions = 0, new_near_misses = 0;
};

/// Where simulate() keeps the step's inputs of the actuation stage, for a
/// formation of at most kWidth in one block whose state (heading, γ, V) the
/// block itself carries from step to step.
struct ActuateSources {
  int n_parafoils = 0;
  const char* airborne = nullptr;       ///< the active lanes
  const double* v_mps = nullptr;        ///< ground velocity, (x, y) interleaved
  const double* u_mps2 = nullptr;       ///< commanded acceleration, interleaved
  const double* wind_est_mps = nullptr; ///< interleaved
  const double* tan_gamma_cmd = nullptr;
};

enum class Isa : std::uint8_t { generic, avx2, avx512 };
const char* isa_name(Isa isa);

struct Kernels {
  Isa isa;
  void (*actuate)(ActuateBlock& b, double dt_s);
  void (*pairs)(const PairIo& io, const PairParams& p);
  void (*events)(EventsIo& io);  ///< nullptr: the scalar loop in simulate()
  /// Returns the lanes that need the scalar obstacle search; nullptr: scalar guidance.
  unsigned (*guide)(const GuideIo& io, const GuideParams& p);
  /// The formation's commands (ControlIo) and then actuate on its
  /// one block with them, the commands passed in registers; nullptr: the
  /// scalar control code in simulate() and actuate.
  void (*control_actuate)(const ControlIo& io, const ControlParams& p, ActuateBlock& b, double dt_s);
  /// actuate on the block of a formation of at most kWidth, its inputs read
  /// from `src` instead of the block's input fields; nullptr: copy them in and call actuate.
  void (*actuate_from)(ActuateBlock& b, const ActuateSources& src, double dt_s);
  // The vector elementary functions on eight lanes, for the tests.
  void (*sincos)(const double* x, double* s, double* c);
  void (*atan)(const double* x, double* y);
  void (*atan2)(const double* y, const double* x, double* r);
  void (*exp)(const double* x, double* y);
};

/// The kernels for `isa`, or nullptr when this processor cannot run them.
const Kernels* kernels_for(Isa isa);

/// The widest set this processor runs, chosen once. The environment variable
/// PFMC_SIMD=generic|avx2|avx512 asks for a narrower one (for checking that
/// the results agree); a set the processor cannot run is not chosen.
const Kernels& kernels();

}  // namespace pfmc::lanes
