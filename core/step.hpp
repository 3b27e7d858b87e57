// The step of docs/model.md §10 as stages over two objects: a Model, compiled
// once per run from (Scenario, RunInputs) and never changed, and a State, the
// single home of everything that changes (every parafoil's state whatever the
// instruction set, the wind estimate, the leader's phase, the record so far).
// simulate() is
//
//   Model m = compile_model(scenario, inputs, isa, pairs);
//   State s = initial_state(m);
//   while (begin_step(m, s)) { sense; guide; separate; control; actuate; integrate; events; }
//   return finish(m, s);
//
// Each stage reads what the stages before it in the same step wrote to the
// State, so a test can run a stage alone on a State it built or copied.
// The State is a value: copying one mid-run and stepping both copies gives
// the same run twice.
#pragma once

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "core/energy.hpp"
#include "core/formation.hpp"
#include "core/lanes.hpp"
#include "core/obstacle_field.hpp"
#include "core/route.hpp"
#include "core/simulate.hpp"
#include "core/svv.hpp"
#include "core/terrain.hpp"
#include "core/wind.hpp"

namespace pfmc {

/// What does not change during a run. Refers to the scenario and inputs it
/// was compiled from, which must outlive it.
struct Model {
  /// The members that need (sc, in); compile_model() fills in the rest.
  Model(const Scenario& sc, const RunInputs& in, lanes::Isa isa, PairSearch pairs);

  const Scenario& sc;
  const RunInputs& in;
  int n = 0;        ///< parafoils
  int np = 0;       ///< lanes::padded(n): the length of every lane column
  double dt_s = 0.0;
  const lanes::Kernels& kernels;
  /// Formations up to this size look at every pair: a sort costs more than it saves.
  static constexpr int kAllPairsUpTo = 12;
  /// Larger formations' pair lists are made this much wider than the reach and
  /// kept while the parafoils' relative motion stays inside it [m].
  static constexpr double kPairSkin_m = 20.0;
  int all_pairs_up_to = kAllPairsUpTo;  ///< or every formation, for PairSearch::all
  Graph graph;
  ObstacleField obstacles;
  TerrainBound terrain_bound;
  MeanWindField mean_wind;
  double h0_m = 0.0;               ///< terrain base
  int n_peaks = 0;
  double obstacle_reach_m = 0.0;   ///< obstacles are looked for this far beyond their contour (plus the look-ahead)
  /// Per parafoil: svv.closing_lookahead_s as used [s], and the farthest its
  /// own air velocity carries it in that time [m].
  std::vector<double> closing_lookahead_s, closing_reach_m;
  /// The summed search is held off while a parafoil stays within this
  /// horizontal travel [m] and obstacle-level drop [m] of a bound that saw nothing.
  static constexpr double kObstacleSkin_m = 150.0, kObstacleLevelSkin_m = 60.0;
  double tan_plan = 0.0;           ///< tan of the planning glide (negative)
  double cos_plan = 1.0;
  double cos_shallow_lead = 1.0;   ///< cos of the leader's shallowest glide
  std::vector<Vec2> aim_m;         ///< each parafoil's aim point: target + landing offset
  double aim_z_m = 0.0;
  Vec2 forecast_wind_mps = Vec2::Zero();
  EnergyPlan plan;                 ///< the leader's, fixed at release from the forecast
  Phase first_phase = Phase::homing;
  double est_gain = 0.0;           ///< the low-pass wind estimate's gain per step
  int sensor_steps = 1;            ///< `sensed`: steps between measurements
  int gps_delay_steps = 0;         ///< `sensed`: the GPS velocity's age in steps
  double sensor_gain = 0.0;        ///< `sensed`: the low-pass gain per measurement
  double cos_ref_step = 1.0, sin_ref_step = 0.0;  ///< v_d's largest turn in one step
  double sep_full_sq_m2 = 0.0, collision_sq_m2 = 0.0, near_miss_sq_m2 = 0.0;
  lanes::PairParams pair_params{};
  /// The actuation's ten per-vehicle constant columns, each np long (lanes::ActuateIo's order).
  std::vector<double> veh_consts;
};

/// Compiles the run's model. Throws std::invalid_argument (validate()) for
/// inputs that do not describe a run.
Model compile_model(const Scenario& sc, const RunInputs& in, lanes::Isa isa = lanes::widest_isa(),
                    PairSearch pairs = PairSearch::near);

/// Everything that changes during a run. Per-parafoil arrays have n entries,
/// or np where a kernel reads them as a lane column (padding inactive).
struct State {
  explicit State(GustGenerator g) : gusts(std::move(g)) {}

