#include "montecarlo/record_fields.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include "core/energy.hpp"
#include "core/scenario.hpp"
#include "montecarlo/record.hpp"

namespace pfmc {

using nlohmann::json;

json record_number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

namespace {

json numbers(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(record_number(x));
  return a;
}

double number(const json& record, const char* key) {
  const auto it = record.find(key);
  return it != record.end() && it->is_number() ? it->get<double>() : std::nan("");
}

/// Mean and max of the finite landing errors of a record, in parafoil order
/// (the order fixes the rounding of the sum, so every reader gets the same bits).
struct LandingErrors {
  double mean = std::nan(""), max = std::nan("");
};
LandingErrors landing_errors(const json& record) {
  LandingErrors out;
  const auto it = record.find("landing_error_m");
  if (it == record.end() || !it->is_array()) return out;
  double sum = 0.0;
  int n = 0;
  for (const json& e : *it) {
    if (!e.is_number()) continue;
    const double v = e.get<double>();
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
    out.max = std::isnan(out.max) ? v : std::max(out.max, v);
  }
  if (n) out.mean = sum / n;
  return out;
}

bool status_is(const json& record, const char* s) {
  const auto it = record.find("status");
  return it != record.end() && it->is_string() && it->get<std::string>() == s;
}

int count(const json& record, const char* key) {
  const auto it = record.find(key);
  return it != record.end() && it->is_number_integer() ? it->get<int>() : 0;
}

using F = FieldOrigin;
using S = Summarised;
using B = Better;

// The table. Its order is the schema's and that of compare's metric list
// (compare seeds each metric's bootstrap stream by its position there, so a
// new metric goes after the existing ones of its kind to leave their
// intervals unchanged). Records write their keys in name order whatever
// this order is (nlohmann::json objects are sorted).
const std::array<RecordField, 29> kFields = {{
    {"status", "", "run status: landed, terrain_strike, timeout, numerical_failure or watchdog (the first that "
                   "applies of numerical_failure > watchdog > terrain_strike > timeout > landed; watchdog: stopped by "
                   "the wall-clock limit --run-timeout-s)",
     F::result, S::category, B::none, [](const RunResult& r) { return json(status_name(r.status)); }},
    {"parafoil_status", "", "per parafoil: landed, terrain_strike, timeout, numerical_failure or watchdog", F::result, S::none,
     B::none,
     [](const RunResult& r) {
       json a = json::array();
       for (RunStatus s : r.parafoil_status) a.push_back(status_name(s));
       return a;
     }},
    {"landing_error_m", "m", "per parafoil, horizontal distance from the touchdown point to its own aim; null if not down",
     F::result, S::per_parafoil, B::none, [](const RunResult& r) { return numbers(r.landing_error_m); }},
    {"touchdown_m", "m", "per parafoil, interpolated touchdown point [x, y, z]; null if not down", F::result, S::none,
     B::none,
     [](const RunResult& r) {
       json a = json::array();
       for (const Vec3& p : r.touchdown_m)
         a.push_back(std::isfinite(p.x()) ? json::array({p.x(), p.y(), p.z()}) : json(nullptr));
       return a;
     }},
    {"touchdown_time_s", "s", "per parafoil, interpolated touchdown time; null if not down", F::result, S::none, B::none,
     [](const RunResult& r) { return numbers(r.touchdown_time_s); }},
    {"min_separation_m", "m", "smallest 3-D distance between two airborne parafoils, sampled at the end of each step "
                              "(null with a single parafoil)",
     F::result, S::per_run, B::higher, [](const RunResult& r) { return record_number(r.min_separation_m); }},
    {"min_separation_pair", "", "the two parafoils of min_separation_m; null if none", F::result, S::none, B::none,
     [](const RunResult& r) {
       return r.min_separation_pair[0] < 0 ? json(nullptr)
                                           : json::array({r.min_separation_pair[0], r.min_separation_pair[1]});
     }},
    {"min_separation_time_s", "s", "the time of min_separation_m", F::result, S::none, B::none,
     [](const RunResult& r) { return record_number(r.min_separation_time_s); }},
    {"landing_error_mean_m", "m", "the run's mean landing error over its parafoils that touched down", F::derived,
     S::per_run, B::lower, nullptr, "landing_error_m",
     "mean of the numbers in landing_error_m, in parafoil order; null if there is none",
     [](const json& rec) { return landing_errors(rec).mean; }},
    {"landing_error_max_m", "m", "the run's largest landing error over its parafoils that touched down", F::derived,
     S::per_run, B::lower, nullptr, "landing_error_m", "largest number in landing_error_m; null if there is none",
     [](const json& rec) { return landing_errors(rec).max; }},
    {"final_formation_error_m", "m", "RMS slot error of the followers still airborne at the leader's touchdown",
     F::result, S::per_run, B::lower, [](const RunResult& r) { return record_number(r.final_formation_error_m); }},
    {"formation_rms_error_m", "m", "RMS slot error over followers and steps while the leader flies", F::result,
     S::per_run, B::lower, [](const RunResult& r) { return record_number(r.formation_rms_error_m); }},
    {"min_terrain_clearance_m", "m", "smallest height above ground over ground higher than h0 + strike_height_m "
                                     "(0 on a strike; null if never over such ground)",
     F::result, S::per_run, B::higher, [](const RunResult& r) { return record_number(r.min_terrain_clearance_m); }},
    {"flight_time_s", "s", "last touchdown time, or the time the run stopped with a parafoil still airborne", F::result,
     S::per_run, B::lower, [](const RunResult& r) { return record_number(r.flight_time_s); }},
    {"max_bank_deg", "deg", "largest bank angle over parafoils and steps, atan(max V|heading rate|/g)", F::result,
     S::per_run, B::lower, [](const RunResult& r) { return record_number(r.max_bank_deg); }},
    {"formed_time_s", "s", "time from which the RMS slot error stays below formation_error_bound_m until the leader's "
                           "touchdown; null if not below it then",
     F::result, S::none, B::none, [](const RunResult& r) { return record_number(r.formed_time_s); }},
    {"collision_events", "count", "entries of a pair below collision_distance_m", F::result, S::event_count, B::none,
     [](const RunResult& r) { return json(r.collision_events); }},
    {"near_miss_events", "count", "entries of a pair below near_miss_distance_m (collisions included)", F::result,
     S::event_count, B::none, [](const RunResult& r) { return json(r.near_miss_events); }},
    {"steps", "steps", "number of steps simulated", F::result, S::none, B::none,
     [](const RunResult& r) { return json(r.steps); }},
    {"avoidance_steps_per_peak", "steps", "per peak of the run's terrain, the parafoil-steps with a non-zero V_P",
     F::result, S::none, B::none, [](const RunResult& r) { return json(r.avoidance_steps_per_peak); }},
    {"avoidance_steps", "steps", "parafoil-steps with a non-zero avoidance velocity V_P", F::result, S::per_run,
     B::none, [](const RunResult& r) { return json(r.avoidance_steps); }},
    {"max_avoidance_mps", "m/s", "largest |V_P| over parafoils and steps (0 if avoidance never acted)", F::result,
     S::per_run, B::none, [](const RunResult& r) { return record_number(r.max_avoidance_mps); }},
    {"min_contour_distance_m", "m",
     "closest signed horizontal distance of a parafoil to the clearance contour it avoided (negative inside); null if "
     "no obstacle was ever within reach",
     F::result, S::per_run, B::higher, [](const RunResult& r) { return record_number(r.min_contour_distance_m); }},
    {"strike_phase", "", "per parafoil: the guidance phase when it struck terrain, null if it did not", F::result,
     S::none, B::none,
     [](const RunResult& r) {
       json a = json::array();
       for (std::int8_t p : r.strike_phase) a.push_back(p < 0 ? json(nullptr) : json(phase_name(static_cast<Phase>(p))));
       return a;
     }},
    {"strike_seen", "", "per parafoil that struck terrain: whether the struck point lay inside the obstacle set at the "
                        "level it last saw an obstacle (false: struck ground the avoidance never saw); null otherwise",
     F::result, S::none, B::none,
     [](const RunResult& r) {
       json a = json::array();
       for (std::int8_t v : r.strike_seen) a.push_back(v < 0 ? json(nullptr) : json(v == 1));
       return a;
     }},
    {"run", "", "run index, from 0 (0 for pfmc simulate)", F::run, S::none},
    {"case", "", "case name (\"nominal\" for pfmc simulate)", F::run, S::none},
    {"gusts", "", "the case's gust model and intensity, {model, mean_speed_mps} or {model, w20_mps, sigma_high_mps}",
     F::run, S::none},
    {"inputs", "", "the run's inputs: mean_wind, terrain (peaks, redraws; family when the campaign draws one), release "
     "states, vehicle scale factors",
     F::run, S::none},
}};

const std::array<RecordEvent, 6> kEvents = {{
    {"collision", "collision", "at least one pair came closer than collision_distance_m", "collision_events > 0", true,
     [](const json& r) { return count(r, "collision_events") > 0; }},
    {"near_miss", "near miss", "at least one pair came closer than near_miss_distance_m (a collision run is one too)",
     "near_miss_events > 0", true, [](const json& r) { return count(r, "near_miss_events") > 0; }},
    {"terrain_strike", "terrain strike", "the run status is terrain_strike", "status == terrain_strike", true,
     [](const json& r) { return status_is(r, "terrain_strike"); }},
    {"timeout", "timeout", "the run status is timeout", "status == timeout", true,
     [](const json& r) { return status_is(r, "timeout"); }},
    {"numerical_failure", "numerical failure", "the run status is numerical_failure", "status == numerical_failure",
     true, [](const json& r) { return status_is(r, "numerical_failure"); }},
    {"mission_success", "mission success", "every parafoil landed and no pair came closer than collision_distance_m",
     "status == landed and collision_events == 0", false,
     [](const json& r) { return status_is(r, "landed") && count(r, "collision_events") == 0; }},
}};

const char* origin_name(FieldOrigin o) {
  switch (o) {
    case FieldOrigin::result: return "result";
    case FieldOrigin::run: return "run";
    case FieldOrigin::derived: return "derived";
  }
  return "?";
}

const char* summarised_name(Summarised s) {
  switch (s) {
    case Summarised::none: return "none";
    case Summarised::category: return "category";
    case Summarised::per_run: return "per_run";
    case Summarised::per_parafoil: return "per_parafoil";
    case Summarised::event_count: return "event_count";
  }
  return "?";
}

const char* better_name(Better b) {
  switch (b) {
    case Better::none: return "none";
    case Better::lower: return "lower";
    case Better::higher: return "higher";
  }
  return "?";
}

}  // namespace

std::span<const RecordField> record_fields() { return kFields; }
std::span<const RecordEvent> record_events() { return kEvents; }

const RecordField* find_record_field(std::string_view name) {
  for (const RecordField& f : kFields)
    if (f.name == name) return &f;
  return nullptr;
}

const RecordEvent* find_record_event(std::string_view name) {
  for (const RecordEvent& e : kEvents)
    if (e.name == name) return &e;
  return nullptr;
}

std::vector<const RecordField*> summarised_metrics() {
  std::vector<const RecordField*> out;
  for (const RecordField& f : kFields)
    if (f.summarised == Summarised::per_run) out.push_back(&f);
  return out;
}

std::vector<const RecordField*> directed_metrics() {
  std::vector<const RecordField*> out;
  for (const RecordField* f : summarised_metrics())
    if (f->better != Better::none) out.push_back(f);
  return out;
}

double metric_value(const RecordField& f, const json& record) {
  if (f.derive) return f.derive(record);
  return number(record, std::string(f.name).c_str());
}

namespace {
/// <stem>_p<index>_<unit>, or <name>_p<index> for a name without its unit.
std::string per_parafoil_key_for(const RecordField& f, const std::string& index) {
  const std::string name(f.name), suffix = f.unit.empty() ? "" : "_" + std::string(f.unit);
  const bool has_suffix = !suffix.empty() && name.size() > suffix.size() && name.ends_with(suffix);
  const std::string stem = has_suffix ? name.substr(0, name.size() - suffix.size()) : name;
  return stem + "_p" + index + (has_suffix ? suffix : "");
}
}  // namespace

std::string per_parafoil_key(const RecordField& f, std::size_t i) { return per_parafoil_key_for(f, std::to_string(i)); }

json record_schema() {
  json fields = json::array();
  for (const RecordField& f : kFields) {
    json j = {{"name", f.name},       {"unit", f.unit},           {"meaning", f.meaning},
              {"origin", origin_name(f.origin)}, {"summarised", summarised_name(f.summarised)},
              {"better", better_name(f.better)}};
    if (f.origin == FieldOrigin::derived) {
      j["derived_from"] = f.derived_from;
      j["derivation"] = f.derivation;
    }
    if (f.summarised == Summarised::per_parafoil) j["per_parafoil_key"] = per_parafoil_key_for(f, "{i}");
    if (f.summarised == Summarised::category && f.name == "status") {
      j["values"] = json::array();
      for (RunStatus s : {RunStatus::landed, RunStatus::terrain_strike, RunStatus::timeout, RunStatus::numerical_failure,
                           RunStatus::watchdog})
        j["values"].push_back(status_name(s));
    }
    fields.push_back(j);
  }
  json events = json::array();
  for (const RecordEvent& e : kEvents)
    events.push_back({{"name", e.name},
                      {"label", e.label},
                      {"meaning", e.meaning},
                      {"derivation", e.derivation},
                      {"occurrence_is_bad", e.occurrence_is_bad}});
  // The scenario defaults figures need to draw thresholds when a scenario
  // file leaves them out (core/scenario.hpp holds the values).
  const Scenario sc;
  const VehicleParams v;
  json defaults = {{"collision_distance_m", v.canopy_span_m},
                   {"near_miss_distance_m", sc.near_miss_distance_m},
                   {"formation_error_bound_m", sc.formation_error_bound_m}};
  return {{"kind", "pfmc_schema"},
          {"record", fields},
          {"events", events},
          {"scenario_defaults", defaults},
          {"scenario_defaults_note", "collision_distance_m defaults to the canopy_span_m of parafoil 0's vehicle; "
                                     "the value given is the default vehicle's"},
          {"provenance", static_provenance()}};
}

}  // namespace pfmc
