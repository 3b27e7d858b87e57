#include "core/simulate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "core/formation.hpp"
#include "core/lanes.hpp"
#include "core/terrain.hpp"
#include "core/wind.hpp"

namespace pfmc {

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::landed: return "landed";
    case RunStatus::terrain_strike: return "terrain_strike";
    case RunStatus::timeout: return "timeout";
    case RunStatus::numerical_failure: return "numerical_failure";
  }
  return "unknown";
}

RunInputs nominal_inputs(const Scenario& scenario, std::uint64_t seed) {
  RunInputs in;
  in.terrain = scenario.terrain;
  in.release = scenario.release;
  in.vehicles = scenario.vehicles;
  in.mean_wind = scenario.mean_wind;
  in.campaign_seed = seed;
  in.run_index = 0;
  return in;
}

namespace {

Vec2 saturate(const Vec2& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm ? Vec2(v * (max_norm / n)) : v;
}

/// Ground speed achievable along unit direction d at horizontal airspeed va in
/// wind w: w·d + sqrt(va² − (w·n)²), n ⟂ d. Never below a crawl.
double ground_speed_along(const Vec2& d, double va_mps, const Vec2& w_mps) {
  const double along = w_mps.dot(d);
  const double cross = w_mps.x() * d.y() - w_mps.y() * d.x();
  return std::max(0.5, along + std::sqrt(std::max(0.0, va_mps * va_mps - cross * cross)));
}

/// One run's whole state, stepped stage by stage (sense → guide → separation
/// → control → actuate → integrate and events). Everything the loop touches
/// is allocated by the constructor.
class Run {
 public:
  Run(const Scenario& sc, const RunInputs& in, StepObserver* observer, lanes::Isa isa, PairSearch search);
  Run(const Run&) = delete;
  Run& operator=(const Run&) = delete;

  /// Starts step k; false once the run is over (nothing left airborne, a
  /// numerical failure, or the time limit).
  bool begin_step() {
    t = static_cast<double>(k) * dt;
    return !(n_airborne == 0 || failed) && t < sc.time_limit_s;
  }
  void sense();
  void guide();
  void separation();
  void control();
  void actuate();
  void integrate();  ///< also ends the step
  void events();
  void list_pairs();  ///< the pairs the separation stage looks at
  /// The airborne pairs (i < j, as i·n + j, in order) within reach_m of
  /// each other on x and on y; every airborne pair for small formations.
  void near_pairs(const double* px, const double* py, double reach_m, std::vector<std::int64_t>& out);
  /// Formations up to this size look at every pair: a sort costs more than it saves.
  static constexpr int kAllPairsUpTo = 12;
  const int all_pairs_up_to;  // kAllPairsUpTo, or every formation for PairSearch::all
  void hold_terrain_off(int i, double x_m, double y_m, double margin_m);
  Vec3 va_of(int i) const { return Vec3(va_x[i], va_y[i], va_z[i]); }
  bool finite_state(int i) const {
    // One test for six numbers: a NaN or infinity anywhere makes the sum's
    // difference with itself NaN. (A finite sum that overflows counts as a
    // failure too, which a state of ~1e308 is.)
    const Vec3& p = pos[i];
    const double sum = p.x() + p.y() + p.z() + heading[i] + gamma[i] + airspeed[i];
    return sum - sum == 0.0;
  }
  /// Parafoil i's state as one struct, for the observer.
  VehicleState vehicle_state(int i) const {
    VehicleState out;
    out.p_m = pos[i];
    out.heading_rad = heading[i];
    out.gamma_rad = gamma[i];
    out.airspeed_mps = airspeed[i];
    out.turn_rate_rad_s = turn_rate[i];
    return out;
  }
  RunResult finish();

 private:
  const Scenario& sc;
  const RunInputs& in;
  StepObserver* observer;
  const int n;
  const double dt;
  const FormationParams& F;
  const TerrainParams& terrain;
  const int n_peaks;
  const double h0;
  const Graph graph;
  const ObstacleFinder obstacles;
  const TerrainBound terrain_bound;
  const double tan_plan;
  const double cos_plan;
  const double obstacle_reach_m;

