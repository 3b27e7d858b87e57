#include "core/energy.hpp"
#include "core/terrain.hpp"
#include "core/svv.hpp"
#include "core/vehicle.hpp"

#include <algorithm>
#include <cmath>

namespace pfmc {
namespace {
constexpr double kPlanPi = 3.14159265358979323846;
}

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::homing: return "homing";
    case Phase::approach: return "approach";
    case Phase::loiter: return "loiter";
    case Phase::downwind: return "downwind";
    case Phase::final_turn: return "final_turn";
    case Phase::final_leg: return "final";
    case Phase::solo: return "solo";
    case Phase::landed: return "landed";
  }
  return "unknown";
}

EnergyPlan plan_energy_with_final(const EnergyParams& e, const VehicleParams& leader, const Vec2& aim_m,
                                  const Vec2& mean_wind_mps, const Vec2& final_dir) {
  EnergyPlan p;
  p.aim_m = aim_m;
  p.final_dir = final_dir;
  const double gamma = std::atan(1.0 / e.planning_glide_ratio);
  const double v_h = leader.trim_airspeed_mps * std::cos(gamma);
  const double v_z = leader.trim_airspeed_mps * std::sin(gamma);
  p.wind_mps = mean_wind_mps;
  p.v_h_mps = v_h;
  p.v_z_mps = v_z;
  const double headwind = -mean_wind_mps.dot(final_dir);  // the wind component against the final heading
  p.final_length_m = std::max(20.0, (v_h - headwind) * e.final_gate_height_m / v_z);
  p.ftp_m = aim_m - p.final_dir * p.final_length_m;
  p.loiter_centre_m = aim_m + p.final_dir * e.loiter_upwind_m;
  // Turning in the loiter sense and ending on +f̂ at the FTP puts the centre on
  // the inside of the turn, i.e. to that side of the final heading.
  const Vec2 left(-p.final_dir.y(), p.final_dir.x());
  p.turn_side = e.loiter_counterclockwise ? left : Vec2(-left);
  p.turn_radius_m = e.final_turn_radius_m;
  p.turn_centre_m = p.ftp_m + p.turn_side * p.turn_radius_m;
  p.turn_entry_m = p.turn_centre_m + p.turn_side * p.turn_radius_m;
  return p;
}

EnergyPlan plan_energy(const EnergyParams& e, const VehicleParams& leader, const Vec2& aim_m,
                       const Vec2& mean_wind_mps) {
  const double w = mean_wind_mps.norm();
  const Vec2 f = w > e.calm_wind_mps ? Vec2(-mean_wind_mps / w)
                                     : Vec2(std::cos(e.final_heading_rad), std::sin(e.final_heading_rad));
  return plan_energy_with_final(e, leader, aim_m, w > e.calm_wind_mps ? mean_wind_mps : Vec2(Vec2::Zero()), f);
}

namespace {
/// Clearance of a point from every peak's widest obstacle contour, less `extent` [m].
double terrain_margin_m(const TerrainParams& terrain, const Vec2& c, double extent_m) {
  double m = 1e30;
  for (const Peak& pk : terrain.peaks)
    m = std::min(m, (c - Vec2(pk.x_m, pk.y_m)).norm() - widest_obstacle_radius_m(terrain, pk) - extent_m);
  return m;
}
}  // namespace

EnergyPlan plan_energy_over_terrain(const EnergyParams& e, const VehicleParams& leader, const Vec2& aim_m,
                                    const Vec2& mean_wind_mps, const TerrainParams& terrain, double pattern_extent_m,
                                    double min_margin_m) {
  const EnergyPlan nominal = plan_energy(e, leader, aim_m, mean_wind_mps);
  const double w = mean_wind_mps.norm();
  const Vec2 wind = w > e.calm_wind_mps ? mean_wind_mps : Vec2(Vec2::Zero());
  // Light wind: any final heading will do; otherwise stay within the tolerance of into-wind.
  const double tolerance = w < e.light_wind_mps ? kPlanPi : e.final_heading_tolerance_rad;
  auto final_margin = [&](const EnergyPlan& p) {
    double m = 1e30;
    for (const Vec2& q : {p.ftp_m, p.turn_entry_m, p.turn_centre_m, Vec2(0.5 * (p.ftp_m + p.aim_m)), p.aim_m})
      m = std::min(m, terrain_margin_m(terrain, q, pattern_extent_m + (q == p.turn_centre_m ? p.turn_radius_m : 0.0)));
    return m;
  };
  EnergyPlan best = nominal;
  double best_m = final_margin(nominal);
  if (best_m < min_margin_m) {
    const double a0 = std::atan2(nominal.final_dir.y(), nominal.final_dir.x());
    for (int k = 1; k < 24; ++k) {
      const double da = (k % 2 ? 1.0 : -1.0) * ((k + 1) / 2) * (2.0 * kPlanPi / 24.0);  // nearest first, alternating
      if (std::abs(da) > tolerance + 1e-9) continue;
      const EnergyPlan p = plan_energy_with_final(e, leader, aim_m, wind, Vec2(std::cos(a0 + da), std::sin(a0 + da)));
      const double m = final_margin(p);
      if (m > best_m) {
        best = p;
        best_m = m;
      }
      if (best_m >= min_margin_m) break;
    }
  }
  best.loiter_centre_m = terrain_clear_loiter_centre(best, e, terrain, pattern_extent_m, min_margin_m);
  return best;
}

