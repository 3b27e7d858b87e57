// One run: a pure function of (Scenario, RunInputs) that returns the run
// record of docs/model.md §10. The step is sense → guide → control → actuate →
// integrate → detect events.
//
// Thread safety: simulate() touches nothing but its arguments and locals, so
// any number of threads may call it at once on shared const Scenario objects.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/energy.hpp"
#include "core/lanes.hpp"
#include "core/scenario.hpp"
#include "core/svv.hpp"
#include "core/vehicle.hpp"

namespace pfmc {

/// `watchdog`: stopped by the wall-clock limit a campaign may set
/// (--run-timeout-s), so its outcome depends on the machine, not only on its inputs.
enum class RunStatus : std::uint8_t { landed, terrain_strike, timeout, numerical_failure, watchdog };
const char* status_name(RunStatus s);

inline constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

/// The run record (docs/model.md §10). Fields start as sentinels (NaN, −1) so that a
/// field nobody filled is visible.
struct RunResult {
  RunStatus status = RunStatus::numerical_failure;
  std::vector<RunStatus> parafoil_status;
  std::vector<double> landing_error_m;       ///< horizontal distance touchdown → own aim; NaN if not landed
  std::vector<Vec3> touchdown_m;             ///< NaN if not landed
  std::vector<double> touchdown_time_s;      ///< NaN if not landed
  double min_separation_m = kUnset;          ///< 3-D, over airborne pairs and time
  std::array<int, 2> min_separation_pair{-1, -1};
  double min_separation_time_s = kUnset;
  int collision_events = 0;                  ///< entries of a pair below the collision distance
  int near_miss_events = 0;                  ///< entries below the near-miss distance (collisions included)
  double min_terrain_clearance_m = kUnset;   ///< z − h over ground higher than h0 + strike height; NaN if never over one
  double formation_rms_error_m = kUnset;     ///< RMS slot error over followers and steps while the leader flies
  double final_formation_error_m = kUnset;   ///< RMS slot error when the leader touches down
  double formed_time_s = kUnset;             ///< from here to the leader's touchdown the RMS error stays below the bound
  double max_bank_deg = kUnset;
  double flight_time_s = kUnset;             ///< last touchdown (or the end of the run)
  std::int64_t steps = 0;
  std::vector<std::int64_t> avoidance_steps_per_peak;  ///< parafoil-steps with a non-zero V_P from each peak (the peak dominating the region's nearest boundary point)
  std::int64_t avoidance_steps = 0;          ///< parafoil-steps with a non-zero V_P
  double max_avoidance_mps = 0.0;            ///< largest |V_P| over parafoils and steps
  double min_contour_distance_m = kUnset;    ///< closest signed distance to an obstacle boundary seen (negative inside); NaN if none was ever in reach
  /// Per parafoil, for a terrain strike: the leader's phase then (a Phase), else −1.
  std::vector<std::int8_t> strike_phase;
  /// Per parafoil, for a terrain strike: 1 if the struck point lay inside the
  /// obstacle set at the level the parafoil last saw one, 0 if not (or none seen), else −1.
  std::vector<std::int8_t> strike_seen;
};

/// What one parafoil did in one step, for trajectory writers and tests.
struct StepSample {
  double t_s = 0.0;
  int parafoil = 0;
  const VehicleState* state = nullptr;
  double terrain_m = 0.0;
  Vec2 wind_mps = Vec2::Zero();
  double wind_z_mps = 0.0;          ///< vertical gust [m/s]
  SvvField svv;
  double formation_error_m = 0.0;   ///< |x_i − x_0 − h_i| (0 for the leader)
  double bank_rad = 0.0;
  Phase phase = Phase::homing;
  bool touchdown = false;           ///< this is the interpolated touchdown row
};

/// Receives every parafoil's sample each step. Called on the simulating thread.
class StepObserver {
 public:
  virtual ~StepObserver() = default;
  virtual void on_step(const StepSample& sample) = 0;
};

/// Which pairs the separation stage and the separation events look at.
enum class PairSearch : std::uint8_t {
  near,  ///< formations over 12: only pairs that can interact this step (the default)
  all,   ///< every airborne pair every step: the reference `near` is tested against
};

/// Throws std::invalid_argument, naming every field at fault and what was
/// expected, when (scenario, inputs) do not describe a run: sizes that
/// disagree with n_parafoils, an edge outside the formation, a follower the
/// leader cannot reach, a non-positive step, time constant or scale, a
/// vehicle whose limits are out of order. These would index out of bounds or
/// divide by zero. A non-finite state is not rejected: it ends the run as
/// `numerical_failure`, a record like any other. The ranges a configuration
/// file must respect are checked, with file and key, when it is read.
void validate(const Scenario& scenario, const RunInputs& inputs);

/// Simulates one run (core/step.hpp), its vector stages on instruction set
/// `isa` (or the widest this processor runs, if it cannot run `isa`). Every
/// set, and either pair search, gives the same record.
/// Calls validate() first. A non-finite state ends the run as
/// `numerical_failure`; a run not landed by time_limit_s ends as `timeout`.
/// Never throws for numerical reasons. With `wall_clock_limit_s` > 0 a run
/// still flying after that much wall-clock time stops and ends as
/// `watchdog` (its parafoils still airborne too): the one way a record can
/// depend on the machine, so it is off (0) unless asked for.
RunResult simulate(const Scenario& scenario, const RunInputs& inputs, StepObserver* observer = nullptr,
                   lanes::Isa isa = lanes::widest_isa(), PairSearch pairs = PairSearch::near,
                   double wall_clock_limit_s = 0.0);

}  // namespace pfmc