  // Every parafoil's state has one home, whatever the instruction set: these
  // arrays, structure-of-arrays and padded to lanes::padded(n) for the kernels.
  std::vector<Vec3> pos;  // position [m]
  std::vector<double> heading, gamma, airspeed, turn_rate;  // [rad], [rad], [m/s], [rad/s]
  std::vector<double> va_x, va_y, va_z, va_h;  // air velocity (Eq. 1 without wind) and V cos γ [m/s]
  std::vector<double> max_turn_accel_seen;     // running max of V |φ̇| [m/s²]
  std::vector<char> airborne;
  std::vector<Vec2> x, v, wind, wind_est, gust, aim, land_off, u;
  // The terrain test's hold-off (integrate): the margin left [m], the bound's
  // slope near where it was found [m/m], and the |Δx|+|Δy| still inside that [m].
  std::vector<double> terrain_skip_m, terrain_skip_slope, terrain_skip_reach_m;
  // nearest_sq: squared predicted closest approach to anyone [m²]; distances are
  // compared squared throughout, as square roots were the step's bottleneck.
  std::vector<double> vz, height_agl, height_above_aim, avoid_w, nearest_sq;
  std::vector<Obstacle> obs_buf;
  std::vector<SvvField> field;
  std::vector<Vec2> field_total;  // field[i].total(), the SVV resultant V_i
  std::vector<Vec2> rep;         // Σ_k P_ik (x_i − x_k) at the predicted closest approach
  std::vector<unsigned char> peak_active;
  std::vector<unsigned char> in_collision, in_near;
  std::vector<double> tan_gamma;  // glide-slope command tan γ_cmd
  std::vector<Vec2> v_svv_buf;    // the SVV resultant's direction flown at trim ground speed
  // The vector stages (core/lanes.hpp): the actuation's and separation's
  // inputs and outputs as the kernels read them.
  const lanes::Kernels& kernels;
  std::vector<double> veh_consts;  // ten per-vehicle constant columns of the actuation
  std::vector<std::int64_t> active;  // −1 airborne, 0 not (padded)
  std::vector<double> act_in;        // seven input columns of the actuation (padded)
  lanes::ActuateIo act_io;
  std::vector<std::int32_t> pair_first, pair_second;
  std::vector<std::int64_t> pair_keys, event_keys;  // the pairs looked at, as i·n + j
  std::vector<std::int64_t> flagged;                // pairs within the near-miss distance at their last step
  std::vector<int> by_x;
  std::vector<double> event_x, event_y;
  std::vector<std::int64_t> pair_masks;
  std::vector<double> pair_p, pair_v, pair_out, pair_scratch;
  lanes::PairIo pair_io;
  lanes::PairParams pair_params{};

  RunResult r;
  double aim_z = 0.0;
  MeanWindField mean_wind;
  Vec2 forecast_wind = Vec2::Zero();
  EnergyPlan plan;
  Phase leader_phase = Phase::homing;
  GustGenerator gusts;
  double est_gain = 0.0;

  Vec2 v_d_prev = Vec2::Zero();
  Vec2 v_d_dir = Vec2(1.0, 0.0);  // unit direction of v_d
  double cos_ref_step = 1.0, sin_ref_step = 0.0;
  double cut_sq = 0.0, sep_full_sq = 0.0, collision_sq = 0.0, near_miss_sq = 0.0;
  double min_separation_sq = std::numeric_limits<double>::infinity();
  bool have_v_d_prev = false;
  double formation_sq_sum = 0.0;
  std::int64_t formation_count = 0;
  double last_unformed_time = 0.0;
  bool failed = false;
  int n_airborne = 0;
  double t = 0.0;
  std::int64_t k = 0;

