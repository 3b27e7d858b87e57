#include "core/vehicle.hpp"

#include <algorithm>
#include <cmath>

#include "core/fastmath.hpp"

namespace pfmc {

double VehicleParams::gamma_shallow_rad() const { return -std::atan(1.0 / shallow_glide_ratio); }
double VehicleParams::gamma_steep_rad() const { return -std::atan(1.0 / steep_glide_ratio); }

double wrap_angle_rad(double a_rad) {
  if (a_rad > kPi || a_rad <= -kPi) {  // the common case, already in range, skips the division
    a_rad = std::remainder(a_rad, 2.0 * kPi);
    if (a_rad <= -kPi) a_rad += 2.0 * kPi;
  }
  return a_rad;
}

VehicleLimits::VehicleLimits(const VehicleParams& vp)
    : params(&vp),
      gamma_steep_rad(vp.gamma_steep_rad()),
      gamma_shallow_rad(vp.gamma_shallow_rad()),
      tan_gamma_steep(-1.0 / vp.steep_glide_ratio),
      tan_gamma_shallow(-1.0 / vp.shallow_glide_ratio),
      max_turn_accel_mps2(kGravity_mps2 * std::tan(vp.max_bank_rad)),
      inv_response_time_s(1.0 / std::max(vp.response_time_s, 1e-9)) {}

VehicleCommand command_from_accel(const VehicleLimits& lim, const Vec2& v_ground_mps, const Vec2& u_mps2,
                                  double dt_s, const Vec2& wind_est_mps, double tan_gamma_cmd,
                                  double current_heading_rad) {
  const VehicleParams& vp = *lim.params;
  const Vec2 v_plus = v_ground_mps + u_mps2 * dt_s;
  const Vec2 a_plus = v_plus - wind_est_mps;
  const double a_h2 = a_plus.squaredNorm();
  VehicleCommand c;
  // A zero air-velocity command has no direction: hold the heading.
  c.heading_rad = a_h2 > 1e-18 ? fm::atan2(a_plus.y(), a_plus.x()) : current_heading_rad;
  const double slope = std::clamp(tan_gamma_cmd, lim.tan_gamma_steep, lim.tan_gamma_shallow);
  c.gamma_rad = fm::atan(slope);
  // |a⁺| with a⁺_z = |a⁺_xy| tan γ, under one root.
  c.airspeed_mps = std::clamp(std::sqrt(a_h2 * (1.0 + slope * slope)), vp.min_airspeed_mps, vp.max_airspeed_mps);
  return c;
}

VehicleCommand command_from_accel(const VehicleParams& vp, const Vec2& v_ground_mps, const Vec2& u_mps2,
                                  double dt_s, const Vec2& wind_est_mps, double gamma_cmd_rad,
                                  double current_heading_rad) {
  const VehicleLimits lim(vp);
  const double g = std::clamp(gamma_cmd_rad, lim.gamma_steep_rad, lim.gamma_shallow_rad);
  return command_from_accel(lim, v_ground_mps, u_mps2, dt_s, wind_est_mps, std::tan(g), current_heading_rad);
}

double turn_rate_limit_rad_s(const VehicleParams& vp, double airspeed_mps) {
  return std::min(vp.max_turn_rate_rad_s, kGravity_mps2 * std::tan(vp.max_bank_rad) / std::max(airspeed_mps, 1e-3));
}

void actuate(const VehicleLimits& lim, const VehicleCommand& cmd, double dt_s, VehicleState& s) {
  const VehicleParams& vp = *lim.params;
  // First-order response, capped by Eq. 7–8. With Δt ≥ τ the command is reached in one step.
  // Written as rates so that the usual case (Δt < τ, turn-rate rather than bank limited)
  // needs no division: the divider was the step loop's bottleneck.
  const double lag = std::min(1.0, dt_s * lim.inv_response_time_s);
  const double gain_per_s = lag < 1.0 ? lim.inv_response_time_s : 1.0 / dt_s;  // lag / Δt
  const double v = std::max(s.airspeed_mps, 1e-3);
  const double max_rate = lim.max_turn_accel_mps2 < vp.max_turn_rate_rad_s * v ? lim.max_turn_accel_mps2 / v
                                                                              : vp.max_turn_rate_rad_s;
  const double rate = std::clamp(wrap_angle_rad(cmd.heading_rad - s.heading_rad) * gain_per_s, -max_rate, max_rate);
  s.heading_rad = wrap_angle_rad(s.heading_rad + rate * dt_s);
  s.turn_rate_rad_s = rate;

  const double gl = vp.max_gamma_rate_rad_s * dt_s;
  s.gamma_rad += std::clamp((cmd.gamma_rad - s.gamma_rad) * lag, -gl, gl);
  const double vl = vp.max_airspeed_rate_mps2 * dt_s;
  s.airspeed_mps += std::clamp((cmd.airspeed_mps - s.airspeed_mps) * lag, -vl, vl);
}

void actuate(const VehicleParams& vp, const VehicleCommand& cmd, double dt_s, VehicleState& s) {
  actuate(VehicleLimits(vp), cmd, dt_s, s);
}

Vec3 air_velocity_mps(const VehicleState& s, double& horizontal_mps) {
  double sg, cg, sh, ch;
  fm::sincos(s.gamma_rad, sg, cg);
  fm::sincos(s.heading_rad, sh, ch);
  horizontal_mps = s.airspeed_mps * cg;
  return Vec3(horizontal_mps * ch, horizontal_mps * sh, s.airspeed_mps * sg);
}

Vec3 air_velocity_mps(const VehicleState& s) {
  double horizontal_mps;
  return air_velocity_mps(s, horizontal_mps);
}

Vec3 kinematics_mps(const VehicleState& s, const Vec3& wind_mps) { return air_velocity_mps(s) + wind_mps; }

double bank_from_accel_rad(const Vec2& u_mps2, double course_rad) {
  const double a_lat = -u_mps2.x() * std::sin(course_rad) + u_mps2.y() * std::cos(course_rad);
  return std::atan(a_lat / kGravity_mps2);
}

double bank_from_turn_rate_rad(double turn_rate_rad_s, double airspeed_mps) {
  return std::atan(airspeed_mps * turn_rate_rad_s / kGravity_mps2);
}

}  // namespace pfmc
