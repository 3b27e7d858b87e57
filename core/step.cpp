#include "core/step.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include <boost/random/normal_distribution.hpp>

#include "core/fastmath.hpp"
#include "core/vehicle.hpp"

namespace pfmc {

namespace {

Vec2 saturate(const Vec2& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm ? Vec2(v * (max_norm / n)) : v;
}

Vec3 air_velocity_of(const State& s, int i) { return Vec3(s.va_x_mps[i], s.va_y_mps[i], s.va_z_mps[i]); }

bool finite_state(const State& s, int i) {
  // One test for six numbers: a NaN or infinity anywhere makes the sum's
  // difference with itself NaN. (A finite sum that overflows counts as a
  // failure too, which a state of ~1e308 is.)
  const Vec3& p = s.pos_m[i];
  const double sum = p.x() + p.y() + p.z() + s.heading_rad[i] + s.gamma_rad[i] + s.airspeed_mps[i];
  return sum - sum == 0.0;
}

/// A pair (i < j) as one sortable number: (i, j) in order is the keys in order.
std::int64_t pair_key(int i, int j) { return static_cast<std::int64_t>(i) << 32 | j; }
int first_of(std::int64_t key) { return static_cast<int>(key >> 32); }
int second_of(std::int64_t key) { return static_cast<int>(key & 0xffffffff); }

/// Column c of a block of np-long lane columns.
double* column(std::vector<double>& a, int np, int c) { return a.data() + static_cast<std::size_t>(c) * np; }
const double* column(const std::vector<double>& a, int np, int c) {
  return a.data() + static_cast<std::size_t>(c) * np;
}

/// The airborne pairs (i < j, as pair_key(i, j), in increasing order) within reach_m
/// of each other in 3-D; every airborne pair for small formations. `sw`
/// keeps the airborne parafoils sorted along an axis from one call to the next,
/// where they have barely moved, so that re-sorting them is one pass.
/// With `slack_m`, the reach of a pair (i, j) is reach_m + slack_m[i] +
/// slack_m[j], every slack at most max_slack_m.
/// False when `out` is the last call's list, unchanged.
bool near_pairs(const Model& m, State& s, const double* x_m, const double* y_m, const double* pz, double reach_m,
                const double* slack_m, double max_slack_m, State::Sweep& sw, std::vector<std::int64_t>& out) {
  const int n = m.n;
  const bool sweep = n > m.all_pairs_up_to && reach_m < std::numeric_limits<double>::max();
  if (!sweep) {  // every airborne pair: a new list only when one has landed
    if (sw.listed_airborne == s.n_airborne) return false;
    sw.listed_airborne = s.n_airborne;
    out.clear();
    for (int i = 0; i < n; ++i) {
      if (!s.airborne[i]) continue;
      for (int j = i + 1; j < n; ++j)
        if (s.airborne[j]) out.push_back(pair_key(i, j));
    }
    return true;
  }
  sw.listed_airborne = -1;
  out.clear();
  // Sort and sweep along the formation's longer horizontal axis: a pair
  // further apart than the reach along it is further apart than the reach.
  // The axis changes only when the other is half as long again, so that the
  // order kept from the last call stays nearly sorted. The order is a strict
  // one (coordinate, then index), so the insertion sort ends where a full
  // sort would.
  double lo_x = std::numeric_limits<double>::infinity(), hi_x = -lo_x, lo_y = lo_x, hi_y = hi_x;
  for (int i = 0; i < n; ++i) {
    if (!s.airborne[i]) continue;
    lo_x = std::min(lo_x, x_m[i]);
    hi_x = std::max(hi_x, x_m[i]);
    lo_y = std::min(lo_y, y_m[i]);
    hi_y = std::max(hi_y, y_m[i]);
  }
  const double along = sw.along_y ? hi_y - lo_y : hi_x - lo_x, across = sw.along_y ? hi_x - lo_x : hi_y - lo_y;
  if (across > 1.5 * along) sw.along_y = !sw.along_y;
  const double* px = sw.along_y ? y_m : x_m;
  const double* py = sw.along_y ? x_m : y_m;
  std::vector<int>& by_x = sw.order;
  if (by_x.empty() && s.n_airborne > 0) {
    for (int i = 0; i < n; ++i) by_x.push_back(i);
  }
  by_x.erase(std::remove_if(by_x.begin(), by_x.end(), [&](int i) { return !s.airborne[i]; }), by_x.end());
  auto before = [px](int a, int b) { return px[a] < px[b] || (px[a] == px[b] && a < b); };
  for (std::size_t a = 1; a < by_x.size(); ++a) {
    const int v = by_x[a];
    std::size_t b = a;
    for (; b > 0 && before(v, by_x[b - 1]); --b) by_x[b] = by_x[b - 1];
    by_x[b] = v;
  }
  // The margins cover rounding: every pair left out is one the caller's own
  // test would reject.
  auto with_margin = [](double r) { return r * (1.0 + 1e-6) + 1e-3; };
  std::vector<int>& count = s.bucket_count;  // pairs per first index, then where each bucket starts
  std::fill(count.begin(), count.end(), 0);
  // Every candidate is written and kept or not by the count: which pass is
  // unpredictable, and a branch on it cost more than the test.
  std::vector<std::int64_t>& found = s.pair_found;  // room for every pair
  std::size_t n_found = 0;
  const std::size_t cnt = by_x.size();
  for (std::size_t a = 0; a < cnt; ++a) {
    const int i = by_x[a];
    const double base_m = slack_m ? reach_m + slack_m[i] : reach_m;
    const double row_reach_m = with_margin(slack_m ? base_m + max_slack_m : base_m);
    for (std::size_t b = a + 1; b < cnt; ++b) {
      const int j = by_x[b];
      const double dx = px[j] - px[i];
      if (dx > row_reach_m) break;
      const double dy = py[j] - py[i], dz = pz[j] - pz[i];
      const double r = with_margin(slack_m ? base_m + slack_m[j] : base_m);
      const bool keep = (dx * dx + dy * dy) + dz * dz <= r * r;
      const int lo = std::min(i, j), hi = std::max(i, j);
      found[n_found] = pair_key(lo, hi);
      n_found += keep;
      count[lo + 1] += keep;
    }
  }
  // (i, j) in order, as the sums and the first pair at a minimum depend on
  // it: a counting sort by i, then each (short) bucket by j.
  for (int i = 0; i < n; ++i) count[i + 1] += count[i];
  out.resize(n_found);
  for (std::size_t f = 0; f < n_found; ++f) out[count[first_of(found[f])]++] = found[f];
  for (std::size_t lo = 0, hi = 0; lo < out.size(); lo = hi) {
    const int i = first_of(out[lo]);
    for (hi = lo + 1; hi < out.size() && first_of(out[hi]) == i; ++hi) {
      const std::int64_t v = out[hi];
      std::size_t b = hi;
      for (; b > lo && v < out[b - 1]; --b) out[b] = out[b - 1];
      out[b] = v;
    }
  }
  return true;
}

/// Sets parafoil i's terrain hold-off for a margin found at (x, y): of a few
/// reaches, the one that lets it fly furthest before the next look at the bound.
void hold_terrain_off(const Model& m, State& s, int i, double x_m, double y_m, double margin_m) {
  double best_flight = -1.0;
  for (double reach_m = 25.0; reach_m <= 1600.0; reach_m *= 4.0) {
    const double slope = m.terrain_bound.slope_within(x_m, y_m, reach_m);
    const double flight = slope > 0.0 ? std::min(reach_m, margin_m / slope) : reach_m;
    if (flight > best_flight) {
      best_flight = flight;
      s.terrain_skip_slope[i] = slope;
      // Flown |Δx|+|Δy| bounds the distance from (x, y); a little is kept back for its rounding.
      s.terrain_skip_reach_m[i] = reach_m * (1.0 - 1e-9);
    }
  }
  s.terrain_skip_m[i] = margin_m;
}

/// True while the summed obstacle search may be skipped for parafoil i: a
/// bound found no obstacle within the reach plus a skin, at a level the skin
/// lower, and the parafoil is still within the skin of where it looked, with
/// no more look-ahead reach (beyond the buffer, lookahead_m) than it allowed for.
bool hold_obstacles_off(const Model& m, State& s, int i, double lookahead_m) {
  if (m.in.terrain.obstacle_model != ObstacleModel::summed) return false;
  const double level = obstacle_level_m(m.in.terrain, s.pos_m[i].z());
  if (s.obstacle_skip[i] && level >= s.obstacle_skip_level_m[i] && lookahead_m <= s.obstacle_skip_reach_m[i] &&
      (s.x_m[i] - s.obstacle_skip_at_m[i]).squaredNorm() < Model::kObstacleSkin_m * Model::kObstacleSkin_m)
    return true;
  // Room for 10 m/s more wind before the bound is taken again.
  const double reach_cap = lookahead_m + m.sc.svv.lookahead_s * 10.0;
  const double reach = m.obstacle_reach_m + reach_cap + Model::kObstacleSkin_m;
  const double low = level - Model::kObstacleLevelSkin_m;
  if (m.obstacles.may_reach(s.x_m[i], low, reach)) {
    s.obstacle_skip[i] = 0;
    return false;
  }
  s.obstacle_skip[i] = 1;
  s.obstacle_skip_at_m[i] = s.x_m[i];
  s.obstacle_skip_level_m[i] = low;
  s.obstacle_skip_reach_m[i] = reach_cap;
  return true;
}

/// The traction en route with svv.route: toward the next waypoint of the
/// parafoil's route round terrain while the straight line to its goal does
/// not clear, else v_t unchanged. The route is planned at the first step en
/// route; the line to the goal is checked again every kRouteCheckSteps.
Vec2 route_traction_mps(const Model& m, State& s, int i, const Vec2& v_t, const Vec2& goal_m) {
  constexpr int kRouteCheckSteps = 20;
  constexpr double kCell_m = 40.0;
  std::vector<Vec2>& route = s.route_m[i];
  int& next = s.route_next[i];
  if (next >= 0 && next >= static_cast<int>(route.size())) return v_t;  // done, or never needed
  const TerrainParams& terrain = m.in.terrain;
  const Vec2& x = s.x_m[i];
  // What it clears: its level now, sinking at the planning glide, steeper
  // over the ground by the forecast headwind along the way to the goal.
  Clearance c;
  c.level0_m = s.pos_m[i].z() - terrain.clearance_margin_m - terrain.base_m;
  c.foot_m = terrain.obstacle_model == ObstacleModel::summed ? obstacle_foot_m(terrain) : 0.0;
  c.ground_level_m = -terrain.clearance_margin_m;
  const Vec2 to_goal = goal_m - x;
  const double dist = to_goal.norm();
  const double v_air = m.in.vehicles[i].trim_airspeed_mps * m.cos_plan;
  const double head = dist > 0.0 ? std::max(0.0, -m.forecast_wind_mps.dot(to_goal / dist)) : 0.0;
  c.drop_per_m = -m.tan_plan * v_air / std::max(v_air - head, 0.25 * v_air);
  const double margin = m.sc.svv.route_margin_m;
  if (next == State::kRouteUnplanned) {
    next = 0;
    if (segment_clear(terrain, nullptr, x, goal_m, c, 0.0, 0.5 * kCell_m, margin)) {
      route.clear();
      return v_t;
    }
    if (s.route_grid.top_m.empty()) {
      std::vector<Vec2> points(m.aim_m.begin(), m.aim_m.end());
      for (int q = 0; q < m.n; ++q) points.push_back(s.x_m[q]);
      points.push_back(m.plan.loiter_centre_m);
      s.route_grid = build_route_grid(terrain, points, kCell_m, margin);
    }
    route = plan_route(terrain, s.route_grid, x, goal_m, c);
    if (route.empty()) return v_t;  // no way round that it clears: the fields alone
  } else if (s.k % kRouteCheckSteps == 0) {
    if (segment_clear(terrain, &s.route_grid, x, goal_m, c, 0.0, 0.5 * s.route_grid.cell_m, 0.0)) {
      next = static_cast<int>(route.size());
      return v_t;
    }
    while (next + 1 < static_cast<int>(route.size()) &&
           segment_clear(terrain, &s.route_grid, x, route[next + 1], c, 0.0, 0.5 * s.route_grid.cell_m, 0.0))
      ++next;
  }
  while (next < static_cast<int>(route.size()) && (route[next] - x).norm() < 1.5 * s.route_grid.cell_m) ++next;
  if (next >= static_cast<int>(route.size())) return v_t;
  return traction_mps(m.sc.svv, x, route[next]);
}

}  // namespace

VehicleState State::vehicle(int i) const {
  VehicleState out;
  out.p_m = pos_m[i];
  out.heading_rad = heading_rad[i];
  out.gamma_rad = gamma_rad[i];
  out.airspeed_mps = airspeed_mps[i];
  out.turn_rate_rad_s = turn_rate_rad_s[i];
  return out;
}

Model::Model(const Scenario& sc_, const RunInputs& in_, lanes::Isa isa, PairSearch pairs)
    : sc(sc_),
      in(in_),
      n(sc_.n_parafoils),
      np(lanes::padded(sc_.n_parafoils)),
      dt_s(sc_.dt_s),
      kernels(lanes::kernels(isa)),
      all_pairs_up_to(pairs == PairSearch::all ? std::numeric_limits<int>::max() : kAllPairsUpTo),
      graph(Graph::build(sc_.n_parafoils, sc_.formation.edges)),
      obstacles(in_.terrain),
      terrain_bound(in_.terrain),
      mean_wind(in_.mean_wind) {}

Model compile_model(const Scenario& sc, const RunInputs& in, lanes::Isa isa, PairSearch pairs) {
  validate(sc, in);
  const int n = sc.n_parafoils;
  const FormationParams& F = sc.formation;
  Model m(sc, in, isa, pairs);
  m.h0_m = in.terrain.base_m;
  m.n_peaks = static_cast<int>(in.terrain.peaks.size());
  m.obstacle_reach_m = sc.svv.buffer_m;
  m.cos_shallow_lead = 1.0 / std::sqrt(1.0 + 1.0 / (in.vehicles[0].shallow_glide_ratio * in.vehicles[0].shallow_glide_ratio));
  m.closing_lookahead_s.assign(m.n, 0.0);
  m.closing_reach_m.assign(m.n, 0.0);
  for (int i = 0; i < m.n; ++i) {
    const VehicleParams& vp = in.vehicles[i];
    const double t = sc.svv.closing_lookahead_s >= 0.0
                         ? sc.svv.closing_lookahead_s
                         : 0.5 * std::numbers::pi / vp.max_turn_rate_rad_s + vp.response_time_s;
    m.closing_lookahead_s[i] = t;
    m.closing_reach_m[i] = t * vp.max_airspeed_mps;
  }
  m.tan_plan = -1.0 / sc.energy.planning_glide_ratio;
  m.cos_plan = 1.0 / std::sqrt(1.0 + m.tan_plan * m.tan_plan);
  m.aim_m.resize(n);
  for (int i = 0; i < n; ++i) m.aim_m[i] = sc.target_m.head<2>() + F.landing_offsets_m[i];
  m.aim_z_m = sc.target_m.z();
  m.forecast_wind_mps = m.mean_wind.at(sc.energy.final_gate_height_m);
  double extent = 0.0;
  for (const Vec2& o : F.landing_offsets_m) extent = std::max(extent, o.norm());
  m.plan = plan_energy_over_terrain(sc.energy, in.vehicles[0], m.aim_m[0], m.forecast_wind_mps, in.terrain, extent,
                                    sc.svv.buffer_m);
  m.first_phase = first_leader_phase(sc.energy);
  m.est_gain = 1.0 - std::exp(-m.dt_s / sc.wind_estimate_tau_s);
  m.sensor_steps = std::max(1, static_cast<int>(std::lround(sc.sensors.interval_s / m.dt_s)));
  m.gps_delay_steps = std::max(0, static_cast<int>(std::lround(sc.sensors.gps_latency_s / m.dt_s)));
  m.sensor_gain = 1.0 - std::exp(-m.sensor_steps * m.dt_s / sc.wind_estimate_tau_s);
  m.cos_ref_step = std::cos(F.ref_turn_rate_rad_s * m.dt_s);
  m.sin_ref_step = std::sin(F.ref_turn_rate_rad_s * m.dt_s);
  m.sep_full_sq_m2 = F.separation_full_m * F.separation_full_m;
  m.collision_sq_m2 = sc.collision_distance_m * sc.collision_distance_m;
  m.near_miss_sq_m2 = sc.near_miss_distance_m * sc.near_miss_distance_m;
  m.pair_params = lanes::PairParams{F.repulsion_cutoff_m * F.repulsion_cutoff_m, F.separation_lookahead_s,
                                    F.separation_lookahead_s * F.separation_lookahead_s};
  // The padding's constants are the first vehicle's: inputs that keep every
  // kernel on its fast path.
  m.veh_consts.assign(10 * static_cast<std::size_t>(m.np), 0.0);
  for (int i = 0; i < m.np; ++i) {
    const VehicleLimits lim(in.vehicles[i < n ? i : 0]);
    const VehicleParams& vp = *lim.params;
    const double c[10] = {vp.response_time_s,       lim.inv_response_time_s, lim.tan_gamma_steep,
                          lim.tan_gamma_shallow,    vp.min_airspeed_mps,     vp.max_airspeed_mps,
                          lim.max_turn_accel_mps2,  vp.max_turn_rate_rad_s,  vp.max_gamma_rate_rad_s,
                          vp.max_airspeed_rate_mps2};
    for (int c_i = 0; c_i < 10; ++c_i) column(m.veh_consts, m.np, c_i)[i] = c[c_i];
  }
  return m;
}

State initial_state(const Model& m) {
  const Scenario& sc = m.sc;
  const RunInputs& in = m.in;
  const int n = m.n, np = m.np;
  // A correlated field moves with the mean wind at the leader's release height.
  State s(GustGenerator(sc.gusts, n, in.campaign_seed, in.run_index, in.mean_wind.toward_rad, m.dt_s,
                        m.mean_wind.at(in.release[0].p_m.z() - m.h0_m), &m.kernels));
  s.pos_m.resize(n);
  for (auto* a : {&s.heading_rad, &s.gamma_rad, &s.turn_rate_rad_s, &s.va_x_mps, &s.va_y_mps, &s.va_z_mps,
                  &s.va_h_mps, &s.max_turn_accel_seen_mps2})
    a->assign(np, 0.0);
  s.airspeed_mps.assign(np, in.vehicles[0].trim_airspeed_mps);
  s.airborne.assign(n, 1);
  s.n_airborne = n;
  for (auto* a : {&s.x_m, &s.v_mps, &s.wind_mps, &s.wind_est_mps, &s.gust_mps, &s.u_mps2, &s.rep_m, &s.v_svv_mps,
                  &s.field_total_mps})
    a->assign(n, Vec2::Zero());
  for (auto* a : {&s.vz_mps, &s.gust_z_mps, &s.height_agl_m, &s.height_above_aim_m, &s.avoid_w, &s.nearest_sq_m2,
                  &s.tan_gamma_cmd})
    a->assign(n, 0.0);
  if (sc.wind_estimate == WindEstimate::sensed) {
    boost::random::normal_distribution<double> n01;
    for (int i = 0; i < n; ++i) {
      s.sensor_engine.push_back(make_engine(in.campaign_seed, in.run_index, StreamTag::sensors, static_cast<std::uint32_t>(i)));
      s.heading_bias_rad.push_back(sc.sensors.heading_bias_sd_rad * n01(s.sensor_engine.back()));
    }
    s.gps_ring_mps.assign(static_cast<std::size_t>(n) * (m.gps_delay_steps + 1), Vec2::Zero());
  }
  s.terrain_skip_m.assign(n, -1.0);
  s.terrain_skip_slope.assign(n, 0.0);
  s.terrain_skip_reach_m.assign(n, -1.0);
  s.obs_buf.resize(static_cast<std::size_t>(n) * m.obstacles.capacity());
  s.obstacle_skip.assign(n, 0);
  s.obstacle_skip_level_m.assign(n, 0.0);
  s.obstacle_skip_reach_m.assign(n, 0.0);
  s.obstacle_skip_at_m.assign(n, Vec2::Zero());
  s.obstacle_track.assign(n, ObstacleTrack{});
  s.route_m.assign(n, {});
  s.en_route.assign(n, 0);
  s.route_next.assign(n, sc.svv.route ? State::kRouteUnplanned : 0);
  s.last_seen_level_m.assign(n, kUnset);
  s.field.resize(n);
  s.peak_active.resize(std::max(m.n_peaks, 1));
  s.escape.assign(n, EscapeMemory{});
  s.in_collision.assign(static_cast<std::size_t>(n) * n, 0);
  s.in_near.assign(static_cast<std::size_t>(n) * n, 0);
  s.touched_down.reserve(n);

  s.r.parafoil_status.assign(n, RunStatus::timeout);
  s.r.landing_error_m.assign(n, kUnset);
  s.r.touchdown_m.assign(n, Vec3::Constant(kUnset));
  s.r.touchdown_time_s.assign(n, kUnset);
  s.r.avoidance_steps_per_peak.assign(m.n_peaks, 0);
  s.r.strike_phase.assign(n, -1);
  s.r.strike_seen.assign(n, -1);

  for (int i = 0; i < n; ++i) {
    const ReleaseState& rs = in.release[i];
    s.pos_m[i] = rs.p_m;
    s.heading_rad[i] = rs.heading_rad;
    s.gamma_rad[i] = rs.gamma_rad;
    s.airspeed_mps[i] = rs.airspeed_mps;
    const Vec3 va0 = air_velocity_mps(s.vehicle(i), s.va_h_mps[i]);
    s.va_x_mps[i] = va0.x();
    s.va_y_mps[i] = va0.y();
    s.va_z_mps[i] = va0.z();
  }
  // The actuation's seven input columns; the padding's keep the kernel on its fast path.
  s.act_in.assign(7 * static_cast<std::size_t>(np), 0.0);
  s.active.assign(np, 0);
  for (int i = 0; i < np; ++i) {
    const VehicleLimits lim(in.vehicles[i < n ? i : 0]);
    column(s.act_in, np, 0)[i] = column(s.act_in, np, 1)[i] = lim.params->trim_airspeed_mps;  // ground velocity
    column(s.act_in, np, 6)[i] = lim.tan_gamma_shallow;
  }
  s.leader_phase = m.first_phase;

  const int max_pairs = n * (n - 1) / 2;
  s.pair_first.reserve(max_pairs);
  s.pair_second.reserve(max_pairs);
  s.pair_keys.reserve(max_pairs);
  s.event_keys.reserve(2 * static_cast<std::size_t>(max_pairs));
  s.flagged.reserve(max_pairs);
  s.sweep_separate.order.reserve(n);
  s.sweep_events.order.reserve(n);
  s.bucket_count.assign(n + 1, 0);
  s.pair_found.assign(max_pairs, 0);
  s.event_x_m.resize(n);
  s.event_y_m.resize(n);
  s.event_z_m.resize(n);
  s.pair_masks.resize(2 * static_cast<std::size_t>(lanes::padded(max_pairs)));
  s.pair_p.resize(3 * static_cast<std::size_t>(n));
  s.pair_slack_m.assign(n, 0.0);
  s.pair_v.resize(3 * static_cast<std::size_t>(n));
  s.pair_out.resize(3 * static_cast<std::size_t>(n));
  s.pair_scratch.resize(9 * static_cast<std::size_t>(lanes::padded(max_pairs)));
  return s;
}

bool begin_step(const Model& m, State& s) {
  s.t_s = static_cast<double>(s.k) * m.dt_s;
  s.touched_down.clear();
  return !(s.n_airborne == 0 || s.failed) && s.t_s < m.sc.time_limit_s;
}

namespace {
/// One `sensed` wind measurement of parafoil i: its GPS ground velocity as
/// it was gps_delay_steps ago, less its horizontal air velocity from
/// airspeed and heading now, each with its noise (the heading's bias too).
Vec2 sensed_wind_mps(const Model& m, State& s, int i) {
  const SensorParams& p = m.sc.sensors;
  const int ring = m.gps_delay_steps + 1;
  // Before the ring fills, the first velocity it holds stands for the older ones.
  const std::int64_t age = std::min<std::int64_t>(m.gps_delay_steps, s.k);
  const Vec2 v_gps_true = age == 0 ? s.v_mps[i] : s.gps_ring_mps[static_cast<std::size_t>(i) * ring + (s.k - age) % ring];
  boost::random::normal_distribution<double> n01;
  Engine& e = s.sensor_engine[i];
  const double ex = n01(e), ey = n01(e), ev = n01(e), epsi = n01(e);
  const Vec2 v_gps = v_gps_true + p.gps_velocity_sd_mps * Vec2(ex, ey);
  const double v_air_h = s.va_h_mps[i] + p.airspeed_sd_mps * ev;
  double sp, cp;
  fm::sincos(s.heading_rad[i] + s.heading_bias_rad[i] + p.heading_sd_rad * epsi, sp, cp);
  return v_gps - v_air_h * Vec2(cp, sp);
}
}  // namespace

void sense(const Model& m, State& s) {
  const int n = m.n;
  for (int i = 0; i < n; ++i) s.height_agl_m[i] = s.pos_m[i].z() - m.h0_m;
  s.gusts.advance(s.t_s, s.pos_m.data(), s.height_agl_m.data(), s.gust_mps.data(), s.gust_z_mps.data());
  // The first step's estimate is the truth or, for the others, the mean wind.
  const WindEstimate estimate =
      s.k == 0 && m.sc.wind_estimate != WindEstimate::truth ? WindEstimate::mean : m.sc.wind_estimate;
  for (int i = 0; i < n; ++i) {
    const Vec3& p = s.pos_m[i];
    s.height_above_aim_m[i] = p.z() - m.aim_z_m;
    if (s.airborne[i]) {
      s.x_m[i] = p.head<2>();
      const Vec2 w_mean = m.mean_wind.at(s.height_agl_m[i]);
      s.wind_mps[i] = w_mean + s.gust_mps[i];
      const Vec3 va_i = air_velocity_of(s, i);
      s.v_mps[i] = va_i.head<2>() + s.wind_mps[i];
      s.vz_mps[i] = va_i.z() + s.gust_z_mps[i];
      switch (estimate) {
        case WindEstimate::truth: s.wind_est_mps[i] = s.wind_mps[i]; break;
        case WindEstimate::mean: s.wind_est_mps[i] = w_mean; break;
        case WindEstimate::lowpass: s.wind_est_mps[i] += m.est_gain * (s.wind_mps[i] - s.wind_est_mps[i]); break;
        case WindEstimate::sensed:
          if (s.k % m.sensor_steps == 0) s.wind_est_mps[i] += m.sensor_gain * (sensed_wind_mps(m, s, i) - s.wind_est_mps[i]);
          break;
      }
      if (m.sc.wind_estimate == WindEstimate::sensed)  // after the measurement: the ring's slot k holds the oldest
        s.gps_ring_mps[static_cast<std::size_t>(i) * (m.gps_delay_steps + 1) + s.k % (m.gps_delay_steps + 1)] = s.v_mps[i];
    }
    // The separation kernel's inputs, laid out a stage early: a vector load
    // spanning scalar stores still in flight waits for them (docs/performance.md).
    s.active[i] = s.airborne[i] ? -1 : 0;
    s.pair_p[i] = p.x();
    s.pair_p[n + i] = p.y();
    s.pair_p[2 * n + i] = p.z();
    s.pair_v[i] = s.v_mps[i].x();
    s.pair_v[n + i] = s.v_mps[i].y();
    s.pair_v[2 * n + i] = s.vz_mps[i];
  }
}

void guide(const Model& m, State& s) {
  const Scenario& sc = m.sc;
  const FormationParams& F = sc.formation;
  const int n = m.n;
  s.leader_up = s.airborne[0];
  s.h_lead_m = s.pos_m[0].z() - m.aim_z_m;
  if (s.leader_up)
    s.leader_phase = next_leader_phase(sc.energy, m.plan, s.leader_phase, s.x_m[0], s.v_mps[0], s.h_lead_m);
  // Each parafoil's field for its traction vector, and its avoidance priority
  // a_i: full when a contour is avoidance_lookahead_s away at airspeed, none at
  // the buffer's outer edge, linear between.
  auto guide_one = [&](int i, const Vec2& v_t, bool en_route) {
    const double wind = s.wind_est_mps[i].norm();
    // Obstacles are looked for as far as the buffer plus the look-ahead's
    // drift in the wind believed in (and en route its own closing).
    const double lookahead_m = sc.svv.lookahead_s * wind + (en_route ? m.closing_reach_m[i] : 0.0);
    const double reach = m.obstacle_reach_m + lookahead_m;
    Obstacle* ob = s.obs_buf.data() + static_cast<std::size_t>(i) * m.obstacles.capacity();
    int n_obs = 0;
    if (hold_obstacles_off(m, s, i, lookahead_m))
      s.obstacle_track[i].age = 0;
    else
      n_obs = m.obstacles.find(s.x_m[i], s.pos_m[i].z(), reach, ob, &s.obstacle_track[i]);
    if (n_obs == 0) {  // the usual case: traction alone
      s.escape[i].n = 0;  // nothing acts: every side is forgotten
      SvvField f;
      f.v_t = v_t;
      s.field_total_mps[i] = f.total();
      s.avoid_w[i] = 0.0;
      s.field[i] = f;  // the observer's
      return;
    }
    s.last_seen_level_m[i] = obstacle_level_m(m.in.terrain, s.pos_m[i].z());
    for (int q = 0; q < n_obs; ++q) {
      const double gap = ob[q].distance_m - ob[q].radius_m;
      if (std::isnan(s.r.min_contour_distance_m) || gap < s.r.min_contour_distance_m) s.r.min_contour_distance_m = gap;
      // The look-ahead: nearer by what the wind guidance believes in would
      // carry the parafoil toward it in lookahead_s. Only the wind: the
      // parafoil's own air velocity is what the field commands, and counting
      // it too made every approach react early and the formation crowd
      // (docs/model.md §4).
      ob[q].distance_m -= sc.svv.lookahead_s * std::max(0.0, -s.wind_est_mps[i].dot(ob[q].away));
      // En route, also by its own air velocity toward it over the time it
      // needs to turn away: the wind alone let a parafoil flying at a steep
      // face see it 30 m out, too late to turn (configs/ridge.json). In the
      // landing pattern the turns are the plan's own.
      if (en_route) {
        const Vec2 air = s.v_mps[i] - s.wind_est_mps[i];
        ob[q].distance_m -= m.closing_lookahead_s[i] * std::max(0.0, -air.dot(ob[q].away));
      }
      // En route, also by how far the boundary moves out as the level sinks
      // with the parafoil for sink_lookahead_s (no lower than the foot, below
      // which nothing grows): that drop over the slope there, at most the buffer.
      if (en_route && ob[q].slope > 0.0 && s.vz_mps[i] < 0.0) {
        const double drop_m = std::min(sc.svv.sink_lookahead_s * -s.vz_mps[i], std::max(0.0, ob[q].sink_room_m));
        ob[q].distance_m -= std::min(drop_m / ob[q].slope, sc.svv.buffer_m);
      }
    }
    std::fill(s.peak_active.begin(), s.peak_active.end(), 0);
    if (!en_route) s.escape[i].n = 0;
    s.field[i] = svv_field(sc.svv, v_t, ob, n_obs, s.peak_active.data(), en_route ? &s.escape[i] : nullptr);
    s.field_total_mps[i] = s.field[i].total();
    for (int p = 0; p < m.n_peaks; ++p) s.r.avoidance_steps_per_peak[p] += s.peak_active[p];
    const double vp = s.field[i].v_p.norm();
    if (vp > 0.0) {
      ++s.r.avoidance_steps;
      s.r.max_avoidance_mps = std::max(s.r.max_avoidance_mps, vp);
    }
    double a = 0.0;
    const double full_m = std::max(s.airspeed_mps[i], 1.0) * F.avoidance_lookahead_s;
    const double none_m = std::max(sc.svv.buffer_m, full_m + 1.0);
    for (int q = 0; q < n_obs; ++q) {
      const double gap = ob[q].distance_m - ob[q].radius_m;
      a = std::max(a, std::clamp((none_m - gap) / (none_m - full_m), 0.0, 1.0));
    }
    s.avoid_w[i] = a;
  };
  // Followers fly the leader's phase, the plan translated by their landing
  // offset; once the leader is down each homes on its own aim.
  for (int i = 0; i < n; ++i) {
    if (!s.airborne[i]) continue;
    const Phase ph = s.leader_up ? s.leader_phase : Phase::homing;
    // En route (homing or approach behind a flying leader) the traction
    // points at one goal and terrain stands in the way; in the landing
    // pattern the traction turns with the pattern, which the plan placed
    // clear of terrain (docs/model.md §4, §8). A follower still on its way
    // round terrain when the leader starts to loiter stays en route until
    // its way to the loiter is clear.
    const bool on_its_way = s.leader_up && ph == Phase::loiter && i > 0 && s.route_next[i] >= 0 &&
                            s.route_next[i] < static_cast<int>(s.route_m[i].size());
    const bool en_route = (s.leader_up && (ph == Phase::homing || ph == Phase::approach)) || on_its_way;
    s.en_route[i] = en_route;
    Vec2 v_t = phase_traction_mps(sc.svv, sc.energy, m.plan, ph, s.x_m[i], F.landing_offsets_m[i], m.aim_m[i]);
    if (en_route && sc.svv.route) {
      const Vec2 goal = ph == Phase::homing ? m.aim_m[i] : Vec2(m.plan.loiter_centre_m + F.landing_offsets_m[i]);
      v_t = route_traction_mps(m, s, i, v_t, goal);
    }
    guide_one(i, v_t, en_route);
  }

  // ---- the formation reference v_d from the leader's SVV resultant -------
  s.v_d_mps = Vec2::Zero();
  s.v_d_dot_mps2 = Vec2::Zero();
  if (!s.leader_up) return;
  // The reference direction turns toward the leader's resultant at a rate the
  // whole formation can fly, so every follower turns the same way (a 180°
  // reversal at the final turn point otherwise leaves each parafoil to pick
  // its own side). An exact reversal turns in the loiter sense.
  const Vec2& tot = s.field_total_mps[0];
  const double tot_norm = tot.norm();
  if (!s.have_v_d_prev) {
    s.v_d_dir = tot_norm > 1e-9 ? Vec2(tot / tot_norm) : Vec2(std::cos(s.heading_rad[0]), std::sin(s.heading_rad[0]));
  } else if (tot_norm > 1e-9) {
    const Vec2 want = tot / tot_norm;
    if (s.v_d_dir.dot(want) >= m.cos_ref_step) {
      s.v_d_dir = want;  // within one step's turn
    } else {
      const double cross = s.v_d_dir.x() * want.y() - s.v_d_dir.y() * want.x();
      const bool left = std::abs(cross) < 1e-9 ? sc.energy.loiter_counterclockwise : cross > 0.0;
      const double sn = left ? m.sin_ref_step : -m.sin_ref_step;
      const Vec2& d = s.v_d_dir;
      s.v_d_dir = Vec2(m.cos_ref_step * d.x() - sn * d.y(), sn * d.x() + m.cos_ref_step * d.y()).normalized();
    }
  }
  // In the pattern, a leader that was short at its shallowest glide on the
  // step before flies into a headwind at its top airspeed: γ does not depend
  // on V, so the glide over the ground, (V cos γ − w)/(V sin γ), grows with V.
  double v_ref = m.in.vehicles[0].trim_airspeed_mps * m.cos_plan;
  if (sc.energy.ground_glide && s.leader_short && s.v_d_dir.dot(s.wind_est_mps[0]) < 0.0 &&
      (s.leader_phase == Phase::downwind || s.leader_phase == Phase::final_turn || s.leader_phase == Phase::final_leg))
    v_ref = m.in.vehicles[0].max_airspeed_mps * m.cos_shallow_lead;
  s.v_d_mps = s.v_d_dir * ground_speed_along(s.v_d_dir, v_ref, s.wind_est_mps[0]);
  if (s.have_v_d_prev) s.v_d_dot_mps2 = saturate((s.v_d_mps - s.v_d_prev_mps) / m.dt_s, F.max_ref_accel_mps2);
  s.v_d_prev_mps = s.v_d_mps;
  s.have_v_d_prev = true;
}

void separate(const Model& m, State& s) {
  // For each pair within reach the closest approach within the look-ahead;
  // inside the cut-off, the push P_ik (x_i − x_k) along the horizontal
  // direction of that approach (or of now, or across the relative velocity
  // when the parafoils are stacked), Eq. 22–23. Its inputs were laid out by
  // sense().
  const int n = m.n;
  const FormationParams& F = m.sc.formation;
  // Two parafoils are in reach of each other's push when within the cut-off
  // plus their closing speed times the look-ahead; the closing speed is at
  // most the sum of their deviations from the mean velocity. A pair out of
  // reach contributes nothing (lanes::PairIo), so leaving it out changes no bit.
  double reach_m = std::numeric_limits<double>::max(), max_slack_m = 0.0;
  if (n > m.all_pairs_up_to) {
    double mx = 0.0, my = 0.0, mz = 0.0;
    int up = 0;
    for (int i = 0; i < n; ++i) {
      if (!s.airborne[i]) continue;
      mx += s.pair_v[i];
      my += s.pair_v[n + i];
      mz += s.pair_v[2 * n + i];
      ++up;
    }
    if (up > 0) {
      mx /= up;
      my /= up;
      mz /= up;
    }
    for (int i = 0; i < n; ++i) {
      const double ex = s.pair_v[i] - mx, ey = s.pair_v[n + i] - my, ez = s.pair_v[2 * n + i] - mz;
      s.pair_slack_m[i] = s.airborne[i] ? std::sqrt(ex * ex + ey * ey + ez * ez) * F.separation_lookahead_s : 0.0;
      max_slack_m = std::max(max_slack_m, s.pair_slack_m[i]);
    }
    if (std::isfinite(F.repulsion_cutoff_m + 2.0 * max_slack_m)) reach_m = F.repulsion_cutoff_m;
  }
  // The list is made with a skin and kept while it is still a superset of the
  // pairs in reach. A pair left out was further apart at the list's step than
  // cut-off + skin + its two slacks then; since then each parafoil i has moved
  // u_i relative to any common displacement (the mean is used) and its slack
  // has grown by at most s_i − s0_i, so the pair is still out of reach while
  // the two largest e_i = u_i + s_i − s0_i sum to less than the skin. A pair
  // kept that is out of reach now the push rejects itself, adding exactly
  // nothing, so the record does not depend on when the list is made.
  bool list_kept = false;
  if (reach_m < std::numeric_limits<double>::max() && s.list_made) {
    double dx = 0.0, dy = 0.0, dz = 0.0;
    int up = 0;
    for (int i = 0; i < n; ++i) {
      if (!s.airborne[i]) continue;
      dx += s.pair_p[i] - s.list_p0[i];
      dy += s.pair_p[n + i] - s.list_p0[n + i];
      dz += s.pair_p[2 * n + i] - s.list_p0[2 * n + i];
      ++up;
    }
    dx /= up;
    dy /= up;
    dz /= up;
    double e1 = 0.0, e2 = 0.0;  // the two largest e_i (a landed parafoil's pairs push no more)
    for (int i = 0; i < n; ++i) {
      if (!s.airborne[i]) continue;
      const double ux = s.pair_p[i] - s.list_p0[i] - dx, uy = s.pair_p[n + i] - s.list_p0[n + i] - dy,
                   uz = s.pair_p[2 * n + i] - s.list_p0[2 * n + i] - dz;
      const double e = std::sqrt(ux * ux + uy * uy + uz * uz) + (s.pair_slack_m[i] - s.list_slack0_m[i]);
      if (e > e1) {
        e2 = e1;
        e1 = e;
      } else if (e > e2) {
        e2 = e;
      }
    }
    list_kept = e1 + e2 < Model::kPairSkin_m * (1.0 - 1e-6) - 1e-3;  // finite, and inside the skin with room for rounding
  }
  if (!list_kept &&
      near_pairs(m, s, s.pair_p.data(), s.pair_p.data() + n, s.pair_p.data() + 2 * n,
                 reach_m < std::numeric_limits<double>::max() ? reach_m + Model::kPairSkin_m : reach_m,
                 s.pair_slack_m.data(), max_slack_m, s.sweep_separate, s.pair_keys)) {
    s.list_made = reach_m < std::numeric_limits<double>::max();
    ++s.pair_lists_made;
    if (s.list_made) {
      s.list_p0 = s.pair_p;
      s.list_slack0_m = s.pair_slack_m;
    }
    s.pair_first.clear();
    s.pair_second.clear();
    for (std::int64_t key : s.pair_keys) {
      s.pair_first.push_back(first_of(key));
      s.pair_second.push_back(second_of(key));
    }
  }
  lanes::PairIo io;
  io.n_parafoils = n;
  io.active = s.active.data();
  io.p_x_m = s.pair_p.data();
  io.p_y_m = s.pair_p.data() + n;
  io.p_z_m = s.pair_p.data() + 2 * n;
  io.v_x_mps = s.pair_v.data();
  io.v_y_mps = s.pair_v.data() + n;
  io.v_z_mps = s.pair_v.data() + 2 * n;
  io.n_pairs = static_cast<int>(s.pair_first.size());
  io.first = s.pair_first.data();
  io.second = s.pair_second.data();
  io.scratch = s.pair_scratch.data();
  io.mask_scratch = s.pair_masks.data();
  io.rep_x_m = s.pair_out.data();
  io.rep_y_m = s.pair_out.data() + n;
  io.nearest_sq_m2 = s.pair_out.data() + 2 * n;
  m.kernels.pairs(io, m.pair_params);
  for (int i = 0; i < n; ++i) {
    s.rep_m[i] = Vec2(s.pair_out[i], s.pair_out[n + i]);
    s.nearest_sq_m2[i] = s.pair_out[2 * n + i];
  }
}

void control(const Model& m, State& s) {
  const Scenario& sc = m.sc;
  const FormationParams& F = sc.formation;
  const int n = m.n;
  const double gs_lead = s.v_mps[0].norm();
  const double inv_gs_lead = 1.0 / std::max(gs_lead, 0.5);
  const double s_lead_ground = leader_distance_to_go_m(sc.energy, m.plan, s.leader_phase, s.x_m[0], m.aim_m[0],
                                                       s.h_lead_m, gs_lead, s.va_h_mps[0]);
  // Stage by stage over the parafoils: each parafoil's chain is long and
  // dependent, and stage by stage the processor overlaps several.
  for (int i = s.leader_up ? 1 : 0; i < n; ++i) {  // v_svv: the followers' (and solo parafoils') reference
    if (!s.airborne[i]) continue;
    const Vec2& V_i = s.field_total_mps[i];
    const double V_i_sq = V_i.squaredNorm();
    const Vec2 dir_i = V_i_sq > 1e-18 ? Vec2(V_i * (1.0 / std::sqrt(V_i_sq)))
                                      : Vec2(std::cos(s.heading_rad[i]), std::sin(s.heading_rad[i]));
    s.v_svv_mps[i] = dir_i * ground_speed_along(dir_i, m.in.vehicles[i].trim_airspeed_mps * m.cos_plan, s.wind_est_mps[i]);
  }
  const char* airborne = s.airborne.data();
  for (int i = 0; i < n; ++i) {
    if (!airborne[i]) continue;
    const Vec2& V_i = s.field_total_mps[i];
    const double a = s.avoid_w[i];
    const Vec2& v_svv = s.v_svv_mps[i];
    const Vec2 u_obs = obstacle_term_mps2(a * F.k_v_s, F.rho0, V_i, s.rep_m[i]);
    if (i == 0) {
      s.u_mps2[i] = velocity_term_mps2(F.lambda_s, 0.0, s.v_mps[i], Vec2::Zero(), s.v_d_mps, s.v_d_dot_mps2) + u_obs;
    } else if (s.leader_up) {
      FollowerInputs fi;
      fi.consensus_error_m = consensus_error_m(m.graph, i, s.x_m.data(), F.offsets_m.data(), airborne);
      fi.consensus_velocity_mps = consensus_velocity_mps(m.graph, i, s.v_mps.data(), airborne);
      fi.v_mps = s.v_mps[i];
      fi.v_d_mps = s.v_d_mps;
      fi.v_d_dot_mps2 = s.v_d_dot_mps2;
      fi.svv_mps = V_i;
      fi.v_svv_mps = v_svv;
      fi.repulsion_sum_m = s.rep_m[i];
      fi.avoidance_weight = a;
      if (F.yield_to_terrain && s.en_route[i] && s.field[i].v_p.squaredNorm() > 0.0)
        fi.terrain_away = s.field[i].v_p.normalized();
      // Only distances below separation_full_m matter to Eq. 18's priorities.
      fi.nearest_m = s.nearest_sq_m2[i] < m.sep_full_sq_m2 ? std::sqrt(s.nearest_sq_m2[i]) : F.separation_full_m;
      s.u_mps2[i] = follower_command_mps2(F, fi);
    } else {
      s.u_mps2[i] = velocity_term_mps2(F.lambda_s, 0.0, s.v_mps[i], Vec2::Zero(), v_svv, Vec2::Zero()) + u_obs;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!airborne[i]) continue;
    // Vertical channel: each parafoil's own glide slope to its own aim.
    const double h_i = s.height_above_aim_m[i];
    const double gs = i == 0 ? gs_lead : s.v_mps[i].norm(), vh = s.va_h_mps[i];
    if (i == 0 && (s.leader_phase == Phase::approach || s.leader_phase == Phase::loiter)) {
      s.tan_gamma_cmd[i] = m.tan_plan;
    } else if (i == 0 || !s.leader_up) {
      const double dist = i == 0 ? s_lead_ground : (s.x_m[i] - m.aim_m[i]).norm();
      s.tan_gamma_cmd[i] = glide_slope_command_tan(h_i, dist, gs, vh);
    } else {
      // Land when the leader lands: the leader's time to go, flown at this
      // parafoil's own ground speed, is its distance to go; over the ground
      // (energy.ground_glide) never less than the straight line to its own
      // aim, which a follower fallen behind its slot still has to cover.
      double dist = s_lead_ground * gs * inv_gs_lead;
      if (sc.energy.ground_glide) dist = std::max(dist, (s.x_m[i] - m.aim_m[i]).norm());
      s.tan_gamma_cmd[i] = glide_slope_command_tan(h_i, dist, gs, vh);
    }
    // En route, terrain ahead asks for height more than for the plan's
    // slope: the loiter burns what is left over.
    if (i == 0) s.leader_short = s.tan_gamma_cmd[0] > column(m.veh_consts, m.np, 3)[0];
    if (sc.svv.stretch_glide && s.en_route[i]) {
      const double shallow = column(m.veh_consts, m.np, 3)[i];
      if (shallow > s.tan_gamma_cmd[i]) s.tan_gamma_cmd[i] += s.avoid_w[i] * (shallow - s.tan_gamma_cmd[i]);
    }
  }
}

void actuate(const Model& m, State& s) {
  const int n = m.n, np = m.np;
  double* in_col = s.act_in.data();
  for (int i = 0; i < n; ++i) {
    if (!s.airborne[i]) continue;
    in_col[i] = s.v_mps[i].x();
    in_col[np + i] = s.v_mps[i].y();
    in_col[2 * np + i] = s.u_mps2[i].x();
    in_col[3 * np + i] = s.u_mps2[i].y();
    in_col[4 * np + i] = s.wind_est_mps[i].x();
    in_col[5 * np + i] = s.wind_est_mps[i].y();
    in_col[6 * np + i] = s.tan_gamma_cmd[i];
  }
  lanes::ActuateIo io;
  io.n_parafoils = n;
  io.active = s.active.data();
  const std::vector<double>& c = m.veh_consts;
  io.horizon_s = column(c, np, 0);
  io.inv_response_time_s = column(c, np, 1);
  io.tan_gamma_steep = column(c, np, 2);
  io.tan_gamma_shallow = column(c, np, 3);
  io.min_airspeed_mps = column(c, np, 4);
  io.max_airspeed_mps = column(c, np, 5);
  io.max_turn_accel_mps2 = column(c, np, 6);
  io.max_turn_rate_rad_s = column(c, np, 7);
  io.max_gamma_rate_rad_s = column(c, np, 8);
  io.max_airspeed_rate_mps2 = column(c, np, 9);
  io.v_x_mps = in_col;
  io.v_y_mps = in_col + np;
  io.u_x_mps2 = in_col + 2 * np;
  io.u_y_mps2 = in_col + 3 * np;
  io.wind_est_x_mps = in_col + 4 * np;
  io.wind_est_y_mps = in_col + 5 * np;
  io.tan_gamma_cmd = in_col + 6 * np;
  io.heading_rad = s.heading_rad.data();
  io.gamma_rad = s.gamma_rad.data();
  io.airspeed_mps = s.airspeed_mps.data();
  io.turn_rate_rad_s = s.turn_rate_rad_s.data();
  io.va_x_mps = s.va_x_mps.data();
  io.va_y_mps = s.va_y_mps.data();
  io.va_z_mps = s.va_z_mps.data();
  io.va_h_mps = s.va_h_mps.data();
  io.max_turn_accel_seen_mps2 = s.max_turn_accel_seen_mps2.data();
  m.kernels.actuate(io, m.dt_s);
}

void integrate(const Model& m, State& s) {
  const Scenario& sc = m.sc;
  const FormationParams& F = sc.formation;
  const TerrainParams& terrain = m.in.terrain;
  const int n = m.n;
  const double dt = m.dt_s, t = s.t_s;
  RunResult& r = s.r;
  // ---- formation error while the leader flies ---------------------------
  if (s.leader_up && n > 1) {
    double sq = 0.0;
    int cnt = 0;
    for (int i = 1; i < n; ++i) {
      if (!s.airborne[i]) continue;
      sq += (s.x_m[i] - s.x_m[0] - F.offsets_m[i]).squaredNorm();
      ++cnt;
    }
    if (cnt > 0) {
      s.formation_sq_sum_m2 += sq;
      s.formation_count += cnt;
      if (std::sqrt(sq / cnt) >= sc.formation_error_bound_m) s.last_unformed_time_s = t + dt;
    }
  }

  // ---- Eq. 1 and touchdown -----------------------------------------------
  for (int i = 0; i < n; ++i) {
    if (!s.airborne[i]) continue;
    const Vec3 p_old = s.pos_m[i];
    s.pos_m[i] += (air_velocity_of(s, i) + Vec3(s.wind_mps[i].x(), s.wind_mps[i].y(), s.gust_z_mps[i])) * dt;  // Eq. 1
    if (!finite_state(s, i)) {
      r.parafoil_status[i] = RunStatus::numerical_failure;
      s.failed = true;
      continue;
    }
    const Vec3& p = s.pos_m[i];
    // Skip the terrain when it cannot matter: with the terrain's upper bound
    // below the parafoil there is no touchdown, and with it also below the
    // strike height or further below than the smallest clearance so far, no
    // new minimum clearance over a mountain.
    // That level only falls as fast as the parafoil descends (the smallest
    // clearance only shrinks, which raises it), and within a reach of where
    // the margin was found the bound changes by at most a local slope per
    // metre flown, so the margin is spent down step by step before the bound
    // is evaluated again. The 1 µm kept back covers rounding: every skip is
    // one the bound itself would have made.
    const double flown = std::fabs(p.x() - p_old.x()) + std::fabs(p.y() - p_old.y());
    s.terrain_skip_m[i] -= s.terrain_skip_slope[i] * flown + std::max(0.0, p_old.z() - p.z());
    s.terrain_skip_reach_m[i] -= flown;
    if (s.terrain_skip_m[i] > 0.0 && s.terrain_skip_reach_m[i] > 0.0) continue;
    const double rise = p.z() - m.h0_m;
    const double level = std::isnan(r.min_terrain_clearance_m)
                             ? terrain.strike_height_m
                             : std::max(terrain.strike_height_m, rise - r.min_terrain_clearance_m);
    const double margin = m.terrain_bound.margin_m(p.x(), p.y(), std::min(rise, level));
    if (margin > 0.0) {
      hold_terrain_off(m, s, i, p.x(), p.y(), margin - 1e-6);
      continue;
    }
    const double h_new = terrain_height_m(terrain, p.x(), p.y());
    if (h_new - m.h0_m > terrain.strike_height_m) {
      const double clr = std::max(0.0, p.z() - h_new);
      if (std::isnan(r.min_terrain_clearance_m) || clr < r.min_terrain_clearance_m) r.min_terrain_clearance_m = clr;
    }
    if (p.z() > h_new) continue;
    // Touchdown inside this step: interpolate the crossing of z − h(x, y) = 0.
    const double c0 = p_old.z() - terrain_height_m(terrain, p_old.x(), p_old.y());
    const double c1 = p.z() - h_new;
    const double f = c0 > c1 ? std::clamp(c0 / (c0 - c1), 0.0, 1.0) : 1.0;
    const Vec3 td = p_old + f * (p - p_old);
    const double h_td = terrain_height_m(terrain, td.x(), td.y());
    s.pos_m[i] = Vec3(td.x(), td.y(), h_td);
    s.airborne[i] = 0;
    --s.n_airborne;
    s.touched_down.push_back(i);
    r.touchdown_m[i] = s.pos_m[i];
    r.touchdown_time_s[i] = t + f * dt;
    r.landing_error_m[i] = (td.head<2>() - m.aim_m[i]).norm();
    r.parafoil_status[i] = h_td - m.h0_m > terrain.strike_height_m ? RunStatus::terrain_strike : RunStatus::landed;
    if (r.parafoil_status[i] == RunStatus::terrain_strike) {
      r.strike_phase[i] = static_cast<std::int8_t>(s.leader_up || i == 0 ? s.leader_phase : Phase::solo);
      const double seen = s.last_seen_level_m[i];
      r.strike_seen[i] = !std::isnan(seen) && m.obstacles.inside(td.head<2>(), seen) ? 1 : 0;
    }
    if (i == 0 && n > 1) {
      double sq = 0.0;
      int cnt = 0;
      for (int j = 1; j < n; ++j) {
        if (!s.airborne[j]) continue;
        sq += (s.pos_m[j].head<2>() - td.head<2>() - F.offsets_m[j]).squaredNorm();
        ++cnt;
      }
      r.final_formation_error_m = cnt > 0 ? std::sqrt(sq / cnt) : 0.0;
      r.formed_time_s = r.final_formation_error_m < sc.formation_error_bound_m ? s.last_unformed_time_s : kUnset;
    }
  }
}

void events(const Model& m, State& s) {
  const int n = m.n;
  RunResult& r = s.r;
  // Only pairs that can set a new minimum or be within the near-miss (and so
  // the collision) distance, and pairs flagged at their last step so that the
  // flag is cleared: the rest change nothing. The margin covers rounding.
  const double level_sq = std::max({s.min_separation_sq_m2, m.near_miss_sq_m2, m.collision_sq_m2});
  const double reach_m = std::isfinite(level_sq) ? std::sqrt(level_sq) : std::numeric_limits<double>::max();
  const bool sweep = n > m.all_pairs_up_to;
  if (sweep) {
    for (int i = 0; i < n; ++i) {
      s.event_x_m[i] = s.pos_m[i].x();
      s.event_y_m[i] = s.pos_m[i].y();
      s.event_z_m[i] = s.pos_m[i].z();
    }
  }
  near_pairs(m, s, s.event_x_m.data(), s.event_y_m.data(), s.event_z_m.data(), reach_m, nullptr, 0.0, s.sweep_events,
             s.event_keys);
  if (sweep && !s.flagged.empty()) {
    std::size_t keep = 0;
    for (std::int64_t key : s.flagged) {
      const int i = first_of(key), j = second_of(key);
      const std::size_t ij = static_cast<std::size_t>(i) * n + j;
      if (!s.in_collision[ij] && !s.in_near[ij]) continue;  // cleared at its last step
      if (!s.airborne[i] || !s.airborne[j]) continue;  // a landed pair keeps its flags, as it is never looked at again
      s.event_keys.push_back(key);
      s.flagged[keep++] = key;
    }
    s.flagged.resize(keep);
    std::sort(s.event_keys.begin(), s.event_keys.end());
    s.event_keys.erase(std::unique(s.event_keys.begin(), s.event_keys.end()), s.event_keys.end());
  }
  for (std::int64_t key : s.event_keys) {
    const int i = first_of(key), j = second_of(key);
    const double d2 = (s.pos_m[i] - s.pos_m[j]).squaredNorm();
    if (d2 < s.min_separation_sq_m2) {
      s.min_separation_sq_m2 = d2;
      r.min_separation_m = std::sqrt(d2);
      r.min_separation_pair = {i, j};
      r.min_separation_time_s = s.t_s + m.dt_s;
    }
    const std::size_t ij = static_cast<std::size_t>(i) * n + j;
    const bool coll = d2 < m.collision_sq_m2, near = d2 < m.near_miss_sq_m2;
    if (coll && !s.in_collision[ij]) ++r.collision_events;
    if (near && !s.in_near[ij]) ++r.near_miss_events;
    if ((coll || near) && !s.in_collision[ij] && !s.in_near[ij] && sweep) s.flagged.push_back(key);
    s.in_collision[ij] = coll;
    s.in_near[ij] = near;
  }
  ++s.k;
}

void observe(const Model& m, const State& s, StepObserver& observer, bool touchdowns) {
  const FormationParams& F = m.sc.formation;
  auto emit = [&](int i) {
    StepSample smp;
    const VehicleState vs = s.vehicle(i);
    smp.parafoil = i;
    smp.state = &vs;
    smp.wind_mps = s.wind_mps[i];
    smp.wind_z_mps = s.gust_z_mps[i];
    smp.svv = s.field[i];
    smp.bank_rad = bank_from_turn_rate_rad(s.turn_rate_rad_s[i], s.airspeed_mps[i]);
    if (touchdowns) {
      smp.t_s = s.r.touchdown_time_s[i];
      smp.terrain_m = s.pos_m[i].z();
      smp.formation_error_m = i == 0 ? 0.0 : (s.pos_m[i].head<2>() - s.x_m[0] - F.offsets_m[i]).norm();
      smp.phase = Phase::landed;
      smp.touchdown = true;
    } else {
      smp.t_s = s.t_s;
      smp.terrain_m = terrain_height_m(m.in.terrain, s.x_m[i].x(), s.x_m[i].y());
      smp.formation_error_m = i > 0 && s.leader_up ? (s.x_m[i] - s.x_m[0] - F.offsets_m[i]).norm() : 0.0;
      smp.phase = s.leader_up ? s.leader_phase : Phase::solo;
    }
    observer.on_step(smp);
  };
  if (touchdowns) {
    for (int i : s.touched_down) emit(i);
  } else {
    for (int i = 0; i < m.n; ++i)
      if (s.airborne[i]) emit(i);
  }
}

RunResult finish(const Model& m, State& s) {
  const int n = m.n;
  RunResult& r = s.r;
  r.steps = s.k;
  double last_td = 0.0;
  for (int i = 0; i < n; ++i) {
    if (s.airborne[i] && r.parafoil_status[i] != RunStatus::numerical_failure)
      r.parafoil_status[i] = s.failed ? RunStatus::numerical_failure : s.watchdog ? RunStatus::watchdog : RunStatus::timeout;
    if (!std::isnan(r.touchdown_time_s[i])) last_td = std::max(last_td, r.touchdown_time_s[i]);
  }
  r.flight_time_s = s.n_airborne > 0 ? s.t_s : last_td;
  r.formation_rms_error_m =
      s.formation_count > 0 ? std::sqrt(s.formation_sq_sum_m2 / static_cast<double>(s.formation_count)) : 0.0;
  // tan(bank) = V φ̇ / g is monotonic in V|φ̇|: the lanes keep its maximum, atan is taken once.
  double max_turn_accel = 0.0;  // [m/s²]
  for (int i = 0; i < n; ++i) max_turn_accel = std::max(max_turn_accel, s.max_turn_accel_seen_mps2[i]);
  r.max_bank_deg = std::atan(max_turn_accel / kGravity_mps2) * 180.0 / kPi;

  // A touchdown whose landing error overflowed (a release 1e300 m away) is not a landing.
  for (int i = 0; i < n; ++i)
    if ((r.parafoil_status[i] == RunStatus::landed || r.parafoil_status[i] == RunStatus::terrain_strike) &&
        !(std::isfinite(r.landing_error_m[i]) && r.touchdown_m[i].allFinite()))
      r.parafoil_status[i] = RunStatus::numerical_failure;
  r.status = RunStatus::landed;
  for (RunStatus st : r.parafoil_status)
    if (st == RunStatus::numerical_failure) r.status = RunStatus::numerical_failure;
  // A run cut short has no outcome to report, even if a parafoil struck before the cut.
  if (s.watchdog && r.status != RunStatus::numerical_failure) r.status = RunStatus::watchdog;
  if (r.status == RunStatus::landed) {
    for (RunStatus st : r.parafoil_status)
      if (st == RunStatus::terrain_strike) r.status = RunStatus::terrain_strike;
  }
  if (r.status == RunStatus::landed) {
    for (RunStatus st : r.parafoil_status)
      if (st == RunStatus::timeout) r.status = RunStatus::timeout;
  }
  return r;
}

}  // namespace pfmc