  // ---- the parafoils (Eq. 1, 7–8) -----------------------------------------
  std::vector<Vec3> pos_m;
  std::vector<double> heading_rad, gamma_rad, airspeed_mps, turn_rate_rad_s;  // np
  std::vector<double> va_x_mps, va_y_mps, va_z_mps, va_h_mps;  // air velocity and V cos γ (np)
  std::vector<double> max_turn_accel_seen_mps2;                // running max of V |φ̇| (np)
  std::vector<char> airborne;
  int n_airborne = 0;
  std::vector<Vec2> wind_est_mps;  ///< what guidance believes the wind is (a filter's state)
  // `sensed` estimate: per parafoil its sensor noise stream, heading bias
  // [rad] and the last gps_delay_steps + 1 ground velocities (a ring).
  std::vector<Engine> sensor_engine;
  std::vector<double> heading_bias_rad;
  std::vector<Vec2> gps_ring_mps;
  GustGenerator gusts;

  // ---- guidance memory --------------------------------------------------
  Phase leader_phase = Phase::homing;
  Vec2 v_d_prev_mps = Vec2::Zero();
  /// The leader's glide command of the step before asked for a slope shallower than it can fly.
  bool leader_short = false;
  Vec2 v_d_dir = Vec2(1.0, 0.0);  ///< unit direction of v_d
  bool have_v_d_prev = false;

  // ---- the step's values, written by one stage and read by later ones -----
  std::int64_t k = 0;  ///< step index
  double t_s = 0.0;
  std::vector<Vec2> x_m, v_mps, wind_mps, gust_mps;  ///< horizontal position, ground velocity, wind
  std::vector<double> vz_mps, height_agl_m, height_above_aim_m;
  std::vector<double> gust_z_mps;  ///< vertical gust (a correlated field's; else 0) [m/s]
  std::vector<SvvField> field;       ///< kept for the observer only
  std::vector<Vec2> field_total_mps; ///< the SVV resultant V_i
  std::vector<double> avoid_w;       ///< avoidance priority a_i ∈ [0, 1]
  std::vector<Obstacle> obs_buf;     ///< n × obstacles.capacity()
  std::vector<unsigned char> peak_active;
  std::vector<EscapeMemory> escape;  ///< per parafoil: Eq. 17's escape sides kept
  /// The summed search's hold-off per parafoil: whether a bound saw nothing,
  /// the point it looked from (it holds within Model::kObstacleSkin_m of
  /// it), the lowest obstacle level it covered [m above h0], and the
  /// look-ahead reach beyond the buffer it allowed for [m].
  std::vector<char> obstacle_skip;
  std::vector<double> obstacle_skip_level_m, obstacle_skip_reach_m;
  std::vector<Vec2> obstacle_skip_at_m;
  std::vector<ObstacleTrack> obstacle_track;  ///< what each parafoil's summed search follows
  /// Per parafoil, its route round terrain (svv.route) and the next waypoint:
  /// kRouteUnplanned until it is first en route, the route's size once it is
  /// done or none was needed. The grid is made when the first route is.
  static constexpr int kRouteUnplanned = -1;
  std::vector<std::vector<Vec2>> route_m;
  std::vector<char> en_route;  ///< per parafoil, this step: homing or approach behind a flying leader, or still on its route
  std::vector<int> route_next;
  RouteGrid route_grid;
  /// The obstacle level [m above h0] when each parafoil last had an obstacle
  /// within reach (NaN: never), for the record of a strike.
  std::vector<double> last_seen_level_m;
  bool leader_up = false;
  double h_lead_m = 0.0;             ///< leader's height above its aim
  Vec2 v_d_mps = Vec2::Zero(), v_d_dot_mps2 = Vec2::Zero();
  std::vector<Vec2> rep_m;           ///< Σ_k P_ik (x_i − x_k) at the predicted closest approach
  std::vector<double> nearest_sq_m2; ///< squared predicted closest approach to anyone
  std::vector<Vec2> u_mps2, v_svv_mps;
  std::vector<double> tan_gamma_cmd;
  std::vector<int> touched_down;     ///< parafoils that touched down this step, in order

