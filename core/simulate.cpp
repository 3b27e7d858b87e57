#include "core/simulate.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "core/formation.hpp"
#include "core/obstacle_field.hpp"
#include <chrono>

#include "core/step.hpp"

namespace pfmc {

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::landed: return "landed";
    case RunStatus::terrain_strike: return "terrain_strike";
    case RunStatus::timeout: return "timeout";
    case RunStatus::numerical_failure: return "numerical_failure";
    case RunStatus::watchdog: return "watchdog";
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

/// Collects what is wrong with a scenario and its inputs, one line each.
class Problems {
 public:
  void need(bool ok, const std::string& key, const std::string& expected, const std::string& got) {
    if (!ok) text_ += "\n  " + key + ": expected " + expected + ", got " + got;
  }
  void count(std::size_t size, int n, const std::string& key) {
    need(static_cast<int>(size) == n, key, std::to_string(n) + " entries (one per parafoil)", std::to_string(size));
  }
  void positive(double v, const std::string& key) { need(v > 0.0 && std::isfinite(v), key, "a finite number > 0", show(v)); }
  static std::string show(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

}  // namespace

void validate(const Scenario& sc, const RunInputs& in) {
  Problems p;
  const int n = sc.n_parafoils;
  p.need(n >= 1, "scenario.n_parafoils", "at least 1", std::to_string(n));
  if (n < 1) throw std::invalid_argument("invalid run:" + p.text());
  p.count(sc.vehicles.size(), n, "scenario.vehicles");
  p.count(sc.release.size(), n, "scenario.release");
  p.count(sc.formation.offsets_m.size(), n, "scenario.formation.offsets_m");
  p.count(sc.formation.landing_offsets_m.size(), n, "scenario.formation.landing_offsets_m");
  p.count(in.vehicles.size(), n, "inputs.vehicles");
  p.count(in.release.size(), n, "inputs.release");
  p.positive(sc.dt_s, "scenario.dt_s");
  p.positive(sc.time_limit_s, "scenario.time_limit_s");
  p.positive(sc.wind_estimate_tau_s, "scenario.wind_estimate_tau_s");
  if (sc.wind_estimate == WindEstimate::sensed) p.positive(sc.sensors.interval_s, "scenario.sensors.interval_s");
  p.positive(sc.energy.planning_glide_ratio, "scenario.energy.planning_glide_ratio");
  p.positive(sc.energy.loiter_radius_m, "scenario.energy.loiter_radius_m");
  p.positive(sc.energy.final_turn_radius_m, "scenario.energy.final_turn_radius_m");
  p.positive(sc.svv.buffer_m, "scenario.svv.buffer_m");
  p.positive(sc.svv.omega_mps, "scenario.svv.omega_mps");
  p.positive(sc.svv.min_distance_m, "scenario.svv.min_distance_m");
  p.need(sc.svv.alpha >= 0.0 && sc.svv.alpha < sc.svv.beta, "scenario.svv.alpha", "0 <= alpha < beta",
         Problems::show(sc.svv.alpha));
  p.positive(sc.gusts.paper_knot_interval_s, "scenario.gusts.paper_knot_interval_s");
  p.positive(sc.gusts.dryden_sweep_speed_mps, "scenario.gusts.dryden_sweep_speed_mps");
  if (sc.gusts.field == GustField::correlated && sc.gusts.model != GustModelKind::none) {
    p.need(sc.gusts.model == GustModelKind::dryden, "scenario.gusts.field", "a correlated field of model dryden",
           name_of(kGustModels, sc.gusts.model));
    p.need(sc.gusts.field_modes >= 1, "scenario.gusts.field_modes", "at least one mode", std::to_string(sc.gusts.field_modes));
    p.positive(sc.gusts.field_length_m, "scenario.gusts.field_length_m");
    p.positive(sc.gusts.field_min_wavelength_m, "scenario.gusts.field_min_wavelength_m");
    p.positive(sc.gusts.field_sample_interval_s, "scenario.gusts.field_sample_interval_s");
    p.positive(sc.gusts.field_low_length_m, "scenario.gusts.field_low_length_m");
    p.need(sc.gusts.field_eddy_speed_mps >= 0.0, "scenario.gusts.field_eddy_speed_mps", ">= 0",
           Problems::show(sc.gusts.field_eddy_speed_mps));
  }
  p.need(sc.collision_distance_m >= 0.0 && sc.near_miss_distance_m >= 0.0, "scenario.collision_distance_m",
         "distances >= 0", Problems::show(sc.collision_distance_m));
  for (std::size_t k = 0; k < sc.formation.edges.size(); ++k) {
    const Edge& e = sc.formation.edges[k];
    const std::string key = "scenario.formation.edges[" + std::to_string(k) + "]";
    p.need(e.to >= 0 && e.to < n && e.from >= 0 && e.from < n && e.to != e.from, key,
           "two different parafoils in [0, " + std::to_string(n - 1) + "]",
           std::to_string(e.from) + " -> " + std::to_string(e.to));
    p.need(e.weight >= 0.0 && std::isfinite(e.weight), key + ".weight", "a finite weight >= 0", Problems::show(e.weight));
  }
  for (std::size_t i = 0; i < in.vehicles.size(); ++i) {
    const VehicleParams& v = in.vehicles[i];
    const std::string key = "inputs.vehicles[" + std::to_string(i) + "]";
    p.positive(v.response_time_s, key + ".response_time_s");
    p.positive(v.min_airspeed_mps, key + ".min_airspeed_mps");
    p.need(v.min_airspeed_mps <= v.trim_airspeed_mps && v.trim_airspeed_mps <= v.max_airspeed_mps,
           key + ".trim_airspeed_mps", "min_airspeed_mps <= trim <= max_airspeed_mps",
           Problems::show(v.trim_airspeed_mps));
    p.need(v.steep_glide_ratio > 0.0 && v.steep_glide_ratio < v.shallow_glide_ratio, key + ".steep_glide_ratio",
           "0 < steep < shallow_glide_ratio", Problems::show(v.steep_glide_ratio));
    p.positive(v.max_turn_rate_rad_s, key + ".max_turn_rate_rad_s");
    p.positive(v.max_bank_rad, key + ".max_bank_rad");
    p.positive(v.max_gamma_rate_rad_s, key + ".max_gamma_rate_rad_s");
    p.positive(v.max_airspeed_rate_mps2, key + ".max_airspeed_rate_mps2");
  }
  p.need(in.terrain.peaks.size() <= static_cast<std::size_t>(ObstacleField::kMaxPeaks), "inputs.terrain.peaks",
         "at most " + std::to_string(ObstacleField::kMaxPeaks) + " peaks", std::to_string(in.terrain.peaks.size()));
  p.need(sc.svv.lookahead_s >= 0.0 && std::isfinite(sc.svv.lookahead_s), "scenario.svv.lookahead_s",
         "a finite number >= 0", Problems::show(sc.svv.lookahead_s));
  for (std::size_t k = 0; k < in.terrain.peaks.size(); ++k) {
    const Peak& q = in.terrain.peaks[k];
    const std::string key = "inputs.terrain.peaks[" + std::to_string(k) + "]";
    p.positive(q.xs_m, key + ".xs_m");
    p.positive(q.ys_m, key + ".ys_m");
  }
  if (p.text().empty() && n > 1) {
    const std::vector<int> lost = unreachable_followers(n, sc.formation.edges);
    std::string l;
    for (int i : lost) l += (l.empty() ? "" : ", ") + std::to_string(i);
    p.need(lost.empty(), "scenario.formation.edges", "a graph reaching every follower from the leader",
           "followers " + l + " unreachable");
  }
  if (!p.text().empty()) throw std::invalid_argument("invalid run:" + p.text());
}

RunResult simulate(const Scenario& sc, const RunInputs& in, StepObserver* observer, lanes::Isa isa, PairSearch pairs,
                   double wall_clock_limit_s) {
  using Clock = std::chrono::steady_clock;
  const Model m = compile_model(sc, in, isa, pairs);
  State s = initial_state(m);
  const bool watched = wall_clock_limit_s > 0.0;
  const Clock::time_point deadline =
      watched ? Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wall_clock_limit_s))
              : Clock::time_point{};
  while (begin_step(m, s)) {
    // The clock is read every 64 steps: a few nanoseconds a step, and a run stops within 64 steps of its limit.
    if (watched && s.k % 64 == 0 && Clock::now() >= deadline) {
      s.watchdog = true;
      break;
    }
    sense(m, s);
    guide(m, s);
    separate(m, s);
    control(m, s);
    actuate(m, s);
    // Every column of a row at one instant: the position at t, and the air
    // velocity and wind that carry it from t to t + Δt (Eq. 1).
    if (observer) observe(m, s, *observer, false);
    integrate(m, s);
    events(m, s);
    if (observer) observe(m, s, *observer, true);
  }
  return finish(m, s);
}

}  // namespace pfmc
