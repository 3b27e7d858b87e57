#include "montecarlo/config.hpp"
#include "montecarlo/json_reader.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/formation.hpp"
#include "core/terrain.hpp"
#include "core/vehicle.hpp"

namespace pfmc {

using nlohmann::json;

std::string ConfigProblem::message() const {
  return file + ": " + (pointer.empty() ? "/" : pointer) + ": expected " + expected + ", got " + got;
}

namespace {
std::string join_messages(const std::vector<ConfigProblem>& ps) {
  std::string s;
  for (const auto& p : ps) s += p.message() + "\n";
  return s;
}
}  // namespace

namespace {
/// The same check can fire once per parafoil on a shared block: report it once.
std::vector<ConfigProblem> unique(std::vector<ConfigProblem> ps) {
  std::vector<ConfigProblem> out;
  for (auto& p : ps) {
    bool seen = false;
    for (const auto& q : out) seen = seen || q.message() == p.message();
    if (!seen) out.push_back(std::move(p));
  }
  return out;
}
}  // namespace

ConfigError::ConfigError(std::vector<ConfigProblem> problems)
    : Error(ErrorKind::bad_input, join_messages(unique(problems))), problems_(unique(std::move(problems))) {}

json parse_json_text(const std::string& text, const std::string& label) {
  // Depth first, outside strings: a 100,000-deep array would exhaust the stack
  // in the library's recursion before any message could be written.
  int depth = 0;
  std::size_t line = 1;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw ConfigError({{label, "", "JSON nested at most " + std::to_string(kMaxJsonDepth) + " levels deep",
                            "deeper nesting at line " + std::to_string(line)}});
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // syntax errors, and numbers such as 1e400 that overflow a double
    throw ConfigError({{label, "", "valid JSON", std::string("a syntax error: ") + e.what()}});
  }
}

json read_json_file(const std::string& path) {
  if (std::filesystem::is_directory(path)) throw ConfigError({{path, "", "a readable JSON file", "a directory"}});
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ConfigError({{path, "", "a readable JSON file", "a file that cannot be opened"}});
  // Read in chunks up to a cap: /dev/zero or a pipe that never ends must not take the memory.
  std::string text;
  char buf[65536];
  while (f.read(buf, sizeof buf) || f.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(f.gcount()));
    if (text.size() > kMaxJsonBytes)
      throw ConfigError({{path, "", "a JSON file of at most " + std::to_string(kMaxJsonBytes >> 20) + " MiB", "more"}});
  }
  if (f.bad()) throw ConfigError({{path, "", "a readable JSON file", "a read error"}});
  return parse_json_text(text, path);
}