  // ---- lane columns and the pair lists -----------------------------------
  std::vector<std::int64_t> active;   ///< −1 airborne, 0 not (np)
  std::vector<double> act_in;         ///< the actuation's seven input columns (np each)
  std::vector<double> pair_p, pair_v, pair_out, pair_scratch;
  std::vector<double> pair_slack_m;  ///< deviation from the mean velocity × look-ahead [m]
  bool list_made = false;              ///< pair_keys is a list made with the skin (formations over 12)
  std::vector<double> list_p0, list_slack0_m;  ///< positions (as pair_p) and slacks when it was made [m]
  std::int64_t pair_lists_made = 0;    ///< how often the separation stage made its pair list
  std::vector<std::int64_t> pair_masks;
  std::vector<std::int32_t> pair_first, pair_second;
  std::vector<std::int64_t> pair_keys, event_keys;  ///< pairs looked at, (i << 32) | j
  std::vector<std::int64_t> flagged;  ///< pairs within the near-miss distance at their last step
  /// The neighbour search's sweep: its axis, and the airborne parafoils in order along it.
  struct Sweep {
    bool along_y = false;
    std::vector<int> order;
    int listed_airborne = -1;  ///< without a sweep: the airborne count the list was made for
  };
  Sweep sweep_separate, sweep_events;
  std::vector<int> bucket_count;                ///< n + 1, the neighbour search's counting sort
  std::vector<std::int64_t> pair_found;         ///< the neighbour search's pairs before sorting
  std::vector<double> event_x_m, event_y_m, event_z_m;

  // ---- the terrain test's hold-off (integrate) ----------------------------
  // The margin left [m], the bound's slope near where it was found [m/m], and
  // the |Δx|+|Δy| still inside that reach [m].
  std::vector<double> terrain_skip_m, terrain_skip_slope, terrain_skip_reach_m;

  // ---- the record so far ---------------------------------------------------
  RunResult r;
  double min_separation_sq_m2 = std::numeric_limits<double>::infinity();
  std::vector<unsigned char> in_collision, in_near;  ///< n × n, per pair
  double formation_sq_sum_m2 = 0.0;
  std::int64_t formation_count = 0;
  double last_unformed_time_s = 0.0;
  bool failed = false;
  bool watchdog = false;  ///< stopped by the wall-clock limit (simulate())

  /// Parafoil i's state as one struct.
  VehicleState vehicle(int i) const;
};

/// The state at release.
State initial_state(const Model& m);

/// Starts step s.k; false once the run is over (nothing airborne, a numerical
/// failure, or the time limit).
bool begin_step(const Model& m, State& s);
/// Winds (mean, gusts) and the wind estimate; ground velocities.
void sense(const Model& m, State& s);
/// The leader's phase, each parafoil's SVV field and avoidance priority, and
/// the formation reference v_d (Eq. 10–17).
void guide(const Model& m, State& s);
/// The separation push of every pair in reach (Eq. 22–23).
void separate(const Model& m, State& s);
/// Horizontal acceleration commands (Eq. 18–21) and glide-slope commands.
void control(const Model& m, State& s);
/// Command pipeline and rate limits (Eq. 7–8), the new air velocity.
void actuate(const Model& m, State& s);
/// Position (Eq. 1), formation error, terrain clearance and touchdown.
void integrate(const Model& m, State& s);
/// Minimum separation, collision and near-miss entries on the new positions; ends the step.
void events(const Model& m, State& s);
/// Reports this step's samples: every airborne parafoil after control(), or
/// the touchdown rows after events() when `touchdowns`.
void observe(const Model& m, const State& s, StepObserver& observer, bool touchdowns);
/// The run's record.
RunResult finish(const Model& m, State& s);

}  // namespace pfmc