Vec2 terrain_clear_loiter_centre(const EnergyPlan& plan, const EnergyParams& e, const TerrainParams& terrain,
                                 double pattern_extent_m, double min_margin_m) {
  auto margin = [&](const Vec2& c) { return terrain_margin_m(terrain, c, e.loiter_radius_m + pattern_extent_m); };
  const Vec2 upwind = plan.aim_m + plan.final_dir * e.loiter_upwind_m;
  if (margin(upwind) >= min_margin_m) return upwind;
  Vec2 best = upwind;
  double best_m = margin(upwind);
  const double a0 = std::atan2(plan.final_dir.y(), plan.final_dir.x());
  for (int k = 1; k < 16; ++k) {
    // Alternate sides of upwind, nearest first, so ties keep the loiter upwind.
    const double a = a0 + (k % 2 ? 1.0 : -1.0) * ((k + 1) / 2) * (2.0 * kPlanPi / 16.0);
    const Vec2 c = plan.aim_m + e.loiter_upwind_m * Vec2(std::cos(a), std::sin(a));
    const double m = margin(c);
    if (m > best_m) {
      best_m = m;
      best = c;
    }
  }
  return best;
}

namespace {
/// Angle still to turn in the final turn from p's radial to the FTP radial
/// (−side), in the turn sense [rad]; 0 just past the FTP.
double final_turn_left_rad(const EnergyPlan& plan, const Vec2& p_m, bool counterclockwise) {
  const Vec2 r = p_m - plan.turn_centre_m;
  const Vec2 end = -plan.turn_side;
  double a = std::atan2(r.x() * end.y() - r.y() * end.x(), r.dot(end));
  if (!counterclockwise) a = -a;
  if (a < 0.0) a += 2.0 * kPlanPi;
  return a > 1.5 * kPlanPi ? 0.0 : a;
}

/// The straight leg from p to q at its ground speed in the plan's wind [s].
double leg_time_s(const EnergyPlan& plan, const Vec2& p_m, const Vec2& q_m) {
  const Vec2 leg = q_m - p_m;
  const double d = leg.norm();
  return d > 1e-9 ? d / ground_speed_along(leg / d, plan.v_h_mps, plan.wind_mps) : 0.0;
}
}  // namespace

double plan_distance_to_go_m(const EnergyPlan& plan, Phase ph, const Vec2& p_m, bool counterclockwise) {
  const double half_turn = kPlanPi * plan.turn_radius_m;
  switch (ph) {
    case Phase::downwind: return (p_m - plan.turn_entry_m).norm() + half_turn + plan.final_length_m;
    case Phase::final_turn:
      return final_turn_left_rad(plan, p_m, counterclockwise) * plan.turn_radius_m + plan.final_length_m;
    case Phase::final_leg: return (p_m - plan.aim_m).norm();
    default: return 0.0;
  }
}

double plan_time_to_go_s(const EnergyPlan& plan, Phase ph, const Vec2& p_m, bool counterclockwise) {
  const double v_h = plan.v_h_mps;
  const Vec2& w = plan.wind_mps;
  const double t_final = plan.final_length_m / ground_speed_along(plan.final_dir, v_h, w);
  // The rest of the half turn from the radial angle a0 still to turn a:
  // eight pieces, each at the ground speed of its mid-course.
  auto turn_time = [&](const Vec2& radial, double a) {
    if (!(a > 0.0)) return 0.0;
    const double sense = counterclockwise ? 1.0 : -1.0;
    double t = 0.0;
    for (int k = 0; k < 8; ++k) {
      const double ang = sense * (k + 0.5) * a / 8.0;
      const Vec2 r(std::cos(ang) * radial.x() - std::sin(ang) * radial.y(),
                   std::sin(ang) * radial.x() + std::cos(ang) * radial.y());
      const Vec2 course = counterclockwise ? Vec2(-r.y(), r.x()) : Vec2(r.y(), -r.x());
      t += (a / 8.0) * plan.turn_radius_m / ground_speed_along(course, v_h, w);
    }
    return t;
  };
  switch (ph) {
    case Phase::downwind: return leg_time_s(plan, p_m, plan.turn_entry_m) + turn_time(plan.turn_side, kPlanPi) + t_final;
    case Phase::final_turn: {
      const Vec2 r = p_m - plan.turn_centre_m;
      const double rn = r.norm();
      return turn_time(rn > 1e-9 ? Vec2(r / rn) : Vec2(plan.turn_side), final_turn_left_rad(plan, p_m, counterclockwise)) +
             t_final;
    }
    case Phase::final_leg: return leg_time_s(plan, p_m, plan.aim_m);
    default: return 0.0;
  }
}

Phase first_leader_phase(const EnergyParams& e) {
  return e.mode == EnergyMode::homing ? Phase::homing : Phase::approach;
}