  // Set by one stage of a step, read by later ones.
  bool leader_up = false;
  double h_lead = 0.0;
  Vec2 v_d = Vec2::Zero(), v_d_dot = Vec2::Zero();
};

Run::Run(const Scenario& sc_, const RunInputs& in_, StepObserver* observer_, lanes::Isa isa, PairSearch search)
    : all_pairs_up_to(search == PairSearch::all ? std::numeric_limits<int>::max() : kAllPairsUpTo),
      sc(sc_),
      in(in_),
      observer(observer_),
      n(sc.n_parafoils),
      dt(sc.dt_s),
      F(sc.formation),
      terrain(in.terrain),
      n_peaks(static_cast<int>(terrain.peaks.size())),
      h0(terrain.base_m),
      graph(Graph::build(n, F.edges)),
      obstacles(terrain),
      terrain_bound(terrain),
      tan_plan(-1.0 / sc.energy.planning_glide_ratio),
      cos_plan(1.0 / std::sqrt(1.0 + tan_plan * tan_plan)),
      obstacle_reach_m(sc.svv.buffer_m),
      kernels(lanes::kernels(isa)),
      mean_wind(in.mean_wind),
      gusts(sc.gusts, n, in.campaign_seed, in.run_index, in.mean_wind.toward_rad, dt) {
  // Everything the loop touches is allocated here, once. The lane columns
  // are padded; entries past the last parafoil stay inactive with inputs
  // that keep every kernel on its fast path.
  const int np = lanes::padded(n);
  pos.resize(n);
  for (auto* a : {&heading, &gamma, &turn_rate, &va_x, &va_y, &va_z, &va_h, &max_turn_accel_seen}) a->assign(np, 0.0);
  airspeed.assign(np, in.vehicles[0].trim_airspeed_mps);
  airborne.assign(n, 1);
  for (auto* a : {&x, &v, &wind, &wind_est, &gust, &aim, &land_off, &u, &rep, &v_svv_buf}) a->resize(n);
  terrain_skip_m.assign(n, -1.0);
  terrain_skip_slope.assign(n, 0.0);
  terrain_skip_reach_m.assign(n, -1.0);
  for (auto* a : {&vz, &height_agl, &height_above_aim, &avoid_w, &nearest_sq}) a->resize(n);
  tan_gamma.resize(n);
  obs_buf.resize(static_cast<std::size_t>(n) * std::max(n_peaks, 1));
  field.resize(n);
  field_total.resize(n);
  peak_active.resize(std::max(n_peaks, 1));
  in_collision.assign(static_cast<std::size_t>(n) * n, 0);
  in_near.assign(static_cast<std::size_t>(n) * n, 0);

  r.parafoil_status.assign(n, RunStatus::timeout);
  r.landing_error_m.assign(n, kUnset);
  r.touchdown_m.assign(n, Vec3::Constant(kUnset));
  r.touchdown_time_s.assign(n, kUnset);
  r.avoidance_steps_per_peak.assign(n_peaks, 0);

  for (int i = 0; i < n; ++i) {
    const ReleaseState& rs = in.release[i];
    pos[i] = rs.p_m;
    heading[i] = rs.heading_rad;
    gamma[i] = rs.gamma_rad;
    airspeed[i] = rs.airspeed_mps;
    const Vec3 va0 = air_velocity_mps(vehicle_state(i), va_h[i]);
    va_x[i] = va0.x();
    va_y[i] = va0.y();
    va_z[i] = va0.z();
    land_off[i] = F.landing_offsets_m[i];
    aim[i] = sc.target_m.head<2>() + land_off[i];
  }
  aim_z = sc.target_m.z();

  // The actuation's columns: ten constants per vehicle, seven inputs per step.
  veh_consts.assign(10 * static_cast<std::size_t>(np), 0.0);
  act_in.assign(7 * static_cast<std::size_t>(np), 0.0);
  active.assign(np, 0);
  auto col = [np](std::vector<double>& a, int c) { return a.data() + static_cast<std::size_t>(c) * np; };
  for (int i = 0; i < np; ++i) {
    const VehicleLimits lim(in.vehicles[i < n ? i : 0]);
    const VehicleParams& vp = *lim.params;
    const double c[10] = {vp.response_time_s,       lim.inv_response_time_s, lim.tan_gamma_steep,
                          lim.tan_gamma_shallow,    vp.min_airspeed_mps,     vp.max_airspeed_mps,
                          lim.max_turn_accel_mps2,  vp.max_turn_rate_rad_s,  vp.max_gamma_rate_rad_s,
                          vp.max_airspeed_rate_mps2};
    for (int c_i = 0; c_i < 10; ++c_i) col(veh_consts, c_i)[i] = c[c_i];
    col(act_in, 0)[i] = col(act_in, 1)[i] = vp.trim_airspeed_mps;  // ground velocity
    col(act_in, 6)[i] = lim.tan_gamma_shallow;
  }
  lanes::ActuateIo& io = act_io;
  io.n_parafoils = n;
  io.active = active.data();
  io.horizon_s = col(veh_consts, 0);
  io.inv_response_time_s = col(veh_consts, 1);
  io.tan_gamma_steep = col(veh_consts, 2);
  io.tan_gamma_shallow = col(veh_consts, 3);
  io.min_airspeed_mps = col(veh_consts, 4);
  io.max_airspeed_mps = col(veh_consts, 5);
  io.max_turn_accel_mps2 = col(veh_consts, 6);
  io.max_turn_rate_rad_s = col(veh_consts, 7);
  io.max_gamma_rate_rad_s = col(veh_consts, 8);
  io.max_airspeed_rate_mps2 = col(veh_consts, 9);
  io.v_x_mps = col(act_in, 0);
  io.v_y_mps = col(act_in, 1);
  io.u_x_mps2 = col(act_in, 2);
  io.u_y_mps2 = col(act_in, 3);
  io.wind_est_x_mps = col(act_in, 4);
  io.wind_est_y_mps = col(act_in, 5);
  io.tan_gamma_cmd = col(act_in, 6);
  io.heading_rad = heading.data();
  io.gamma_rad = gamma.data();
  io.airspeed_mps = airspeed.data();
  io.turn_rate_rad_s = turn_rate.data();
  io.va_x_mps = va_x.data();
  io.va_y_mps = va_y.data();
  io.va_z_mps = va_z.data();
  io.va_h_mps = va_h.data();
  io.max_turn_accel_seen_mps2 = max_turn_accel_seen.data();

  forecast_wind = mean_wind.at(sc.energy.final_gate_height_m);
  plan = [&] {
    double extent = 0.0;
    for (const Vec2& o : F.landing_offsets_m) extent = std::max(extent, o.norm());
    return plan_energy_over_terrain(sc.energy, in.vehicles[0], aim[0], forecast_wind, terrain, extent, sc.svv.buffer_m);
  }();
  leader_phase = sc.energy.mode == EnergyMode::homing ? Phase::homing : Phase::approach;
  est_gain = 1.0 - std::exp(-dt / sc.wind_estimate_tau_s);
  cos_ref_step = std::cos(F.ref_turn_rate_rad_s * dt);
  sin_ref_step = std::sin(F.ref_turn_rate_rad_s * dt);
  cut_sq = F.repulsion_cutoff_m * F.repulsion_cutoff_m;
  // The separation kernel's inputs and outputs, one entry per parafoil, and its scratch.
  const int max_pairs = n * (n - 1) / 2;
  pair_first.reserve(max_pairs);
  pair_second.reserve(max_pairs);
  pair_keys.reserve(max_pairs);
  event_keys.reserve(2 * static_cast<std::size_t>(max_pairs));
  flagged.reserve(max_pairs);
  by_x.reserve(n);
  event_x.resize(n);
  event_y.resize(n);
  pair_masks.resize(2 * static_cast<std::size_t>(lanes::padded(max_pairs)));
  pair_p.resize(3 * static_cast<std::size_t>(n));
  pair_v.resize(3 * static_cast<std::size_t>(n));
  pair_out.resize(3 * static_cast<std::size_t>(n));
  pair_scratch.resize(9 * static_cast<std::size_t>(lanes::padded(max_pairs)));
  pair_io.n_parafoils = n;
  pair_io.active = active.data();
  pair_io.p_x_m = pair_p.data();
  pair_io.p_y_m = pair_p.data() + n;
  pair_io.p_z_m = pair_p.data() + 2 * n;
  pair_io.v_x_mps = pair_v.data();
  pair_io.v_y_mps = pair_v.data() + n;
  pair_io.v_z_mps = pair_v.data() + 2 * n;
  pair_io.rep_x_m = pair_out.data();
  pair_io.rep_y_m = pair_out.data() + n;
  pair_io.nearest_sq_m2 = pair_out.data() + 2 * n;
  pair_io.scratch = pair_scratch.data();
  pair_io.mask_scratch = pair_masks.data();
  pair_params = lanes::PairParams{cut_sq, F.separation_lookahead_s, F.separation_lookahead_s * F.separation_lookahead_s};
  sep_full_sq = F.separation_full_m * F.separation_full_m;
  collision_sq = sc.collision_distance_m * sc.collision_distance_m;
  near_miss_sq = sc.near_miss_distance_m * sc.near_miss_distance_m;
  n_airborne = n;
}

void Run::sense() {
  // ---- sense: winds and the wind estimate --------------------------------
  for (int i = 0; i < n; ++i) height_agl[i] = pos[i].z() - h0;
  gusts.advance(t, height_agl.data(), gust.data());
  // The first step's estimate is the truth or, for the others, the mean wind.
  const WindEstimate estimate =
      k == 0 && sc.wind_estimate != WindEstimate::truth ? WindEstimate::mean : sc.wind_estimate;
  for (int i = 0; i < n; ++i) {
    const Vec3& p = pos[i];
    height_above_aim[i] = p.z() - aim_z;
    if (airborne[i]) {
      x[i] = p.head<2>();
      const Vec2 w_mean = mean_wind.at(height_agl[i]);
      wind[i] = w_mean + gust[i];
      switch (estimate) {
        case WindEstimate::truth: wind_est[i] = wind[i]; break;
        case WindEstimate::mean: wind_est[i] = w_mean; break;
        default: wind_est[i] += est_gain * (wind[i] - wind_est[i]);
      }
      const Vec3 va_i = va_of(i);
      v[i] = va_i.head<2>() + wind[i];
      vz[i] = va_i.z();
    }
    // The separation kernel's inputs, laid out a stage early: a vector load
    // spanning scalar stores still in flight waits for them (docs/performance.md).
    active[i] = airborne[i] ? -1 : 0;
    pair_p[i] = p.x();
    pair_p[n + i] = p.y();
    pair_p[2 * n + i] = p.z();
    pair_v[i] = v[i].x();
    pair_v[n + i] = v[i].y();
    pair_v[2 * n + i] = vz[i];
  }
}

void Run::guide() {
  // ---- guide: leader phase, SVV fields, avoidance priority ---------------
  leader_up = airborne[0];
  h_lead = pos[0].z() - aim_z;
  if (leader_up && sc.energy.mode == EnergyMode::loiter_final) {
    const bool ccw = sc.energy.loiter_counterclockwise;
    if (leader_phase == Phase::approach || leader_phase == Phase::loiter) {
      const double loiter_reach_m = sc.energy.loiter_radius_m + 50.0;
      if ((x[0] - plan.loiter_centre_m).squaredNorm() < loiter_reach_m * loiter_reach_m) leader_phase = Phase::loiter;
      const double s_path = plan_distance_to_go_m(plan, Phase::downwind, x[0], ccw);
      if (h_lead <= s_path / sc.energy.planning_glide_ratio) leader_phase = Phase::downwind;
    }
    if (leader_phase == Phase::downwind) {
      const Vec2 rel = x[0] - plan.turn_entry_m;
      if (rel.squaredNorm() < plan.turn_radius_m * plan.turn_radius_m || rel.dot(-plan.final_dir) > 0.0)
        leader_phase = Phase::final_turn;
    }
    if (leader_phase == Phase::final_turn) {
      // Final once past the centre on the FTP side and heading within 45° of final.
      if ((x[0] - plan.turn_centre_m).dot(plan.turn_side) < 0.0 && v[0].dot(plan.final_dir) > 0.7 * v[0].norm())
        leader_phase = Phase::final_leg;
    }
  }
  // Fields of one parafoil for a given traction vector; records the
  // avoidance priority a_i (full when a contour is avoidance_lookahead_s
  // away at airspeed, none at the buffer's outer edge, linear between).
  // Traction alone (no obstacle in reach); the fields themselves are kept
  // for the observer only.
  auto traction_only = [&](int i, const Vec2& v_t) {
    SvvField f;
    f.v_t = v_t;
    field_total[i] = f.total();
    avoid_w[i] = 0.0;
    if (observer) field[i] = f;
  };
  auto guide = [&](int i, const Vec2& v_t) {
    Obstacle* ob = obs_buf.data() + static_cast<std::size_t>(i) * std::max(n_peaks, 1);
    const int n_obs = obstacles.find(x[i], pos[i].z(), obstacle_reach_m, ob);
    if (n_obs == 0) {  // the usual case
      traction_only(i, v_t);
      return;
    }
    std::fill(peak_active.begin(), peak_active.end(), 0);
    field[i] = svv_field(sc.svv, v_t, ob, n_obs, peak_active.data());
    field_total[i] = field[i].total();
    for (int p = 0; p < n_peaks; ++p) r.avoidance_steps_per_peak[p] += peak_active[p];
    double a = 0.0;
    const double full_m = std::max(airspeed[i], 1.0) * F.avoidance_lookahead_s;
    const double none_m = std::max(sc.svv.buffer_m, full_m + 1.0);
    for (int q = 0; q < n_obs; ++q) {
      const double gap = ob[q].distance_m - ob[q].radius_m;
      a = std::max(a, std::clamp((none_m - gap) / (none_m - full_m), 0.0, 1.0));
    }
    avoid_w[i] = a;
  };
  // (A follower flies the leader's phase.)
  auto leader_traction = [&](int i) -> Vec2 {
    switch (leader_phase) {
      case Phase::approach:
      case Phase::loiter:
        return sc.svv.omega_mps * loiter_direction(x[i] - land_off[i], plan.loiter_centre_m,
                                                   sc.energy.loiter_radius_m, sc.energy.loiter_counterclockwise);
      case Phase::downwind: return traction_mps(sc.svv, x[i], plan.turn_entry_m + land_off[i]);
      case Phase::final_turn:
        return sc.svv.omega_mps * loiter_direction(x[i] - land_off[i], plan.turn_centre_m, plan.turn_radius_m,
                                                   sc.energy.loiter_counterclockwise);
      default: return traction_mps(sc.svv, x[i], aim[i]);
    }
  };
  // Followers pull along the formation's reference direction (in the final
  // leg that is the direction to their own aim point, the pattern being
  // translated); once the leader is down each homes on its own aim.
  if (leader_up) guide(0, leader_traction(0));
  for (int i = 1; i < n; ++i) {
    if (!airborne[i]) continue;
    guide(i, leader_up ? leader_traction(i) : traction_mps(sc.svv, x[i], aim[i]));
  }

  // ---- the formation reference v_d from the leader's SVV resultant -------
  v_d = Vec2::Zero();
  v_d_dot = Vec2::Zero();
  if (leader_up) {
    // The reference direction turns toward the leader's resultant at a rate
    // the whole formation can fly, so every follower turns the same way
    // (a 180° reversal at the final turn point otherwise leaves each
    // parafoil to pick its own side). An exact reversal turns in the loiter sense.
    const Vec2& tot = field_total[0];
    const double tot_norm = tot.norm();
    if (!have_v_d_prev) {
      v_d_dir = tot_norm > 1e-9 ? Vec2(tot / tot_norm) : Vec2(std::cos(heading[0]), std::sin(heading[0]));
    } else if (tot_norm > 1e-9) {
      const Vec2 want = tot / tot_norm;
      if (v_d_dir.dot(want) >= cos_ref_step) {
        v_d_dir = want;  // within one step's turn
      } else {
        const double cross = v_d_dir.x() * want.y() - v_d_dir.y() * want.x();
        const bool left = std::abs(cross) < 1e-9 ? sc.energy.loiter_counterclockwise : cross > 0.0;
        const double s = left ? sin_ref_step : -sin_ref_step;
        v_d_dir = Vec2(cos_ref_step * v_d_dir.x() - s * v_d_dir.y(), s * v_d_dir.x() + cos_ref_step * v_d_dir.y()).normalized();
      }
    }
    v_d = v_d_dir * ground_speed_along(v_d_dir, in.vehicles[0].trim_airspeed_mps * cos_plan, wind_est[0]);
    if (have_v_d_prev) v_d_dot = saturate((v_d - v_d_prev) / dt, F.max_ref_accel_mps2);
    v_d_prev = v_d;
    have_v_d_prev = true;
  }
}

void Run::separation() {
  // ---- separation: P_ik at the predicted closest approach (SIMD lanes) --
  // For each pair within reach the closest approach within the look-ahead;
  // inside the cut-off, the push P_ik (x_i − x_k) along the horizontal
  // direction of that approach (or of now, or across the relative velocity
  // when the parafoils are stacked), Eq. 22–23.
  // (Its inputs were laid out by sense(): see there.)
  list_pairs();
  kernels.pairs(pair_io, pair_params);
  for (int i = 0; i < n; ++i) {
    rep[i] = Vec2(pair_out[i], pair_out[n + i]);
    nearest_sq[i] = pair_out[2 * n + i];
  }
}

void Run::control() {
  // ---- control: Eq. 18 with limits and priorities (docs/model.md) --------
  const double gs_lead = v[0].norm();
  const double inv_gs_lead = 1.0 / std::max(gs_lead, 0.5);
  const double s_lead_ground = [&] {
    const double gs = gs_lead, vh = va_h[0];
    switch (leader_phase) {
      case Phase::approach:
      case Phase::loiter: return std::max(h_lead, 0.0) * sc.energy.planning_glide_ratio * gs / std::max(vh, 0.1);
      case Phase::downwind:
      case Phase::final_turn:
      case Phase::final_leg: return plan_distance_to_go_m(plan, leader_phase, x[0], sc.energy.loiter_counterclockwise);
      default: return (x[0] - aim[0]).norm();
    }
  }();
  // Stage by stage over the parafoils: each parafoil's chain is long and
  // dependent, and stage by stage the processor overlaps several.
  for (int i = leader_up ? 1 : 0; i < n; ++i) {  // v_svv: the followers' (and solo parafoils') reference
    if (!airborne[i]) continue;
    const Vec2& V_i = field_total[i];
    const double V_i_sq = V_i.squaredNorm();
    const Vec2 dir_i = V_i_sq > 1e-18 ? Vec2(V_i * (1.0 / std::sqrt(V_i_sq)))
                                      : Vec2(std::cos(heading[i]), std::sin(heading[i]));
    v_svv_buf[i] = dir_i * ground_speed_along(dir_i, in.vehicles[i].trim_airspeed_mps * cos_plan, wind_est[i]);
  }
  for (int i = 0; i < n; ++i) {
    if (!airborne[i]) continue;
    const Vec2& V_i = field_total[i];
    const double a = avoid_w[i];
    const Vec2& v_svv = v_svv_buf[i];
    const Vec2 u_obs = obstacle_term_mps2(a * F.k_v_s, F.rho0, V_i, rep[i]);
    if (i == 0) {
      u[i] = velocity_term_mps2(F.lambda_s, 0.0, v[i], Vec2::Zero(), v_d, v_d_dot) + u_obs;
    } else if (leader_up) {
      FollowerInputs fi;
      fi.consensus_error_m = consensus_error_m(graph, i, x.data(), F.offsets_m.data(), airborne.data());
      fi.consensus_velocity_mps = consensus_velocity_mps(graph, i, v.data(), airborne.data());
      fi.v_mps = v[i];
      fi.v_d_mps = v_d;
      fi.v_d_dot_mps2 = v_d_dot;
      fi.svv_mps = V_i;
      fi.v_svv_mps = v_svv;
      fi.repulsion_sum_m = rep[i];
      fi.avoidance_weight = a;
      // Only distances below separation_full_m matter to Eq. 18's priorities.
      fi.nearest_m = nearest_sq[i] < sep_full_sq ? std::sqrt(nearest_sq[i]) : F.separation_full_m;
      u[i] = follower_command_mps2(F, fi);
    } else {
      u[i] = velocity_term_mps2(F.lambda_s, 0.0, v[i], Vec2::Zero(), v_svv, Vec2::Zero()) + u_obs;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (!airborne[i]) continue;

    // Vertical channel: each parafoil's own glide slope to its own aim.
    const double h_i = height_above_aim[i];
    const double gs = i == 0 ? gs_lead : v[i].norm(), vh = va_h[i];
    double tan_gamma_cmd;
    if (i == 0 && (leader_phase == Phase::approach || leader_phase == Phase::loiter)) {
      tan_gamma_cmd = tan_plan;
    } else if (i == 0 || !leader_up) {
      const double s = i == 0 ? s_lead_ground : (x[i] - aim[i]).norm();
      tan_gamma_cmd = glide_slope_command_tan(h_i, s, gs, vh);
    } else {
      // Land when the leader lands: the leader's time to go, flown at this
      // parafoil's own ground speed, is its distance to go.
      tan_gamma_cmd = glide_slope_command_tan(h_i, s_lead_ground * gs * inv_gs_lead, gs, vh);
    }

    tan_gamma[i] = tan_gamma_cmd;
  }
  if (observer) {
    for (int i = 0; i < n; ++i) {
      if (!airborne[i]) continue;
      StepSample smp;
      smp.t_s = t;
      smp.parafoil = i;
      const VehicleState vs = vehicle_state(i);
      smp.state = &vs;
      smp.terrain_m = terrain_height_m(terrain, x[i].x(), x[i].y());
      smp.wind_mps = wind[i];
      smp.svv = field[i];
      smp.formation_error_m = i > 0 && leader_up ? (x[i] - x[0] - F.offsets_m[i]).norm() : 0.0;
      smp.bank_rad = bank_from_turn_rate_rad(turn_rate[i], airspeed[i]);
      smp.phase = leader_up ? leader_phase : Phase::solo;
      observer->on_step(smp);
    }
  }
}

void Run::actuate() {
  // ---- actuate: command pipeline, rate limits, air velocity (lanes) ------
  const std::size_t np = static_cast<std::size_t>(lanes::padded(n));
  double* in_col = act_in.data();
  for (int i = 0; i < n; ++i) {
    if (!airborne[i]) continue;
    in_col[i] = v[i].x();
    in_col[np + i] = v[i].y();
    in_col[2 * np + i] = u[i].x();
    in_col[3 * np + i] = u[i].y();
    in_col[4 * np + i] = wind_est[i].x();
    in_col[5 * np + i] = wind_est[i].y();
    in_col[6 * np + i] = tan_gamma[i];
  }
  kernels.actuate(act_io, dt);
}

void Run::integrate() {
  // ---- formation error while the leader flies ---------------------------
  if (leader_up && n > 1) {
    double sq = 0.0;
    int cnt = 0;
    for (int i = 1; i < n; ++i) {
      if (!airborne[i]) continue;
      sq += (x[i] - x[0] - F.offsets_m[i]).squaredNorm();
      ++cnt;
    }
    if (cnt > 0) {
      formation_sq_sum += sq;
      formation_count += cnt;
      if (std::sqrt(sq / cnt) >= sc.formation_error_bound_m) last_unformed_time = t + dt;
    }
  }

  // ---- integrate (Eq. 1) and detect touchdown ----------------------------
  for (int i = 0; i < n; ++i) {
    if (!airborne[i]) continue;
    const Vec3 p_old = pos[i];
    pos[i] += (va_of(i) + Vec3(wind[i].x(), wind[i].y(), 0.0)) * dt;  // Eq. 1
    if (!finite_state(i)) {
      r.parafoil_status[i] = RunStatus::numerical_failure;
      failed = true;
      continue;
    }
    const Vec3& p = pos[i];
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
    terrain_skip_m[i] -= terrain_skip_slope[i] * flown + std::max(0.0, p_old.z() - p.z());
    terrain_skip_reach_m[i] -= flown;
    if (terrain_skip_m[i] > 0.0 && terrain_skip_reach_m[i] > 0.0) continue;
    const double rise = p.z() - h0;
    const double level = std::isnan(r.min_terrain_clearance_m)
                             ? terrain.strike_height_m
                             : std::max(terrain.strike_height_m, rise - r.min_terrain_clearance_m);
    const double margin = terrain_bound.margin_m(p.x(), p.y(), std::min(rise, level));
    if (margin > 0.0) {
      hold_terrain_off(i, p.x(), p.y(), margin - 1e-6);
      continue;
    }
    const double h_new = terrain_height_m(terrain, p.x(), p.y());
    if (h_new - h0 > terrain.strike_height_m) {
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
    pos[i] = Vec3(td.x(), td.y(), h_td);
    airborne[i] = 0;
    --n_airborne;
    r.touchdown_m[i] = pos[i];
    r.touchdown_time_s[i] = t + f * dt;
    r.landing_error_m[i] = (td.head<2>() - aim[i]).norm();
    r.parafoil_status[i] = h_td - h0 > terrain.strike_height_m ? RunStatus::terrain_strike : RunStatus::landed;
    if (i == 0 && n > 1) {
      double sq = 0.0;
      int cnt = 0;
      for (int j = 1; j < n; ++j) {
        if (!airborne[j]) continue;
        sq += (pos[j].head<2>() - td.head<2>() - F.offsets_m[j]).squaredNorm();
        ++cnt;
      }
      r.final_formation_error_m = cnt > 0 ? std::sqrt(sq / cnt) : 0.0;
      r.formed_time_s = r.final_formation_error_m < sc.formation_error_bound_m ? last_unformed_time : kUnset;
    }
    if (observer) {
      StepSample smp;
      smp.t_s = r.touchdown_time_s[i];
      smp.parafoil = i;
      const VehicleState vs = vehicle_state(i);
      smp.state = &vs;
      smp.terrain_m = h_td;
      smp.wind_mps = wind[i];
      smp.svv = field[i];
      smp.formation_error_m = i == 0 ? 0.0 : (td.head<2>() - x[0] - F.offsets_m[i]).norm();
      smp.bank_rad = bank_from_turn_rate_rad(turn_rate[i], airspeed[i]);
      smp.phase = Phase::landed;
      smp.touchdown = true;
      observer->on_step(smp);
    }
  }

  // ---- separation events on the new positions ----------------------------
  events();
  ++k;
}

void Run::near_pairs(const double* px, const double* py, double reach_m, std::vector<std::int64_t>& out) {
  out.clear();
  const bool sweep = n > all_pairs_up_to && reach_m < std::numeric_limits<double>::max();
  if (!sweep) {  // every airborne pair
    for (int i = 0; i < n; ++i) {
      if (!airborne[i]) continue;
      for (int j = i + 1; j < n; ++j)
        if (airborne[j]) out.push_back(static_cast<std::int64_t>(i) * n + j);
    }
    return;
  }
  // Sort and sweep along x: a pair further apart than the reach on x or on y
  // is further apart than the reach.
  by_x.clear();
  for (int i = 0; i < n; ++i)
    if (airborne[i]) by_x.push_back(i);
  std::sort(by_x.begin(), by_x.end(), [px](int a, int b) { return px[a] < px[b] || (px[a] == px[b] && a < b); });
  const std::size_t m = by_x.size();
  for (std::size_t a = 0; a < m; ++a) {
    const int i = by_x[a];
    for (std::size_t b = a + 1; b < m && px[by_x[b]] - px[i] <= reach_m; ++b) {
      const int j = by_x[b];
      if (std::fabs(py[j] - py[i]) > reach_m) continue;
      out.push_back(i < j ? static_cast<std::int64_t>(i) * n + j : static_cast<std::int64_t>(j) * n + i);
    }
  }
  std::sort(out.begin(), out.end());  // (i, j) in order: the sums and the first pair at a minimum depend on it
}

void Run::list_pairs() {
  // Two parafoils are in reach of each other's push when within the cut-off
  // plus their closing speed times the look-ahead; the closing speed is at
  // most twice the largest deviation from the mean velocity. A pair out of
  // reach contributes nothing (lanes::PairIo), so leaving it out changes no
  // bit; the margin keeps a pair the push's own test would keep.
  double reach_m = std::numeric_limits<double>::max();
  if (n > all_pairs_up_to) {
    double mx = 0.0, my = 0.0, mz = 0.0;
    int up = 0;
    for (int i = 0; i < n; ++i) {
      if (!airborne[i]) continue;
      mx += pair_v[i];
      my += pair_v[n + i];
      mz += pair_v[2 * n + i];
      ++up;
    }
    if (up > 0) {
      mx /= up;
      my /= up;
      mz /= up;
    }
    double dev_sq = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!airborne[i]) continue;
      const double ex = pair_v[i] - mx, ey = pair_v[n + i] - my, ez = pair_v[2 * n + i] - mz;
      dev_sq = std::max(dev_sq, ex * ex + ey * ey + ez * ez);
    }
    const double reach = F.repulsion_cutoff_m + 2.0 * std::sqrt(dev_sq) * F.separation_lookahead_s;
    if (std::isfinite(reach)) reach_m = reach * (1.0 + 1e-6) + 1e-3;
  }
  near_pairs(pair_p.data(), pair_p.data() + n, reach_m, pair_keys);
  pair_first.clear();
  pair_second.clear();
  for (std::int64_t key : pair_keys) {
    pair_first.push_back(static_cast<std::int32_t>(key / n));
    pair_second.push_back(static_cast<std::int32_t>(key % n));
  }
  pair_io.n_pairs = static_cast<int>(pair_first.size());
  pair_io.first = pair_first.data();
  pair_io.second = pair_second.data();
}

/// Sets parafoil i's hold-off for a margin found at (x, y): of a few reaches,
/// the one that lets it fly furthest before the next look at the bound.
void Run::hold_terrain_off(int i, double x_m, double y_m, double margin_m) {
  double best_flight = -1.0;
  for (double reach_m = 25.0; reach_m <= 1600.0; reach_m *= 4.0) {
    const double slope = terrain_bound.slope_within(x_m, y_m, reach_m);
    const double flight = slope > 0.0 ? std::min(reach_m, margin_m / slope) : reach_m;
    if (flight > best_flight) {
      best_flight = flight;
      terrain_skip_slope[i] = slope;
      // Flown |Δx|+|Δy| bounds the distance from (x, y); a little is kept back for its rounding.
      terrain_skip_reach_m[i] = reach_m * (1.0 - 1e-9);
    }
  }
  terrain_skip_m[i] = margin_m;
}

void Run::events() {
  // Only pairs that can set a new minimum or be within the near-miss (and so
  // the collision) distance, and pairs flagged at their last step so that the
  // flag is cleared: the rest change nothing. The margin covers rounding.
  const double level_sq = std::max({min_separation_sq, near_miss_sq, collision_sq});
  const double reach_m = std::isfinite(level_sq) ? std::sqrt(level_sq) * (1.0 + 1e-6) + 1e-3
                                                 : std::numeric_limits<double>::max();
  if (n > all_pairs_up_to) {
    for (int i = 0; i < n; ++i) {
      event_x[i] = pos[i].x();
      event_y[i] = pos[i].y();
    }
  }
  near_pairs(event_x.data(), event_y.data(), reach_m, event_keys);
  if (n > all_pairs_up_to && !flagged.empty()) {
    std::size_t keep = 0;
    for (std::int64_t key : flagged) {
      const int i = static_cast<int>(key / n), j = static_cast<int>(key % n);
      if (!in_collision[key] && !in_near[key]) continue;  // cleared at its last step
      if (!airborne[i] || !airborne[j]) continue;  // a landed pair keeps its flags, as it is never looked at again
      event_keys.push_back(key);
      flagged[keep++] = key;
    }
    flagged.resize(keep);
    std::sort(event_keys.begin(), event_keys.end());
    event_keys.erase(std::unique(event_keys.begin(), event_keys.end()), event_keys.end());
  }
  for (std::int64_t key : event_keys) {
    const int i = static_cast<int>(key / n), j = static_cast<int>(key % n);
    const double d2 = (pos[i] - pos[j]).squaredNorm();
    if (d2 < min_separation_sq) {
      min_separation_sq = d2;
      r.min_separation_m = std::sqrt(d2);
      r.min_separation_pair = {i, j};
      r.min_separation_time_s = t + dt;
    }
    const std::size_t ij = static_cast<std::size_t>(key);
    const bool coll = d2 < collision_sq, near = d2 < near_miss_sq;
    if (coll && !in_collision[ij]) ++r.collision_events;
    if (near && !in_near[ij]) ++r.near_miss_events;
    if ((coll || near) && !in_collision[ij] && !in_near[ij] && n > all_pairs_up_to) flagged.push_back(key);
    in_collision[ij] = coll;
    in_near[ij] = near;
  }
}

RunResult Run::finish() {
  r.steps = k;
  double last_td = 0.0;
  for (int i = 0; i < n; ++i) {
    if (airborne[i] && r.parafoil_status[i] != RunStatus::numerical_failure)
      r.parafoil_status[i] = failed ? RunStatus::numerical_failure : RunStatus::timeout;
    if (!std::isnan(r.touchdown_time_s[i])) last_td = std::max(last_td, r.touchdown_time_s[i]);
  }
  r.flight_time_s = n_airborne > 0 ? t : last_td;
  r.formation_rms_error_m = formation_count > 0 ? std::sqrt(formation_sq_sum / static_cast<double>(formation_count)) : 0.0;
  // tan(bank) = V φ̇ / g is monotonic in V|φ̇|: the lanes keep its maximum, atan is taken once.
  double max_turn_accel = 0.0;  // [m/s²]
  for (int i = 0; i < n; ++i) max_turn_accel = std::max(max_turn_accel, max_turn_accel_seen[i]);
  r.max_bank_deg = std::atan(max_turn_accel / kGravity_mps2) * 180.0 / kPi;

  r.status = RunStatus::landed;
  for (RunStatus s : r.parafoil_status)
    if (s == RunStatus::numerical_failure) r.status = RunStatus::numerical_failure;
  if (r.status != RunStatus::numerical_failure) {
    for (RunStatus s : r.parafoil_status)
      if (s == RunStatus::terrain_strike) r.status = RunStatus::terrain_strike;
  }
  if (r.status == RunStatus::landed) {
    for (RunStatus s : r.parafoil_status)
      if (s == RunStatus::timeout) r.status = RunStatus::timeout;
  }
  return r;
}

}  // namespace

RunResult simulate(const Scenario& sc, const RunInputs& in, StepObserver* observer, lanes::Isa isa, PairSearch pairs) {
  Run run(sc, in, observer, isa, pairs);
  while (run.begin_step()) {
    run.sense();
    run.guide();
    run.separation();
    run.control();
    run.actuate();
    run.integrate();
  }
  return run.finish();
}

}  // namespace pfmc