std::string config_hash(const json& j) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64-bit offset basis
  for (unsigned char c : j.dump()) {  // nlohmann's object_t is a std::map: keys come out sorted
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

bool is_gust_level(const std::string& level) {
  return level == "none" || level == "mild" || level == "strong";
}

void apply_gust_level(GustParams& g, const std::string& level) {
  // paper: the mean gust speeds of the paper's Fig. 13–14, 2 and 5 m/s.
  // dryden: the same mean horizontal gust speed above 2000 ft (σ = mean/√(π/2)
  // for a normal gust, 1.6 and 4.0 m/s), and MIL-F-8785C light (W20 = 15 kt)
  // and severe (W20 = 45 kt) turbulence below 1000 ft (docs/model.md §9).
  const bool strong = level == "strong";
  if (level == "none") {
    g.paper_mean_speed_mps = 0.0;
    g.dryden_w20_mps = 0.0;
    g.dryden_sigma_high_mps = 0.0;
    return;
  }
  g.paper_mean_speed_mps = strong ? 5.0 : 2.0;
  g.dryden_w20_mps = strong ? 45.0 * 0.514444 : 15.0 * 0.514444;
  g.dryden_sigma_high_mps = strong ? 4.0 : 1.6;
}

namespace {

using namespace detail;

void read_vehicle(Reader& rd, const json& j, const std::string& ptr, VehicleParams& v) {
  if (!rd.object(j, ptr, {"trim_airspeed_mps", "min_airspeed_mps", "max_airspeed_mps", "shallow_glide_ratio",
                          "steep_glide_ratio", "max_turn_rate_deg_s", "max_bank_deg", "response_time_s",
                          "max_gamma_rate_deg_s", "max_airspeed_rate_mps2", "canopy_span_m"}))
    return;
  v.trim_airspeed_mps = rd.number(j, "trim_airspeed_mps", ptr, v.trim_airspeed_mps, kPositive);
  v.min_airspeed_mps = rd.number(j, "min_airspeed_mps", ptr, v.min_airspeed_mps, kPositive);
  v.max_airspeed_mps = rd.number(j, "max_airspeed_mps", ptr, v.max_airspeed_mps, kPositive);
  v.shallow_glide_ratio = rd.number(j, "shallow_glide_ratio", ptr, v.shallow_glide_ratio, kPositive);
  v.steep_glide_ratio = rd.number(j, "steep_glide_ratio", ptr, v.steep_glide_ratio, kPositive);
  v.max_turn_rate_rad_s = rd.number(j, "max_turn_rate_deg_s", ptr, v.max_turn_rate_rad_s / kDeg, {0, 180, true, false}) * kDeg;
  v.max_bank_rad = rd.number(j, "max_bank_deg", ptr, v.max_bank_rad / kDeg, {0, 80, true, false}) * kDeg;
  v.response_time_s = rd.number(j, "response_time_s", ptr, v.response_time_s, kPositive);
  v.max_gamma_rate_rad_s = rd.number(j, "max_gamma_rate_deg_s", ptr, v.max_gamma_rate_rad_s / kDeg, kPositive) * kDeg;
  v.max_airspeed_rate_mps2 = rd.number(j, "max_airspeed_rate_mps2", ptr, v.max_airspeed_rate_mps2, kPositive);
  v.canopy_span_m = rd.number(j, "canopy_span_m", ptr, v.canopy_span_m, kPositive);
}

void check_vehicle(Reader& rd, const VehicleParams& v, const std::string& ptr) {
  if (!(v.min_airspeed_mps <= v.trim_airspeed_mps && v.trim_airspeed_mps <= v.max_airspeed_mps))
    rd.fail(ptr + "/trim_airspeed_mps", "min_airspeed_mps <= trim_airspeed_mps <= max_airspeed_mps",
            fmt(v.min_airspeed_mps) + " <= " + fmt(v.trim_airspeed_mps) + " <= " + fmt(v.max_airspeed_mps));
  if (!(v.steep_glide_ratio < v.shallow_glide_ratio))
    rd.fail(ptr + "/steep_glide_ratio", "steep_glide_ratio < shallow_glide_ratio (steeper means less glide)",
            fmt(v.steep_glide_ratio) + " vs " + fmt(v.shallow_glide_ratio));
}

}  // namespace

Scenario parse_scenario(const json& j, const std::string& file) {
  std::vector<ConfigProblem> problems;
  Reader rd(file, problems);
  Scenario sc;
  if (!rd.object(j, "", {"kind", "name", "description", "dt_s", "time_limit_s", "target_m", "collision_distance_m",
                         "near_miss_distance_m", "formation_error_bound_m", "vehicle", "parafoils", "terrain", "wind",
                         "svv", "formation", "energy"}))
    throw ConfigError(problems);
  rd.choice(j, "kind", "", "scenario", {"scenario"});
  if (j.contains("description")) rd.string(j, "description", "", "");
  sc.name = rd.string(j, "name", "", sc.name);
  sc.dt_s = rd.number(j, "dt_s", "", sc.dt_s, {0.0, 1.0, true, false});
  sc.time_limit_s = rd.number(j, "time_limit_s", "", sc.time_limit_s, kPositive);
  if (j.contains("target_m")) rd.vec(j["target_m"], "/target_m", 3, sc.target_m.data());
  sc.collision_distance_m = rd.number(j, "collision_distance_m", "", std::numeric_limits<double>::quiet_NaN(), kPositive);
  sc.near_miss_distance_m = rd.number(j, "near_miss_distance_m", "", sc.near_miss_distance_m, kPositive);
  sc.formation_error_bound_m = rd.number(j, "formation_error_bound_m", "", sc.formation_error_bound_m, kPositive);

  // Vehicles: a shared default, overridden per parafoil.
  VehicleParams base;
  if (j.contains("vehicle")) read_vehicle(rd, j["vehicle"], "/vehicle", base);
  if (!j.contains("parafoils") || !j["parafoils"].is_array() || j["parafoils"].empty() || j["parafoils"].size() > 64) {
    rd.fail("/parafoils", "an array of 1 to 64 parafoils", j.contains("parafoils") ? show(j["parafoils"]) : "nothing");
    throw ConfigError(problems);
  }
  const json& pj = j["parafoils"];
  sc.n_parafoils = static_cast<int>(pj.size());
  for (int i = 0; i < sc.n_parafoils; ++i) {
    const std::string ptr = "/parafoils/" + std::to_string(i);
    const json& p = pj[i];
    VehicleParams v = base;
    ReleaseState rs;
    if (rd.object(p, ptr, {"release_m", "heading_deg", "airspeed_mps", "vehicle"})) {
      if (p.contains("vehicle")) read_vehicle(rd, p["vehicle"], ptr + "/vehicle", v);
      if (p.contains("release_m")) rd.vec(p["release_m"], ptr + "/release_m", 3, rs.p_m.data());
      else rd.fail(ptr + "/release_m", "a release position [x, y, z] in m", "nothing");
      rs.heading_rad = rd.number(p, "heading_deg", ptr, 0.0, {-360, 360}) * kDeg;
      rs.airspeed_mps = rd.number(p, "airspeed_mps", ptr, v.trim_airspeed_mps, kPositive);
    }
    check_vehicle(rd, v, p.contains("vehicle") ? ptr + "/vehicle" : std::string("/vehicle"));
    rs.gamma_rad = -std::atan(1.0 / v.shallow_glide_ratio);
    sc.vehicles.push_back(v);
    sc.release.push_back(rs);
  }
  for (int i = 0; i < sc.n_parafoils; ++i)
    if (sc.vehicles[i].response_time_s < sc.dt_s) {
      const std::string ptr = pj[i].contains("vehicle") && pj[i]["vehicle"].contains("response_time_s")
                                  ? "/parafoils/" + std::to_string(i) + "/vehicle/response_time_s"
                                  : std::string("/vehicle/response_time_s");
      rd.fail(ptr, "a response time of at least dt_s (" + fmt(sc.dt_s) + " s): a faster lag is not resolved by the step",
              fmt(sc.vehicles[i].response_time_s));
      break;
    }
  if (sc.dt_s > 0.0 && sc.time_limit_s / sc.dt_s > kMaxSteps)
    rd.fail("/time_limit_s", "at most " + fmt(kMaxSteps) + " steps of dt_s (time_limit_s / dt_s; here dt_s = " + fmt(sc.dt_s) +
                                 " s allows " + fmt(kMaxSteps * sc.dt_s) + " s)",
            fmt(sc.time_limit_s) + " s, " + fmt(sc.time_limit_s / sc.dt_s) + " steps");
  if (std::isnan(sc.collision_distance_m)) sc.collision_distance_m = sc.vehicles[0].canopy_span_m;
  if (sc.near_miss_distance_m <= sc.collision_distance_m)
    rd.fail("/near_miss_distance_m", "a distance larger than collision_distance_m (" + fmt(sc.collision_distance_m) + ")",
            fmt(sc.near_miss_distance_m));

  // Terrain.
  if (j.contains("terrain")) {
    const json& t = j["terrain"];
    if (rd.object(t, "/terrain", {"base_m", "obstacle_model", "clearance_margin_m", "foot_fraction", "strike_height_m", "peaks"})) {
      sc.terrain.base_m = rd.number(t, "base_m", "/terrain", 0.0);
      sc.terrain.obstacle_model = rd.named(t, "obstacle_model", "/terrain", ObstacleModel::summed, kObstacleModels);
      sc.terrain.clearance_margin_m = rd.number(t, "clearance_margin_m", "/terrain", sc.terrain.clearance_margin_m, kNonNegative);
      sc.terrain.foot_fraction = rd.number(t, "foot_fraction", "/terrain", sc.terrain.foot_fraction, {0.0, 1.0, true, true});
      sc.terrain.strike_height_m = rd.number(t, "strike_height_m", "/terrain", sc.terrain.strike_height_m, kNonNegative);
      if (t.contains("peaks")) {
        if (!t["peaks"].is_array()) rd.fail("/terrain/peaks", "an array of peaks", show(t["peaks"]));
        else for (std::size_t k = 0; k < t["peaks"].size(); ++k) {
          const json& q = t["peaks"][k];
          const std::string ptr = "/terrain/peaks/" + std::to_string(k);
          Peak pk;
          if (!rd.object(q, ptr, {"x_m", "y_m", "height_m", "xs_m", "ys_m", "cylinder_radius_m"})) continue;
          for (const char* req : {"x_m", "y_m", "height_m", "xs_m", "ys_m"})
            if (!q.contains(req)) rd.fail(ptr + "/" + req, "a number (required)", "nothing");
          pk.x_m = rd.number(q, "x_m", ptr, 0.0);
          pk.y_m = rd.number(q, "y_m", ptr, 0.0);
          pk.height_m = rd.number(q, "height_m", ptr, 1.0, kPositive);
          pk.xs_m = rd.number(q, "xs_m", ptr, 1.0, kPositive);
          pk.ys_m = rd.number(q, "ys_m", ptr, 1.0, kPositive);
          pk.cylinder_radius_m = rd.number(q, "cylinder_radius_m", ptr, std::sqrt(pk.xs_m * pk.ys_m), kPositive);
          sc.terrain.peaks.push_back(pk);
        }
      }
    }
  }

  // Wind.
  std::string gust_level = "none";
  sc.wind_estimate = WindEstimate::sensed;  // a scenario file's default: what a guidance unit can know
  if (j.contains("wind")) {
    const json& w = j["wind"];
    if (rd.object(w, "/wind", {"mean", "gusts", "estimate", "estimate_tau_s", "sensors"})) {
      if (w.contains("mean")) {
        const json& m = w["mean"];
        if (rd.object(m, "/wind/mean", {"speed_mps", "toward_deg", "shear", "roughness_m", "reference_height_m"})) {
          sc.mean_wind.speed_mps = rd.number(m, "speed_mps", "/wind/mean", 0.0, {0.0, 40.0});
          sc.mean_wind.toward_rad = rd.number(m, "toward_deg", "/wind/mean", 0.0, {-360, 360}) * kDeg;
          sc.mean_wind.shear = rd.named(m, "shear", "/wind/mean", ShearModel::none, kShearModels);
          sc.mean_wind.roughness_m = rd.number(m, "roughness_m", "/wind/mean", sc.mean_wind.roughness_m, {0.0, 2.0, true, false});
          sc.mean_wind.reference_height_m = rd.number(m, "reference_height_m", "/wind/mean", sc.mean_wind.reference_height_m, kPositive);
          if (sc.mean_wind.reference_height_m <= sc.mean_wind.roughness_m)
            rd.fail("/wind/mean/reference_height_m", "a height above roughness_m", fmt(sc.mean_wind.reference_height_m));
        }
      }
      if (w.contains("gusts")) {
        const json& g = w["gusts"];
        if (rd.object(g, "/wind/gusts", {"model", "level", "field", "mean_speed_mps", "knot_interval_s", "speed_spread",
                                         "direction_step_deg", "w20_mps", "sigma_high_mps", "sweep_speed_mps", "modes",
                                         "length_m", "min_wavelength_m", "eddy_speed_mps",
                                         "sample_interval_s", "vertical", "low_length_m"})) {
          sc.gusts.model = rd.named(g, "model", "/wind/gusts", GustModelKind::paper, kGustModels);
          gust_level = rd.choice(g, "level", "/wind/gusts", "none", {"none", "mild", "strong"});
          // Dryden turbulence is a field in space by default; the paper's series is one gust for all.
          sc.gusts.field = rd.named(g, "field", "/wind/gusts",
                                    sc.gusts.model == GustModelKind::dryden ? GustField::correlated : GustField::shared,
                                    kGustFields);
          if (sc.gusts.field == GustField::correlated && sc.gusts.model != GustModelKind::dryden)
            rd.fail("/wind/gusts/field", "shared or independent for model " + std::string(name_of(kGustModels, sc.gusts.model)) +
                                             " (a correlated field has the Dryden spectrum: model dryden)",
                    "correlated");
          sc.gusts.field_modes = rd.integer(g, "modes", "/wind/gusts", sc.gusts.field_modes, 8, 1024);
          sc.gusts.field_length_m = rd.number(g, "length_m", "/wind/gusts", sc.gusts.field_length_m, {1.0, 1e5});
          sc.gusts.field_min_wavelength_m = rd.number(g, "min_wavelength_m", "/wind/gusts", sc.gusts.field_min_wavelength_m, {0.5, 1e5});
          sc.gusts.field_eddy_speed_mps = rd.number(g, "eddy_speed_mps", "/wind/gusts", sc.gusts.field_eddy_speed_mps, {0.0, 20.0});
          sc.gusts.field_vertical = rd.boolean(g, "vertical", "/wind/gusts", sc.gusts.field_vertical);
          sc.gusts.field_low_length_m = rd.number(g, "low_length_m", "/wind/gusts", sc.gusts.field_low_length_m, {1.0, 1e5});
          sc.gusts.field_sample_interval_s = rd.number(g, "sample_interval_s", "/wind/gusts", sc.gusts.field_sample_interval_s, {0.0, 10.0, true, false});
          apply_gust_level(sc.gusts, gust_level);
          sc.gusts.paper_mean_speed_mps = rd.number(g, "mean_speed_mps", "/wind/gusts", sc.gusts.paper_mean_speed_mps, {0.0, 30.0});
          sc.gusts.paper_knot_interval_s = rd.number(g, "knot_interval_s", "/wind/gusts", sc.gusts.paper_knot_interval_s, kPositive);
          sc.gusts.paper_speed_spread = rd.number(g, "speed_spread", "/wind/gusts", sc.gusts.paper_speed_spread, {0.0, 2.0});
          sc.gusts.paper_direction_step_rad = rd.number(g, "direction_step_deg", "/wind/gusts", sc.gusts.paper_direction_step_rad / kDeg, {0.0, 360.0}) * kDeg;
          sc.gusts.dryden_w20_mps = rd.number(g, "w20_mps", "/wind/gusts", sc.gusts.dryden_w20_mps, {0.0, 60.0});
          sc.gusts.dryden_sigma_high_mps = rd.number(g, "sigma_high_mps", "/wind/gusts", sc.gusts.dryden_sigma_high_mps, {0.0, 20.0});
          sc.gusts.dryden_sweep_speed_mps = rd.number(g, "sweep_speed_mps", "/wind/gusts", sc.gusts.dryden_sweep_speed_mps, kPositive);
        }
      }
      sc.wind_estimate = rd.named(w, "estimate", "/wind", WindEstimate::sensed, kWindEstimates);
      sc.wind_estimate_tau_s = rd.number(w, "estimate_tau_s", "/wind", sc.wind_estimate_tau_s, kPositive);
      if (w.contains("sensors")) {
        const json& s = w["sensors"];
        SensorParams& p = sc.sensors;
        if (rd.object(s, "/wind/sensors", {"interval_s", "gps_velocity_sd_mps", "gps_latency_s", "airspeed_sd_mps",
                                           "heading_sd_deg", "heading_bias_sd_deg"})) {
          p.interval_s = rd.number(s, "interval_s", "/wind/sensors", p.interval_s, {0.0, 10.0, true, false});
          p.gps_velocity_sd_mps = rd.number(s, "gps_velocity_sd_mps", "/wind/sensors", p.gps_velocity_sd_mps, {0.0, 10.0});
          p.gps_latency_s = rd.number(s, "gps_latency_s", "/wind/sensors", p.gps_latency_s, {0.0, 5.0});
          p.airspeed_sd_mps = rd.number(s, "airspeed_sd_mps", "/wind/sensors", p.airspeed_sd_mps, {0.0, 10.0});
          p.heading_sd_rad = rd.number(s, "heading_sd_deg", "/wind/sensors", p.heading_sd_rad / kDeg, {0.0, 45.0}) * kDeg;
          p.heading_bias_sd_rad =
              rd.number(s, "heading_bias_sd_deg", "/wind/sensors", p.heading_bias_sd_rad / kDeg, {0.0, 45.0}) * kDeg;
        }
      }
    }
  }

  // SVV.
  if (j.contains("svv")) {
    const json& s = j["svv"];
    if (rd.object(s, "/svv", {"mode", "omega_mps", "alpha", "beta", "buffer_m", "epsilon", "min_distance_m",
                                  "lookahead_s", "sink_lookahead_s", "escape_side", "closing_lookahead_s",
                                  "stretch_glide", "route", "route_margin_m"})) {
      sc.svv.mode = rd.named(s, "mode", "/svv", GuidanceMode::svv, kGuidanceModes);
      sc.svv.omega_mps = rd.number(s, "omega_mps", "/svv", sc.svv.omega_mps, kPositive);
      sc.svv.alpha = rd.number(s, "alpha", "/svv", sc.svv.alpha, {0.0, 1.0, true, false});
      sc.svv.beta = rd.number(s, "beta", "/svv", sc.svv.beta, {0.0, 1.0, true, false});
      sc.svv.buffer_m = rd.number(s, "buffer_m", "/svv", sc.svv.buffer_m, kPositive);
      sc.svv.epsilon = rd.number(s, "epsilon", "/svv", sc.svv.epsilon, kNonNegative);
      sc.svv.min_distance_m = rd.number(s, "min_distance_m", "/svv", sc.svv.min_distance_m, kPositive);
      sc.svv.lookahead_s = rd.number(s, "lookahead_s", "/svv", sc.svv.lookahead_s, {0.0, 120.0});
      sc.svv.sink_lookahead_s = rd.number(s, "sink_lookahead_s", "/svv", sc.svv.sink_lookahead_s, {0.0, 120.0});
      sc.svv.escape_side = rd.named(s, "escape_side", "/svv", EscapeSide::kept, kEscapeSides);
      // Absent: the vehicle's own turn-away time (core/scenario.hpp).
      sc.svv.closing_lookahead_s = rd.number(s, "closing_lookahead_s", "/svv", sc.svv.closing_lookahead_s, {0.0, 120.0});
      sc.svv.stretch_glide = rd.boolean(s, "stretch_glide", "/svv", sc.svv.stretch_glide);
      sc.svv.route = rd.boolean(s, "route", "/svv", sc.svv.route);
      sc.svv.route_margin_m = rd.number(s, "route_margin_m", "/svv", sc.svv.route_margin_m, {0.0, 1000.0});
      if (sc.svv.alpha >= sc.svv.beta)
        rd.fail("/svv/alpha", "alpha < beta (the field weakens across the buffer)", fmt(sc.svv.alpha));
    }
  }

  // Formation.
  FormationParams& F = sc.formation;
  const int n = sc.n_parafoils;
  F.offsets_m.assign(n, Vec2::Zero());
  bool landing_given = false;
  if (j.contains("formation")) {
    const json& f = j["formation"];
    if (rd.object(f, "/formation", {"offsets_m", "landing_offsets_m", "edges", "k_position_s2", "lambda_s", "eta_s", "k_v_s",
                                    "rho0", "max_formation_accel_mps2", "max_ref_accel_mps2", "separation_full_m",
                                    "separation_zero_m", "separation_lookahead_s", "repulsion_cutoff_m",
                                    "avoidance_lookahead_s", "ref_turn_rate_deg_s", "yield_to_terrain"})) {
      auto read_offsets = [&](const char* key, std::vector<Vec2>& out) {
        const std::string ptr = std::string("/formation/") + key;
        const json& o = f[key];
        if (!o.is_array() || static_cast<int>(o.size()) != n) {
          rd.fail(ptr, "an array of " + std::to_string(n) + " [x, y] offsets (one per parafoil)", show(o));
          return;
        }
        out.assign(n, Vec2::Zero());
        for (int i = 0; i < n; ++i) rd.vec(o[i], ptr + "/" + std::to_string(i), 2, out[i].data());
      };
      if (f.contains("offsets_m")) read_offsets("offsets_m", F.offsets_m);
      if (F.offsets_m[0].norm() != 0.0) rd.fail("/formation/offsets_m/0", "[0, 0] (offsets are from the leader)", show(f["offsets_m"][0]));
      if (f.contains("landing_offsets_m")) {
        read_offsets("landing_offsets_m", F.landing_offsets_m);
        landing_given = true;
      }
      if (f.contains("edges")) {
        const json& e = f["edges"];
        if (!e.is_array()) rd.fail("/formation/edges", "an array of {to, from, weight}", show(e));
        else for (std::size_t k = 0; k < e.size(); ++k) {
          const std::string ptr = "/formation/edges/" + std::to_string(k);
          if (!rd.object(e[k], ptr, {"to", "from", "weight"})) continue;
          Edge ed;
          for (const char* req : {"to", "from"})
            if (!e[k].contains(req)) rd.fail(ptr + "/" + req, "a parafoil index (required)", "nothing");
          ed.to = rd.integer(e[k], "to", ptr, 0, 1, n - 1);
          ed.from = rd.integer(e[k], "from", ptr, 0, 0, n - 1);
          ed.weight = rd.number(e[k], "weight", ptr, 1.0, kPositive);
          if (ed.to == ed.from && e[k].contains("to")) rd.fail(ptr, "an edge between two different parafoils", show(e[k]));
          F.edges.push_back(ed);
        }
      }
      F.k_position_s2 = rd.number(f, "k_position_s2", "/formation", F.k_position_s2, kPositive);
      F.lambda_s = rd.number(f, "lambda_s", "/formation", F.lambda_s, kPositive);
      F.eta_s = rd.number(f, "eta_s", "/formation", F.eta_s, kPositive);
      F.k_v_s = rd.number(f, "k_v_s", "/formation", F.k_v_s, kNonNegative);
      F.rho0 = rd.number(f, "rho0", "/formation", F.rho0, kNonNegative);
      F.max_formation_accel_mps2 = rd.number(f, "max_formation_accel_mps2", "/formation", F.max_formation_accel_mps2, kPositive);
      F.max_ref_accel_mps2 = rd.number(f, "max_ref_accel_mps2", "/formation", F.max_ref_accel_mps2, kPositive);
      F.separation_full_m = rd.number(f, "separation_full_m", "/formation", F.separation_full_m, kPositive);
      F.separation_zero_m = rd.number(f, "separation_zero_m", "/formation", F.separation_zero_m, kNonNegative);
      F.separation_lookahead_s = rd.number(f, "separation_lookahead_s", "/formation", F.separation_lookahead_s, kNonNegative);
      F.repulsion_cutoff_m = rd.number(f, "repulsion_cutoff_m", "/formation", F.repulsion_cutoff_m, kPositive);
      F.avoidance_lookahead_s = rd.number(f, "avoidance_lookahead_s", "/formation", F.avoidance_lookahead_s, kPositive);
      F.yield_to_terrain = rd.boolean(f, "yield_to_terrain", "/formation", F.yield_to_terrain);
      F.ref_turn_rate_rad_s = rd.number(f, "ref_turn_rate_deg_s", "/formation", F.ref_turn_rate_rad_s / kDeg, {0.0, 90.0, true, false}) * kDeg;
      if (F.separation_zero_m >= F.separation_full_m)
        rd.fail("/formation/separation_zero_m", "less than separation_full_m (" + fmt(F.separation_full_m) + ")", fmt(F.separation_zero_m));
    }
  }
  if (!landing_given) {
    F.landing_offsets_m = F.offsets_m;
  }
  if (n > 1) {
    if (F.edges.empty()) rd.fail("/formation/edges", "a communication graph for " + std::to_string(n) + " parafoils", "no edges");
    else {
      const std::vector<int> lost = unreachable_followers(n, F.edges);
      if (!lost.empty()) {
        std::string l;
        for (int i : lost) l += (l.empty() ? "" : ", ") + std::to_string(i);
        rd.fail("/formation/edges", "a graph in which every follower can be reached from the leader (parafoil 0)",
                "followers " + l + " cannot be reached");
      }
    }
  }

  // Energy management.
  if (j.contains("energy")) {
    const json& e = j["energy"];
    if (rd.object(e, "/energy", {"mode", "planning_glide_ratio", "final_gate_height_m", "loiter_radius_m", "loiter_upwind_m",
                                 "loiter_counterclockwise", "final_heading_deg", "calm_wind_mps", "final_turn_radius_m", "light_wind_mps", "final_heading_tolerance_deg",
                                 "ground_glide"})) {
      sc.energy.mode = rd.named(e, "mode", "/energy", EnergyMode::loiter_final, kEnergyModes);
      sc.energy.planning_glide_ratio = rd.number(e, "planning_glide_ratio", "/energy", sc.energy.planning_glide_ratio, kPositive);
      sc.energy.final_gate_height_m = rd.number(e, "final_gate_height_m", "/energy", sc.energy.final_gate_height_m, kPositive);
      sc.energy.loiter_radius_m = rd.number(e, "loiter_radius_m", "/energy", sc.energy.loiter_radius_m, kPositive);
      sc.energy.loiter_upwind_m = rd.number(e, "loiter_upwind_m", "/energy", sc.energy.loiter_upwind_m, kNonNegative);
      sc.energy.loiter_counterclockwise = rd.boolean(e, "loiter_counterclockwise", "/energy", sc.energy.loiter_counterclockwise);
      sc.energy.ground_glide = rd.boolean(e, "ground_glide", "/energy", sc.energy.ground_glide);
      sc.energy.final_heading_rad = rd.number(e, "final_heading_deg", "/energy", sc.energy.final_heading_rad / kDeg, {-360, 360}) * kDeg;
      sc.energy.calm_wind_mps = rd.number(e, "calm_wind_mps", "/energy", sc.energy.calm_wind_mps, kNonNegative);
      sc.energy.final_turn_radius_m = rd.number(e, "final_turn_radius_m", "/energy", sc.energy.final_turn_radius_m, kPositive);
      sc.energy.light_wind_mps = rd.number(e, "light_wind_mps", "/energy", sc.energy.light_wind_mps, kNonNegative);
      sc.energy.final_heading_tolerance_rad =
          rd.number(e, "final_heading_tolerance_deg", "/energy", sc.energy.final_heading_tolerance_rad / kDeg, {0.0, 180.0}) * kDeg;
    }
  }
  for (int i = 0; i < n; ++i) {
    const VehicleParams& v = sc.vehicles[i];
    if (!(sc.energy.planning_glide_ratio > v.steep_glide_ratio && sc.energy.planning_glide_ratio < v.shallow_glide_ratio)) {
      rd.fail("/energy/planning_glide_ratio",
              "a glide ratio strictly between every parafoil's steep and shallow glide ratios (parafoil " + std::to_string(i) +
                  ": " + fmt(v.steep_glide_ratio) + " to " + fmt(v.shallow_glide_ratio) + ")",
              fmt(sc.energy.planning_glide_ratio));
      break;
    }
  }

  // Release points must be in the air.
  for (int i = 0; i < n; ++i) {
    const Vec3& p = sc.release[i].p_m;
    const double h = terrain_height_m(sc.terrain, p.x(), p.y());
    if (p.z() <= h)
      rd.fail("/parafoils/" + std::to_string(i) + "/release_m/2", "an altitude above the terrain there (" + fmt(h) + " m)", fmt(p.z()));
  }
  if (!problems.empty()) throw ConfigError(problems);
  return sc;
}

Scenario load_scenario(const std::string& path) { return parse_scenario(read_json_file(path), path); }

}  // namespace pfmc