Phase next_leader_phase(const EnergyParams& e, const EnergyPlan& plan, Phase phase, const Vec2& x_m,
                        const Vec2& v_mps, double height_above_aim_m) {
  if (e.mode != EnergyMode::loiter_final) return phase;
  const bool ccw = e.loiter_counterclockwise;
  if (phase == Phase::approach || phase == Phase::loiter) {
    const double loiter_reach_m = e.loiter_radius_m + 50.0;
    if ((x_m - plan.loiter_centre_m).squaredNorm() < loiter_reach_m * loiter_reach_m) phase = Phase::loiter;
    // Leave when the height left is what the pattern needs over the ground:
    // its time to go at the planning glide's sink rate.
    const double needed_m = e.ground_glide ? plan.v_z_mps * plan_time_to_go_s(plan, Phase::downwind, x_m, ccw)
                                           : plan_distance_to_go_m(plan, Phase::downwind, x_m, ccw) / e.planning_glide_ratio;
    if (height_above_aim_m <= needed_m) phase = Phase::downwind;
  }
  if (phase == Phase::downwind) {
    const Vec2 rel = x_m - plan.turn_entry_m;
    if (rel.squaredNorm() < plan.turn_radius_m * plan.turn_radius_m || rel.dot(-plan.final_dir) > 0.0)
      phase = Phase::final_turn;
  }
  if (phase == Phase::final_turn) {
    if ((x_m - plan.turn_centre_m).dot(plan.turn_side) < 0.0 && v_mps.dot(plan.final_dir) > 0.7 * v_mps.norm())
      phase = Phase::final_leg;
  }
  return phase;
}

Vec2 phase_traction_mps(const SvvParams& svv, const EnergyParams& e, const EnergyPlan& plan, Phase phase,
                        const Vec2& x_m, const Vec2& landing_offset_m, const Vec2& aim_m) {
  switch (phase) {
    case Phase::approach:
    case Phase::loiter:
      return svv.omega_mps * loiter_direction(x_m - landing_offset_m, plan.loiter_centre_m, e.loiter_radius_m,
                                              e.loiter_counterclockwise);
    case Phase::downwind: return traction_mps(svv, x_m, plan.turn_entry_m + landing_offset_m);
    case Phase::final_turn:
      return svv.omega_mps * loiter_direction(x_m - landing_offset_m, plan.turn_centre_m, plan.turn_radius_m,
                                              e.loiter_counterclockwise);
    default: return traction_mps(svv, x_m, aim_m);
  }
}

double leader_distance_to_go_m(const EnergyParams& e, const EnergyPlan& plan, Phase phase, const Vec2& x_m,
                               const Vec2& aim_m, double height_above_aim_m, double ground_speed_mps,
                               double horizontal_airspeed_mps) {
  switch (phase) {
    case Phase::approach:
    case Phase::loiter:
      return std::max(height_above_aim_m, 0.0) * e.planning_glide_ratio * ground_speed_mps /
             std::max(horizontal_airspeed_mps, 0.1);
    // In the pattern, the time to go at each leg's own ground speed, as the
    // distance flown in that time at the ground speed of now.
    case Phase::downwind:
    case Phase::final_turn:
    case Phase::final_leg:
      return e.ground_glide ? ground_speed_mps * plan_time_to_go_s(plan, phase, x_m, e.loiter_counterclockwise)
                            : plan_distance_to_go_m(plan, phase, x_m, e.loiter_counterclockwise);
    default: return (x_m - aim_m).norm();
  }
}

Vec2 loiter_direction(const Vec2& p_m, const Vec2& centre_m, double radius_m, bool counterclockwise) {
  const Vec2 rel = p_m - centre_m;
  const double d2 = rel.squaredNorm();
  if (d2 < 1e-18) return Vec2(1.0, 0.0);
  const double d = std::sqrt(d2), r2 = radius_m * radius_m;
  // v = −(d² − R²) r̂ + 2 d R t̂ with r̂ ⟂ t̂ unit has |v| = d² + R²: normalising
  // needs no second root. Here r̂ = rel/d and t̂ = perp/d.
  const Vec2 perp = counterclockwise ? Vec2(-rel.y(), rel.x()) : Vec2(rel.y(), -rel.x());
  return ((r2 - d2) * rel + (2.0 * d * radius_m) * perp) * (1.0 / (d * (d2 + r2)));
}

double glide_slope_command_tan(double height_m, double distance_to_go_m, double ground_speed_mps,
                               double horizontal_airspeed_mps) {
  const double s = std::max(distance_to_go_m, 1.0);
  // −h/s · (ground speed / horizontal airspeed), as one division.
  return -(std::max(height_m, 0.0) * std::max(ground_speed_mps, 0.1)) / (s * std::max(horizontal_airspeed_mps, 0.1));
}

double glide_slope_command_rad(double height_m, double distance_to_go_m, double ground_speed_mps,
                               double horizontal_airspeed_mps) {
  return std::atan(glide_slope_command_tan(height_m, distance_to_go_m, ground_speed_mps, horizontal_airspeed_mps));
}

}  // namespace pfmc
