#pragma once
// The equations of the step loop's vector stages, each written once over
// core/lane.hpp's number type V: a double for the scalar API (core/vehicle.cpp,
// core/formation.cpp call these with V = double) and a register of parafoils
// or pairs in core/lanes_kernels.cpp. Nothing here includes Eigen or any
// other header with inline functions of its own: the lane kernels' files,
// built for wider instruction sets, include this.

#include "core/fastmath.hpp"
#include "core/kernel_constants.hpp"
#include "core/lane.hpp"

namespace pfmc {
double wrap_angle_rad(double a_rad);  // core/vehicle.cpp
}

namespace pfmc::stages {
PFMC_ISA_NAMESPACE {

using lane::select;
using lane::splat;

inline constexpr double kPi = 3.14159265358979323846;

/// The per-vehicle constants of the command pipeline and Eq. 7–8 (VehicleLimits).
template <class V>
struct VehicleConsts {
  V inv_response_time_s;                    ///< 1/τ [1/s]
  V tan_gamma_steep, tan_gamma_shallow;     ///< flight-path range as slopes (negative)
  V min_airspeed_mps, max_airspeed_mps;
  V max_turn_accel_mps2;                    ///< g tan(bank_max) [m/s²]
  V max_turn_rate_rad_s, max_gamma_rate_rad_s, max_airspeed_rate_mps2;
};

template <class V>
struct Command {
  V heading_rad, gamma_rad, airspeed_mps;
};

/// Heading, flight-path angle, airspeed and the last step's turn rate.
template <class V>
struct Attitude {
  V heading_rad, gamma_rad, airspeed_mps, turn_rate_rad_s;
};

/// wrap_angle_rad: the common case is already in (−π, π]; the rest goes lane by lane.
template <class V>
PFMC_LANE_INLINE V wrap_angle(V a) {
  if (const unsigned out = lane::mask_bits((a > kPi) | (a <= -kPi))) [[unlikely]]
    return lane::per_lane(out, a, a, [](double x) { return pfmc::wrap_angle_rad(x); });
  return a;
}

/// The command pipeline (docs/model.md §3, steps 1–3): v⁺ = v + u·T,
/// a⁺ = v⁺ − ŵ; heading atan2(a⁺), flight-path angle atan of the slope command
/// clamped to the vehicle's range, airspeed |a⁺| with a⁺_z = |a⁺_xy| tan γ,
/// clamped. A zero air-velocity command has no direction: the heading is held.
template <class V>
PFMC_LANE_INLINE Command<V> command_from_accel(const VehicleConsts<V>& k, V v_x, V v_y, V u_x, V u_y, V horizon_s,
                                               V w_x, V w_y, V tan_gamma_cmd, V heading_rad) {
  const V a_x = (v_x + u_x * horizon_s) - w_x;
  const V a_y = (v_y + u_y * horizon_s) - w_y;
  const V a_h2 = a_x * a_x + a_y * a_y;
  Command<V> c;
  c.heading_rad = lane::choose(a_h2 > 1e-18, [&] { return fm::atan2(a_y, a_x); }, [&] { return heading_rad; });
  const V slope = lane::clamp(tan_gamma_cmd, k.tan_gamma_steep, k.tan_gamma_shallow);
  c.gamma_rad = fm::atan(slope);
  c.airspeed_mps = lane::clamp(lane::sqrt(a_h2 * (1.0 + slope * slope)), k.min_airspeed_mps, k.max_airspeed_mps);
  return c;
}

/// Eq. 7–8: each channel follows its command as a first-order lag of τ, never
/// faster than its rate limit (the turn rate also by the bank limit,
/// g tan μ_max / V). Written with rates so that the usual case (Δt < τ, turn
/// rate rather than bank limited) needs no division.
template <class V>
PFMC_LANE_INLINE void actuate(const VehicleConsts<V>& k, const Command<V>& cmd, double dt_s, Attitude<V>& s) {
  const V lag = lane::min(splat<V>(1.0), dt_s * k.inv_response_time_s);
  const V gain_per_s = select(lag < 1.0, k.inv_response_time_s, splat<V>(1.0 / dt_s));  // lag / Δt
  const V v = lane::max(s.airspeed_mps, splat<V>(1e-3));
  const V max_rate = lane::choose(k.max_turn_accel_mps2 < k.max_turn_rate_rad_s * v,
                                  [&] { return V(k.max_turn_accel_mps2 / v); }, [&] { return k.max_turn_rate_rad_s; });
  const V rate = lane::clamp(wrap_angle(cmd.heading_rad - s.heading_rad) * gain_per_s, -max_rate, max_rate);
  s.heading_rad = wrap_angle(s.heading_rad + rate * dt_s);
  s.turn_rate_rad_s = rate;
  const V gl = k.max_gamma_rate_rad_s * dt_s;
  s.gamma_rad = s.gamma_rad + lane::clamp((cmd.gamma_rad - s.gamma_rad) * lag, -gl, gl);
  const V vlim = k.max_airspeed_rate_mps2 * dt_s;
  s.airspeed_mps = s.airspeed_mps + lane::clamp((cmd.airspeed_mps - s.airspeed_mps) * lag, -vlim, vlim);
}

/// The air-relative part of Eq. 1, (V cos γ cos φ, V cos γ sin φ, V sin γ),
/// and its horizontal magnitude V cos γ [m/s].
template <class V>
PFMC_LANE_INLINE void air_velocity(const Attitude<V>& s, V& x_mps, V& y_mps, V& z_mps, V& horizontal_mps) {
  V sg, cg, sh, ch;
  fm::sincos(s.gamma_rad, sg, cg);
  fm::sincos(s.heading_rad, sh, ch);
  horizontal_mps = s.airspeed_mps * cg;
  x_mps = horizontal_mps * ch;
  y_mps = horizontal_mps * sh;
  z_mps = s.airspeed_mps * sg;
}

/// Eq. 23's weight P(d) = a e^{−b d} of a neighbour at distance d [m].
template <class V>
PFMC_LANE_INLINE V repulsion_weight(V distance_m) {
  return kRepulsionScale * fm::exp(distance_m * kRepulsionExponent_per_m);
}

/// One pair's separation push (Eq. 22–23 at the predicted closest approach).
template <class V>
struct Push {
  V w_x, w_y;                ///< P(d*) d* ĥ, the push on the first of the pair [m]; 0 outside the cut-off
  V near_sq;                 ///< squared closest approach within the look-ahead where in reach, else 1e60 [m²]
  lane::Mask<V> close;       ///< within the cut-off
};

struct PushParams {
  double cutoff_sq_m2;     ///< repulsion cut-off, squared
  double lookahead_s;      ///< closest-approach horizon T
  double lookahead_sq_s2;
};

/// Whether a pair at squared distance dp2 closing at squared speed dv2 stays
/// outside the cut-off for the whole look-ahead: |dp| > c + |dv| T, squared
/// twice (both sides are non-negative) so that no root is taken. A pair it
/// rejects adds nothing, so the neighbour search (core/step.cpp) may leave
/// out any pair beyond its looser bound.
template <class V>
PFMC_LANE_INLINE auto out_of_reach(V dp2, V dv2, const PushParams& prm) {
  const double reach = 4.0 * prm.cutoff_sq_m2 * prm.lookahead_sq_s2;
  const V excess = (dp2 - prm.cutoff_sq_m2) - dv2 * prm.lookahead_sq_s2;
  return (excess > 0.0) & (excess * excess > reach * dv2);
}

/// For a pair with relative position p and velocity q (first minus second),
/// valid where `m`: the closest approach within the look-ahead and, inside
/// the cut-off, the push along the horizontal direction at closest approach
/// (else of now, else across the relative velocity, else a fixed one).
template <class V>
PFMC_LANE_INLINE Push<V> push(lane::Mask<V> m, V px, V py, V pz, V qx, V qy, V qz, const PushParams& prm) {
  const V dp2 = (px * px + py * py) + pz * pz, dv2 = (qx * qx + qy * qy) + qz * qz;
  m = lane::Mask<V>(m & !out_of_reach(dp2, dv2, prm));
  if (!lane::any(m)) return Push<V>{V{}, V{}, splat<V>(1e60), m};  // what the lines below would give
  const V dot = (px * qx + py * qy) + pz * qz;
  const V tstar = select(dv2 > 1e-12, lane::clamp(-dot / dv2, V{}, splat<V>(prm.lookahead_s)), V{});
  const V sx = px + qx * tstar, sy = py + qy * tstar, sz = pz + qz * tstar;
  const V d2 = (sx * sx + sy * sy) + sz * sz;
  Push<V> out{V{}, V{}, select(m, d2, splat<V>(1e60)), lane::Mask<V>(m & !(d2 > prm.cutoff_sq_m2))};
  if (!lane::any(out.close)) return out;
  V hx = sx, hy = sy;
  const auto m1 = (hx * hx + hy * hy) < 0.25;
  hx = select(m1, px, hx);
  hy = select(m1, py, hy);
  const auto m2 = (hx * hx + hy * hy) < 0.25;
  hx = select(m2, -qy, hx);
  hy = select(m2, qx, hy);
  V h2 = hx * hx + hy * hy;
  const auto m3 = h2 < 1e-12;
  hx = select(m3, splat<V>(1.0), hx);
  hy = select(m3, V{}, hy);
  h2 = select(m3, splat<V>(1.0), h2);
  const V d = lane::sqrt(d2);
  const V coef = repulsion_weight(d) * d / lane::sqrt(h2);
  out.w_x = coef * hx;
  out.w_y = coef * hy;
  return out;
}

/// One register of a gust field's random Fourier modes at one point
/// (docs/model.md §9): phase θ = k·x − ω t, and a cos θ + b sin θ added to
/// the velocity sums (u, v, w).
template <class V>
PFMC_LANE_INLINE void gust_modes(V kx, V ky, V kz, V omega, V ax, V ay, V az, V bx, V by, V bz, V x, V y, V z, V t,
                                 V& u, V& v, V& w) {
  const V theta = ((kx * x + ky * y) + kz * z) - omega * t;
  V s, c;
  fm::sincos(theta, s, c);
  u = u + (ax * c + bx * s);
  v = v + (ay * c + by * s);
  w = w + (az * c + bz * s);
}

}  // PFMC_ISA_NAMESPACE
}  // namespace pfmc::stages
