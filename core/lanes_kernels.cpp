// The lane kernels of core/lanes.hpp. This file is compiled once per
// instruction set (core/CMakeLists.txt), with PFMC_LANES_ISA naming the set;
// it includes nothing that defines inline functions other than core/simd.hpp's
// internal ones, so no code built for a wider set can leak into baseline code.
// Each kernel mirrors its scalar original line by line (the comments name it).
#include "core/lanes.hpp"
#include "core/simd.hpp"

#ifndef PFMC_LANES_ISA
#error "PFMC_LANES_ISA must name the instruction set (generic, avx2, avx512)"
#endif

namespace pfmc {
double wrap_angle_rad(double a_rad);  // core/vehicle.cpp
}

namespace pfmc::lanes::PFMC_LANES_ISA {
namespace {

using simd::vd;
using simd::vl;
using simd::load;
using simd::splat;
using simd::select;

constexpr double kPi = 3.14159265358979323846;

/// wrap_angle_rad: the common case is already in (−π, π]; the rest goes lane by lane.
PFMC_SIMD_INLINE vd wrap_angle(vd a) {
  const vl out = (a > kPi) | (a <= -kPi);
  if (simd::any(out)) {
    for (int l = 0; l < simd::kLanes; ++l)
      if (out[l]) a[l] = pfmc::wrap_angle_rad(a[l]);
  }
  return a;
}

PFMC_SIMD_INLINE void store_where(double* p, vl m, vd v) { simd::store(p, select(m, v, load(p))); }

void actuate(ActuateBlock& b, double dt_s) {
  vl active;
  std::memcpy(&active, b.active, sizeof active);
  const vd heading = load(b.heading_rad), gamma = load(b.gamma_rad), airspeed = load(b.airspeed_mps);

  // command_from_accel (core/vehicle.cpp).
  const vd horizon = load(b.horizon_s);
  const vd a_x = (load(b.v_x_mps) + load(b.u_x_mps2) * horizon) - load(b.wind_est_x_mps);
  const vd a_y = (load(b.v_y_mps) + load(b.u_y_mps2) * horizon) - load(b.wind_est_y_mps);
  const vd a_h2 = a_x * a_x + a_y * a_y;
  const vd heading_cmd = select(a_h2 > 1e-18, simd::atan2(a_y, a_x), heading);
  const vd slope = simd::clamp(load(b.tan_gamma_cmd), load(b.tan_gamma_steep), load(b.tan_gamma_shallow));
  const vd gamma_cmd = simd::atan(slope);
  const vd airspeed_cmd = simd::clamp(simd::sqrt(a_h2 * (1.0 + slope * slope)), load(b.min_airspeed_mps),
                                      load(b.max_airspeed_mps));

  // actuate (core/vehicle.cpp).
  const vd inv_tau = load(b.inv_response_time_s);
  const vd lag = simd::min(splat(1.0), dt_s * inv_tau);
  const vd gain_per_s = select(lag < 1.0, inv_tau, splat(1.0 / dt_s));
  const vd v = simd::max(airspeed, splat(1e-3));
  const vd max_accel = load(b.max_turn_accel_mps2), max_turn = load(b.max_turn_rate_rad_s);
  const vd max_rate = select(max_accel < max_turn * v, max_accel / v, max_turn);
  const vd rate = simd::clamp(wrap_angle(heading_cmd - heading) * gain_per_s, -max_rate, max_rate);
  const vd heading_new = wrap_angle(heading + rate * dt_s);
  const vd gl = load(b.max_gamma_rate_rad_s) * dt_s;
  const vd gamma_new = gamma + simd::clamp((gamma_cmd - gamma) * lag, -gl, gl);
  const vd vlim = load(b.max_airspeed_rate_mps2) * dt_s;
  const vd airspeed_new = airspeed + simd::clamp((airspeed_cmd - airspeed) * lag, -vlim, vlim);

  // air_velocity_mps (core/vehicle.cpp) and the bank-angle statistic of simulate().
  vd sg, cg, sh, ch;
  simd::sincos(gamma_new, sg, cg);
  simd::sincos(heading_new, sh, ch);
  const vd horizontal = airspeed_new * cg;

  store_where(b.heading_rad, active, heading_new);
  store_where(b.gamma_rad, active, gamma_new);
  store_where(b.airspeed_mps, active, airspeed_new);
  store_where(b.turn_rate_rad_s, active, rate);
  store_where(b.va_x_mps, active, horizontal * ch);
  store_where(b.va_y_mps, active, horizontal * sh);
  store_where(b.va_z_mps, active, airspeed_new * sg);
  store_where(b.va_h_mps, active, horizontal);
  store_where(b.max_turn_accel_seen_mps2, active,
              simd::max(load(b.max_turn_accel_seen_mps2), simd::abs(rate) * airspeed_new));
}

void sincos8(const double* x, double* s, double* c) {
  vd vs, vc;
  simd::sincos(load(x), vs, vc);
  simd::store(s, vs);
  simd::store(c, vc);
}
void atan8(const double* x, double* y) { simd::store(y, simd::atan(load(x))); }
void atan2_8(const double* y, const double* x, double* r) { simd::store(r, simd::atan2(load(y), load(x))); }
void exp8(const double* x, double* y) { simd::store(y, simd::exp(load(x))); }

}  // namespace

extern const Kernels kKernels;
const Kernels kKernels{Isa::PFMC_LANES_ISA, &actuate, &sincos8, &atan8, &atan2_8, &exp8};

}  // namespace pfmc::lanes::PFMC_LANES_ISA
