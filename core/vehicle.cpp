#include "core/vehicle.hpp"

#include <algorithm>
#include <cmath>

#include "core/stages.hpp"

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

namespace {

// The scalar instantiation of core/stages.hpp's equations.
stages::VehicleConsts<double> consts_of(const VehicleLimits& lim) {
  const VehicleParams& vp = *lim.params;
  return {lim.inv_response_time_s, lim.tan_gamma_steep,      lim.tan_gamma_shallow,
          vp.min_airspeed_mps,     vp.max_airspeed_mps,      lim.max_turn_accel_mps2,
          vp.max_turn_rate_rad_s,  vp.max_gamma_rate_rad_s,  vp.max_airspeed_rate_mps2};
}

}  // namespace

VehicleCommand command_from_accel(const VehicleLimits& lim, const Vec2& v_ground_mps, const Vec2& u_mps2,
                                  double dt_s, const Vec2& wind_est_mps, double tan_gamma_cmd,
                                  double current_heading_rad) {
  const stages::Command<double> c =
      stages::command_from_accel(consts_of(lim), v_ground_mps.x(), v_ground_mps.y(), u_mps2.x(), u_mps2.y(), dt_s,
                                 wind_est_mps.x(), wind_est_mps.y(), tan_gamma_cmd, current_heading_rad);
  return {c.heading_rad, c.gamma_rad, c.airspeed_mps};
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
  stages::Attitude<double> a{s.heading_rad, s.gamma_rad, s.airspeed_mps, s.turn_rate_rad_s};
  stages::actuate(consts_of(lim), stages::Command<double>{cmd.heading_rad, cmd.gamma_rad, cmd.airspeed_mps}, dt_s, a);
  s.heading_rad = a.heading_rad;
  s.gamma_rad = a.gamma_rad;
  s.airspeed_mps = a.airspeed_mps;
  s.turn_rate_rad_s = a.turn_rate_rad_s;
}

void actuate(const VehicleParams& vp, const VehicleCommand& cmd, double dt_s, VehicleState& s) {
  actuate(VehicleLimits(vp), cmd, dt_s, s);
}

Vec3 air_velocity_mps(const VehicleState& s, double& horizontal_mps) {
  double x, y, z;
  stages::air_velocity(stages::Attitude<double>{s.heading_rad, s.gamma_rad, s.airspeed_mps, s.turn_rate_rad_s}, x, y,
                       z, horizontal_mps);
  return Vec3(x, y, z);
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

double ground_speed_along(const Vec2& d, double va_mps, const Vec2& w_mps) {
  const double along = w_mps.dot(d);
  const double cross = w_mps.x() * d.y() - w_mps.y() * d.x();
  return std::max(0.5, along + std::sqrt(std::max(0.0, va_mps * va_mps - cross * cross)));
}

}  // namespace pfmc
