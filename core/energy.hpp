// Energy management and the guidance phases (docs/model.md §8). Only the leader
// plans; every follower flies the same plan translated by its landing offset,
// so the formation lands as a pattern.
#pragma once

#include <cstdint>

#include "core/scenario.hpp"

namespace pfmc {

enum class Phase : std::uint8_t { homing, approach, loiter, downwind, final_turn, final_leg, solo, landed };

/// The name written to trajectory.csv's `phase` column.
const char* phase_name(Phase p);

/// The leader's plan, fixed at release from the forecast (mean) wind.
struct EnergyPlan {
  Vec2 aim_m = Vec2::Zero();            ///< the leader's aim point
  Vec2 final_dir = Vec2(1.0, 0.0);      ///< unit direction flown on final (into the wind)
  Vec2 ftp_m = Vec2::Zero();            ///< final turn point: where the final leg starts
  Vec2 loiter_centre_m = Vec2::Zero();
  double final_length_m = 0.0;          ///< FTP to aim
  /// The final turn is a half circle flown in the loiter sense, ending at the
  /// FTP on the final heading: centre, radius, and the entry point where the
  /// downwind leg (parallel to final, 2R aside) joins it.
  Vec2 turn_centre_m = Vec2::Zero();
  Vec2 turn_entry_m = Vec2::Zero();
  double turn_radius_m = 0.0;
  /// Unit vector from the turn centre to the entry point.
  Vec2 turn_side = Vec2::Zero();
  /// What the plan was made for: the wind (zero below calm_wind_mps) and the
  /// planning glide's horizontal and vertical air speeds at trim [m/s].
  Vec2 wind_mps = Vec2::Zero();
  double v_h_mps = 0.0, v_z_mps = 0.0;
};

/// Time still to fly from p along the plan in phase `ph` (downwind,
/// final_turn or final_leg; 0 for others) [s]: each leg at the ground speed
/// the plan's wind gives its course at the planning glide's horizontal
/// airspeed, holding the track (ground_speed_along).
double plan_time_to_go_s(const EnergyPlan& plan, Phase ph, const Vec2& p_m, bool counterclockwise);

/// The plan with a given final heading f̂ (unit); the final length uses the
/// wind component against it.
EnergyPlan plan_energy_with_final(const EnergyParams& e, const VehicleParams& leader, const Vec2& aim_m,
                                  const Vec2& mean_wind_mps, const Vec2& final_dir);

/// plan_energy, then terrain-aware: if the final turn and final leg come
/// within min_margin_m (beyond pattern_extent_m) of a peak's widest obstacle
/// contour, the final heading is turned away from into-wind, nearest first,
/// by up to final_heading_tolerance_rad (any heading below light_wind_mps),
/// to the heading with the most room; then the loiter centre is chosen by
/// terrain_clear_loiter_centre.
EnergyPlan plan_energy_over_terrain(const EnergyParams& e, const VehicleParams& leader, const Vec2& aim_m,
                                    const Vec2& mean_wind_mps, const TerrainParams& terrain, double pattern_extent_m,
                                    double min_margin_m);

/// Moves the loiter centre off the terrain: of 16 candidates at
/// loiter_upwind_m around the aim, the one whose circle (grown by
/// pattern_extent_m, the formation's size) keeps the largest margin to every
/// peak's widest obstacle contour; the upwind candidate wins whenever its
/// margin is at least min_margin_m. The paper leaves terrain out of energy
/// management; a loiter over a mountain would be a strike. Returns the centre.
Vec2 terrain_clear_loiter_centre(const EnergyPlan& plan, const EnergyParams& e, const TerrainParams& terrain,
                                 double pattern_extent_m, double min_margin_m);

/// Ground distance still to fly from p along the plan in phase `ph` (downwind,
/// final_turn or final_leg; 0 for others) [m].
double plan_distance_to_go_m(const EnergyPlan& plan, Phase ph, const Vec2& p_m, bool counterclockwise);

/// FTP = aim − f̂·(V_h − W)·h_FA/V_z with f̂ into the wind (or the configured
/// calm-wind heading), loiter centre upwind of the aim, final turn a half
/// circle of final_turn_radius_m ending at the FTP.
EnergyPlan plan_energy(const EnergyParams& e, const VehicleParams& leader, const Vec2& aim_m,
                       const Vec2& mean_wind_mps);

/// The phase the leader starts in: homing, or approach under loiter_final.
Phase first_leader_phase(const EnergyParams& e);

/// The leader's phase machine under loiter_final (homing stays homing):
/// approach or loiter → loiter within 50 m of the loiter circle's reach;
/// → downwind once the height left is what the path left needs at the
/// planning glide; → final_turn at the turn's entry (or past it); →
/// final_leg past the turn centre on the final turn point's side, heading
/// within 45° of final. Several transitions may happen in one call.
/// x_m, v_mps: the leader's horizontal position and ground velocity.
Phase next_leader_phase(const EnergyParams& e, const EnergyPlan& plan, Phase phase, const Vec2& x_m,
                        const Vec2& v_mps, double height_above_aim_m);

/// The traction velocity (Eq. 10–11, or a loiter field of strength ω) flown
/// in `phase` by a parafoil at x_m whose pattern slot is landing_offset_m from
/// the leader's and whose own aim is aim_m: the plan translated by its offset.
Vec2 phase_traction_mps(const SvvParams& svv, const EnergyParams& e, const EnergyPlan& plan, Phase phase,
                        const Vec2& x_m, const Vec2& landing_offset_m, const Vec2& aim_m);

/// The leader's ground distance to go in `phase` [m]: before the downwind leg
/// the ground covered while descending height_above_aim_m at the planning
/// glide (ground speed over horizontal airspeed), then the plan's path left
/// (plan_distance_to_go_m), and when homing the straight line to its aim.
double leader_distance_to_go_m(const EnergyParams& e, const EnergyPlan& plan, Phase phase, const Vec2& x_m,
                               const Vec2& aim_m, double height_above_aim_m, double ground_speed_mps,
                               double horizontal_airspeed_mps);

/// Unit direction of the loiter vector field at p around centre c, radius R:
/// ∝ −(d² − R²) r̂ + 2dR t̂ (tangent at d = R, inward far away).
Vec2 loiter_direction(const Vec2& p_m, const Vec2& centre_m, double radius_m, bool counterclockwise);

/// Air-relative glide-slope command that reaches the ground `height_m` below
/// after `distance_to_go_m` of ground track: tan γ = −(h/s)·(V_ground/V_air,h),
/// so a headwind gives a shallower air-relative path. Unclamped [rad].
double glide_slope_command_rad(double height_m, double distance_to_go_m, double ground_speed_mps,
                               double horizontal_airspeed_mps);

/// The same as a slope, tan γ (no atan).
double glide_slope_command_tan(double height_m, double distance_to_go_m, double ground_speed_mps,
                               double horizontal_airspeed_mps);

}  // namespace pfmc
