// Point-mass parafoil (Eq. 1), the command pipeline that turns the
// controller's acceleration into heading, flight-path and airspeed commands,
// and the rate limits of Eq. 7–8 (docs/model.md §2).
#pragma once

#include "core/scenario.hpp"

namespace pfmc {

inline constexpr double kGravity_mps2 = 9.80665;
inline constexpr double kPi = 3.14159265358979323846;

/// Wraps an angle to (−π, π] [rad].
double wrap_angle_rad(double a_rad);

struct VehicleState {
  Vec3 p_m = Vec3::Zero();
  double heading_rad = 0.0;
  double gamma_rad = 0.0;
  double airspeed_mps = 0.0;
  double turn_rate_rad_s = 0.0;  ///< φ̇ of the last step, for the bank angle
};

struct VehicleCommand {
  double heading_rad = 0.0;
  double gamma_rad = 0.0;
  double airspeed_mps = 0.0;
};

/// Per-vehicle constants derived once from VehicleParams, so that the step
/// loop needs no atan or tan for its limits.
struct VehicleLimits {
  explicit VehicleLimits(const VehicleParams& vp);
  const VehicleParams* params;
  double gamma_steep_rad, gamma_shallow_rad;   ///< flight-path range
  double tan_gamma_steep, tan_gamma_shallow;   ///< the same as slopes (negative)
  double max_turn_accel_mps2;                  ///< g tan(bank_max): V φ̇ may not exceed it
  double inv_response_time_s;                  ///< 1/τ [1/s], so that actuate() multiplies
};

/// Steps 1–3 of docs/model.md §2. v⁺ = v + u·T, a⁺ = v⁺ − ŵ (horizontal), with T
/// the command horizon (pfmc passes the vehicle's response time τ, so that
/// the lagged vehicle realises v̇ ≈ u, the double integrator of Eq. 3); the
/// vertical channel is the glide-slope command `gamma_cmd_rad`, so
/// a⁺_z = |a⁺_xy| tan γ_cmd. Heading = atan2(a⁺_y, a⁺_x); flight-path angle
/// clamped to [γ_steep, γ_shallow]; airspeed |a⁺| clamped to [V_min, V_max].
VehicleCommand command_from_accel(const VehicleParams& vp, const Vec2& v_ground_mps,
                                  const Vec2& u_mps2, double dt_s, const Vec2& wind_est_mps,
                                  double gamma_cmd_rad, double current_heading_rad);

/// The same with the vertical command given as a slope tan γ_cmd (< 0 descends).
VehicleCommand command_from_accel(const VehicleLimits& lim, const Vec2& v_ground_mps, const Vec2& u_mps2,
                                  double dt_s, const Vec2& wind_est_mps, double tan_gamma_cmd,
                                  double current_heading_rad);

/// The turn-rate limit in force at airspeed V: min(φ̇_max, g tan(bank_max)/V) [rad/s].
/// (A steady coordinated turn on a descending path: m V cos γ χ̇ = L sin μ and
/// L cos μ = m g cos γ give χ̇ = g tan μ / V, whatever γ.)
double turn_rate_limit_rad_s(const VehicleParams& vp, double airspeed_mps);

/// Eq. 7–8: heading, flight-path angle and airspeed each follow their command
/// as a first-order lag of response_time_s τ (ẋ = (x_cmd − x)/τ), never faster
/// than the rate limits.
void actuate(const VehicleParams& vp, const VehicleCommand& cmd, double dt_s, VehicleState& s);

/// The same with precomputed limits.
void actuate(const VehicleLimits& lim, const VehicleCommand& cmd, double dt_s, VehicleState& s);

/// Eq. 1: ṗ = (V cos γ cos φ + w_x, V cos γ sin φ + w_y, V sin γ + w_z) [m/s].
Vec3 kinematics_mps(const VehicleState& s, const Vec3& wind_mps);

/// The air-relative part of Eq. 1, (V cos γ cos φ, V cos γ sin φ, V sin γ) [m/s].
Vec3 air_velocity_mps(const VehicleState& s);

/// The same, also giving its horizontal magnitude V cos γ [m/s] (no square root needed).
Vec3 air_velocity_mps(const VehicleState& s, double& horizontal_mps);

/// Eq. 4: bank angle that flies the lateral part of u at course χ,
/// tan μ = (−u_x sin χ + u_y cos χ) / g [rad].
double bank_from_accel_rad(const Vec2& u_mps2, double course_rad);

/// Bank angle of a coordinated turn at rate φ̇ and airspeed V: tan μ = V φ̇ / g [rad].
double bank_from_turn_rate_rad(double turn_rate_rad_s, double airspeed_mps);

/// Ground speed achievable along unit direction d at horizontal airspeed va in
/// wind w, crabbing to hold the course: w·d + sqrt(va² − (w·n)²), n ⟂ d.
/// Never below a crawl (0.5 m/s) [m/s].
double ground_speed_along(const Vec2& d, double va_mps, const Vec2& w_mps);

}  // namespace pfmc
