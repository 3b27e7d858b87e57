#include "analysis/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "analysis/sensitivity.hpp"
#include "analysis/stats.hpp"
#include "montecarlo/config.hpp"
#include "montecarlo/error.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/record_fields.hpp"

namespace fs = std::filesystem;

namespace pfmc {

using nlohmann::json;

namespace {

double num(const json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

/// The per-parafoil field whose pooled values give the CEP.
constexpr const char* kLandingError = "landing_error_m";

/// Everything a case's report needs, a few scalars per record. What is
/// summarised comes from the table of record fields (montecarlo/record_fields.hpp).
struct CaseAcc {
  std::map<std::string, std::int64_t> status;
  std::map<std::string, std::vector<double>> metric;  // per-run metric → value per record
  std::map<std::string, std::vector<std::vector<double>>> per_parafoil;  // per-parafoil field → [parafoil][record]
  std::vector<double> radial;                         // all landing errors pooled (for CEP)
  std::vector<std::vector<double>> radial_by_run;     // the same, run by run (the CEP's resampling unit)
  std::map<std::string, std::int64_t> events;         // event → records with it
  std::int64_t records = 0;
  struct Worst {
    double value;
    std::uint64_t run;
  };
  std::vector<Worst> by_separation, by_landing;
  // What the avoidance did: runs in which it acted, and each struck parafoil's
  // phase and whether it struck ground inside an obstacle it had seen.
  std::int64_t engaged = 0, struck = 0, struck_unseen = 0;
  std::map<std::string, std::int64_t> strike_phases;
  SensitivityData sens;
  // Why values are missing: per metric, the statuses of the runs without one;
  // for the CEP, the statuses of the parafoils without a landing error.
  std::map<std::string, std::map<std::string, std::int64_t>> missing_by_status;
  std::map<std::string, std::int64_t> landing_excluded;

  void add(const json& r) {
    ++records;
    sens.add(r);
    if (r.value("avoidance_steps", std::int64_t{0}) > 0) ++engaged;
    const auto ph = r.find("strike_phase"), seen = r.find("strike_seen");
    if (ph != r.end() && ph->is_array())
      for (std::size_t i = 0; i < ph->size(); ++i) {
        if (!(*ph)[i].is_string()) continue;
        ++struck;
        ++strike_phases[(*ph)[i].get<std::string>()];
        if (seen != r.end() && seen->is_array() && i < seen->size() && (*seen)[i].is_boolean() && !(*seen)[i].get<bool>())
          ++struck_unseen;
      }
    ++status[r.value("status", "unknown")];
    for (const RecordEvent& e : record_events()) events[std::string(e.name)] += e.occurred(r);
    const std::string run_status = r.value("status", "unknown");
    for (const RecordField* f : summarised_metrics()) {
      const double v = metric_value(*f, r);
      metric[std::string(f->name)].push_back(v);
      if (std::isnan(v)) ++missing_by_status[std::string(f->name)][run_status];
    }
    for (const RecordField& f : record_fields()) {
      if (f.summarised != Summarised::per_parafoil) continue;
      const std::string key(f.name);
      const auto it = r.find(key);
      if (it == r.end() || !it->is_array()) continue;
      auto& pp = per_parafoil[key];
      if (pp.size() < it->size()) pp.resize(it->size());
      if (key == kLandingError) radial_by_run.emplace_back();
      for (std::size_t i = 0; i < it->size(); ++i) {
        const double e = num((*it)[i]);
        pp[i].push_back(e);
        if (key == kLandingError && !std::isnan(e)) {
          radial.push_back(e);
          radial_by_run.back().push_back(e);
        } else if (key == kLandingError) {
          const json& ps = r["parafoil_status"];
          ++landing_excluded[ps.is_array() && i < ps.size() && ps[i].is_string() ? ps[i].get<std::string>() : std::string("unknown")];
        }
      }
    }
    const std::uint64_t run = r.value("run", std::uint64_t{0});
    by_separation.push_back({metric["min_separation_m"].back(), run});
    by_landing.push_back({metric["landing_error_max_m"].back(), run});
  }
};

/// A summary of one value per run, with 95 % intervals: Student t for the
/// mean, order statistics (distribution-free) for the percentiles. Runs are
/// independent, so these are honest; values pooled over parafoils are not
/// summarised this way.
json summary_json(const std::vector<double>& values) {
  const Summary s = summarize(values);
  auto n = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j = {{"n", s.n},         {"missing", s.missing}, {"mean", n(s.mean)}, {"std", n(s.std)}, {"min", n(s.min)},
            {"max", n(s.max)},  {"p05", n(s.p05)},      {"p50", n(s.p50)},   {"p95", n(s.p95)}, {"p99", n(s.p99)}};
  std::vector<double> x;
  for (double v : values)
    if (std::isfinite(v)) x.push_back(v);
  if (x.size() >= 2) {
    const Interval m = mean_t_interval(x);
    json ci = {{"mean", {n(m.low), n(m.high)}}};
    for (const auto& [key, q] : {std::pair{"p05", 0.05}, std::pair{"p50", 0.5}, std::pair{"p95", 0.95}, std::pair{"p99", 0.99}}) {
      const Interval iv = quantile_interval(x, q);
      ci[key] = {n(iv.low), n(iv.high)};  // null: no order statistic bounds that side at this n
    }
    j["ci95"] = ci;
  }
  return j;
}

json proportion_json(std::int64_t k, std::int64_t n) {
  const Proportion w = wilson_interval(k, n), cp = clopper_pearson_interval(k, n);
  return {{"count", k},          {"n", n},
          {"estimate", w.estimate}, {"ci_low", w.ci_low}, {"ci_high", w.ci_high}, {"method", "wilson_95"},
          {"clopper_pearson", {{"ci_low", cp.ci_low}, {"ci_high", cp.ci_high}}}};
}

json worst_json(std::vector<CaseAcc::Worst> w, bool smallest, const std::string& dir, const std::string& case_name) {
  w.erase(std::remove_if(w.begin(), w.end(), [](const CaseAcc::Worst& x) { return std::isnan(x.value); }), w.end());
  std::stable_sort(w.begin(), w.end(), [&](const CaseAcc::Worst& a, const CaseAcc::Worst& b) {
    return smallest ? a.value < b.value : a.value > b.value;
  });
  json out = json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(5, w.size()); ++i)
    out.push_back({{"run", w[i].run},
                   {"value", w[i].value},
                   {"replay", "pfmc replay " + dir + " --run " + std::to_string(w[i].run) + " --case " + case_name}});
  return out;
}

/// The main estimates on the first N runs, for growing N: whether the
/// campaign was long enough shows as intervals that have stopped moving.
json convergence_json(const CaseAcc& a) {
  std::vector<std::size_t> at;
  for (std::size_t decade = 10; decade < a.sens.n; decade *= 10)  // 50, 100, 200, 500, 1000, …
    for (std::size_t m : {1, 2, 5})
      if (m * decade >= 50 && m * decade < a.sens.n) at.push_back(m * decade);
  at.push_back(a.sens.n);
  auto v = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json rows = json::array();
  const std::vector<double>& sep = a.metric.at("min_separation_m");
  for (std::size_t n : at) {
    std::int64_t strikes = 0, successes = 0;
    for (std::size_t r = 0; r < n; ++r) strikes += a.sens.strike[r] > 0.5, successes += a.sens.success[r] > 0.5;
    const Proportion ps = wilson_interval(strikes, static_cast<std::int64_t>(n)), pm = wilson_interval(successes, static_cast<std::int64_t>(n));
    const std::vector<std::vector<double>> first(a.radial_by_run.begin(), a.radial_by_run.begin() + static_cast<std::ptrdiff_t>(std::min(n, a.radial_by_run.size())));
    const Interval cep = cluster_quantile_intervals(first, {0.5})[0];
    std::vector<double> s;
    for (std::size_t r = 0; r < n && r < sep.size(); ++r)
      if (std::isfinite(sep[r])) s.push_back(sep[r]);
    const Interval p05 = s.empty() ? Interval{std::nan(""), std::nan(""), std::nan("")} : quantile_interval(s, 0.05);
    rows.push_back({{"runs", n},
                    {"terrain_strike", {{"estimate", ps.estimate}, {"ci_low", ps.ci_low}, {"ci_high", ps.ci_high}}},
                    {"mission_success", {{"estimate", pm.estimate}, {"ci_low", pm.ci_low}, {"ci_high", pm.ci_high}}},
                    {"cep50_m", {{"estimate", v(cep.estimate)}, {"ci_low", v(cep.low)}, {"ci_high", v(cep.high)}}},
                    {"min_separation_p05_m", {{"estimate", v(p05.estimate)}, {"ci_low", v(p05.low)}, {"ci_high", v(p05.high)}}}});
  }
  return rows;
}

json case_json(const CaseAcc& a, const std::string& dir, const std::string& name, bool with_worst) {
  json c;
  c["runs"] = a.records;
  c["status_counts"] = a.status;
  json m;
  for (const auto& [k, v] : a.metric) {
    m[k] = summary_json(v);
    const auto why = a.missing_by_status.find(k);
    m[k]["missing_by_status"] = why == a.missing_by_status.end() ? json::object() : json(why->second);
  }
  for (const auto& [k, pp] : a.per_parafoil)
    for (std::size_t i = 0; i < pp.size(); ++i) m[per_parafoil_key(*find_record_field(k), i)] = summary_json(pp[i]);
  c["metrics"] = m;
  json p = json::object();
  for (const RecordEvent& e : record_events()) {
    const auto it = a.events.find(std::string(e.name));
    p[std::string(e.name)] = proportion_json(it == a.events.end() ? 0 : it->second, a.records);
  }
  c["probabilities"] = p;
  c["avoidance"] = {{"runs_engaged", proportion_json(a.engaged, a.records)},
                    {"struck_parafoils", a.struck},
                    {"struck_outside_seen_obstacles", a.struck_unseen},
                    {"strike_phases", a.strike_phases}};
  // CEP: percentiles of the pooled radial errors, with intervals that count
  // each run once: the parafoils of one run share its wind and terrain (their
  // landing errors are 90 % correlated), so treating them as independent
  // draws made the intervals about 2.3 times too narrow.
  const std::vector<Interval> cep = cluster_quantile_intervals(a.radial_by_run, {0.5, 0.9});
  const Interval c50 = cep[0], c90 = cep[1];
  auto v = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  c["landing"] = {{"cep50_m", v(c50.estimate)}, {"cep50_ci_low_m", v(c50.low)}, {"cep50_ci_high_m", v(c50.high)},
                  {"cep90_m", v(c90.estimate)}, {"cep90_ci_low_m", v(c90.low)}, {"cep90_ci_high_m", v(c90.high)},
                  {"landings", a.radial.size()},
                  {"excluded_by_status", a.landing_excluded},
                  {"ci_method", "Woodruff interval with the cluster-robust standard error over runs"}};
  if (with_worst) {
    c["worst_runs"] = {{"by_min_separation", worst_json(a.by_separation, true, dir, name)},
                       {"by_landing_error", worst_json(a.by_landing, false, dir, name)}};
    c["sensitivity"] = sensitivity_json(a.sens);
    if (a.sens.n > 0) c["convergence"] = convergence_json(a);
  }
  return c;
}

/// The records of all cases pooled, as counts only: the cases fly the same
/// dispersed runs, so an interval over the pool would treat one run's cases
/// as independent draws.
struct PooledCounts {
  std::int64_t records = 0;
  std::map<std::string, std::int64_t> status, events;
  void add(const json& r) {
    ++records;
    ++status[r.value("status", "unknown")];
    for (const RecordEvent& e : record_events()) events[std::string(e.name)] += e.occurred(r);
  }
};

json overall_json(const PooledCounts& a) {
  return {{"runs", a.records},
          {"status_counts", a.status},
          {"event_counts", a.events},
          {"note", "records of all cases pooled; the cases fly the same runs, so these are counts without intervals "
                   "(each case's probabilities and intervals are under cases)"}};
}

std::string fmt(const json& v, const char* f = "%.2f") {
  if (!v.is_number()) return "–";
  char b[64];
  std::snprintf(b, sizeof b, f, v.get<double>());
  return b;
}

/// "v [lo, hi]" for a summary's statistic with its interval.
std::string with_ci(const json& summary, const char* stat) {
  std::string out = fmt(summary.value(stat, json(nullptr)));
  if (summary.contains("ci95") && summary["ci95"].contains(stat)) {
    const json& ci = summary["ci95"][stat];
    out += " [" + fmt(ci[0]) + ", " + fmt(ci[1]) + "]";
  }
  return out;
}

std::string markdown(const json& rep, const fs::path& dir) {
  std::ostringstream md;
  md << "# pfmc campaign report: " << rep["campaign"].get<std::string>() << "\n\n";
  md << rep["runs"].get<std::uint64_t>() << " runs per case, campaign seed " << rep["seed"] << ", config hash `"
     << rep["provenance"]["config_hash"].get<std::string>() << "`, dispersion hash `"
     << rep["provenance"]["dispersion_hash"].get<std::string>() << "`, pfmc " << rep["provenance"]["pfmc_version"].get<std::string>()
     << " (" << rep["provenance"]["git_commit"].get<std::string>() << ").\n\n";
  md << "| case | runs | P(collision) [95 % CI] | P(terrain strike) [95 % CI] | P(success) [95 % CI] | min sep p05 [95 % CI] (m) | "
        "CEP50 / CEP90 (m) [95 % CI] |\n|---|---|---|---|---|---|---|\n";
  for (const auto& name : rep["case_order"]) {
    const json& c = rep["cases"][name.get<std::string>()];
    auto prob = [&](const char* e) {
      const json& p = c["probabilities"][e];
      return fmt(p["estimate"], "%.4f") + " [" + fmt(p["ci_low"], "%.4f") + ", " + fmt(p["ci_high"], "%.4f") + "]";
    };
    md << "| " << name.get<std::string>() << " | " << c["runs"] << " | " << prob("collision") << " | " << prob("terrain_strike")
       << " | " << prob("mission_success") << " | " << with_ci(c["metrics"]["min_separation_m"], "p05") << " | "
       << fmt(c["landing"]["cep50_m"]) << " / "
       << fmt(c["landing"]["cep90_m"]) << " [" << fmt(c["landing"]["cep50_ci_low_m"]) << "–" << fmt(c["landing"]["cep50_ci_high_m"])
       << " / " << fmt(c["landing"]["cep90_ci_low_m"]) << "–" << fmt(c["landing"]["cep90_ci_high_m"]) << "] |\n";
  }
  // A watchdog stop is the one outcome that depends on the machine: say so before any figure is read.
  std::int64_t stopped = 0;
  for (const auto& name : rep["case_order"])
    stopped += rep["cases"][name.get<std::string>()]["status_counts"].value("watchdog", std::int64_t{0});
  if (stopped > 0)
    md << "\n**" << stopped << " simulation" << (stopped == 1 ? " was" : "s were")
       << " stopped by the wall-clock watchdog** (`--run-timeout-s`, status `watchdog`): "
          "their outcome is unknown and depends on the speed of the machine, so these figures cannot be reproduced "
          "bit for bit. They count as failures, not successes; `pfmc replay` runs one to its end.\n";
  if (rep.contains("stopping")) {
    const json& st = rep["stopping"];
    const json& rule = st["rule"];
    md << "\n**" << (st["stopped_early"].get<bool>() ? "Stopped early" : st["target_met"].get<bool>() ? "Target met at the last look" : "Target not met")
       << "** at " << st["runs"] << " of " << st["configured_runs"] << " runs: the rule asks the 95 % interval of "
       << rule["statistic"].get<std::string>() << " for a half-width of at most " << rule["half_width"]
       << " (looks every " << rule.value("look_every", 100) << " runs from " << rule.value("min_runs", 100)
       << "; a fixed-width sequential interval in the sense of Chow & Robbins 1965, whose coverage the stopping keeps). "
       << "Half-widths at the last look:";
    for (const auto& [k, v] : st["looks"].back()["half_width"].items()) md << " " << k << " " << fmt(v, "%.4g");
    md << ".\n";
  }
  md << "\nIntervals, all 95 %: probabilities by Wilson score (with the exact Poisson end at 1–3 events; report.json "
        "also gives Clopper–Pearson); percentiles of per-run values by order statistics; CEP by Woodruff's interval "
        "counting each run once (a run's parafoils share its wind and terrain). Success: every parafoil landed "
        "(no terrain strike, timeout or numerical failure) and no pair came closer than the collision distance.\n\n";
  // Every compared metric, one value per run: means and percentiles with their intervals.
  md << "| case | metric | mean [95 % CI] | p05 [95 % CI] | p50 [95 % CI] | p95 [95 % CI] |\n|---|---|---|---|---|---|\n";
  for (const auto& name : rep["case_order"]) {
    const json& c = rep["cases"][name.get<std::string>()];
    for (const RecordField* f : directed_metrics()) {
      const std::string k(f->name);
      if (!c["metrics"].contains(k)) continue;
      const json& m = c["metrics"][k];
      md << "| " << name.get<std::string>() << " | " << k << " | " << with_ci(m, "mean") << " | " << with_ci(m, "p05") << " | "
         << with_ci(m, "p50") << " | " << with_ci(m, "p95") << " |\n";
    }
  }
  md << "\nAn open end (–) means no order statistic bounds that side at this number of runs.\n\n";
  md << "## Convergence: were the runs enough?\n\nThe main estimates on the first N runs (in run order) with their "
        "95 % intervals: when the intervals have stopped moving and are as narrow as the study needs, the campaign was "
        "long enough.\n\n| case | runs | P(terrain strike) | P(success) | CEP50 (m) | min sep p05 (m) |\n|---|---|---|---|---|---|\n";
  for (const auto& name : rep["case_order"]) {
    const json& c = rep["cases"][name.get<std::string>()];
    if (!c.contains("convergence")) continue;
    for (const json& row : c["convergence"]) {
      auto est = [&](const char* k, const char* f) {
        const json& e = row[k];
        return fmt(e["estimate"], f) + " [" + fmt(e["ci_low"], f) + ", " + fmt(e["ci_high"], f) + "]";
      };
      md << "| " << name.get<std::string>() << " | " << row["runs"] << " | " << est("terrain_strike", "%.4f") << " | "
         << est("mission_success", "%.4f") << " | " << est("cep50_m", "%.2f") << " | " << est("min_separation_p05_m", "%.2f") << " |\n";
    }
  }
  md << "\n";
  md << "## Sensitivity: which inputs drive the outcomes\n\nEvery dispersed input of the records against terrain "
        "strike, collision, success, minimum separation and the largest landing error: Spearman's rank correlation ρ "
        "(with a 95 % interval) for inputs on a line, Mardia's circular–linear R for angles (wind direction, headings), "
        "Bonferroni-adjusted over all of a case's tests; report.json has every input's bins with intervals.\n\n";
  for (const auto& name : rep["case_order"]) {
    const json& c = rep["cases"][name.get<std::string>()];
    if (c.contains("sensitivity")) md << sensitivity_markdown(name.get<std::string>(), c["sensitivity"]);
  }

  // What the obstacle avoidance did, beside the strike probability.
  md << "| case | P(terrain strike) | runs with avoidance | max \\|V_P\\| p50 / p95 (m/s) | closest to a contour "
        "p05 / p50 (m) | struck parafoils by phase | struck outside seen obstacles |\n|---|---|---|---|---|---|---|\n";
  for (const auto& name : rep["case_order"]) {
    const json& c = rep["cases"][name.get<std::string>()];
    if (!c.contains("avoidance")) continue;
    const json& av = c["avoidance"];
    std::string phases;
    for (const auto& [ph, k] : av["strike_phases"].items())
      phases += (phases.empty() ? "" : ", ") + ph + " " + std::to_string(k.get<std::int64_t>());
    const json& m = c["metrics"];
    md << "| " << name.get<std::string>() << " | " << fmt(c["probabilities"]["terrain_strike"]["estimate"], "%.4f") << " | "
       << av["runs_engaged"]["count"] << " of " << c["runs"] << " | " << fmt(m["max_avoidance_mps"]["p50"]) << " / "
       << fmt(m["max_avoidance_mps"]["p95"]) << " | " << fmt(m["min_contour_distance_m"]["p05"], "%.1f") << " / "
       << fmt(m["min_contour_distance_m"]["p50"], "%.1f") << " | " << (phases.empty() ? "none" : phases) << " | "
       << av["struck_outside_seen_obstacles"] << " |\n";
  }
  md << "\nClosest to a contour: the smallest signed distance of any parafoil of the run to the clearance contour "
        "of an obstacle in reach (negative: inside it). Struck outside seen obstacles: parafoils that struck ground "
        "lying outside the obstacle set at the level they last saw an obstacle (ground the avoidance never saw).\n\n";

  // What was run, for a reader without pfmc.
  const fs::path cj = dir / "campaign.json";
  if (fs::exists(cj)) {
    // Written by the runner, but a file a user may have edited: what cannot be read is said, not trusted.
    std::ostringstream run;
    try {
      const json c = read_json_file(cj.string());
      run << "## What was run\n\n- campaign `" << c.value("name", "") << "`: " << c.value("runs", 0) << " configured runs, seed "
          << c.value("seed", 0) << ", max failure rate " << c.value("max_failure_rate", 0.0) << "\n";
      if (c.contains("scenario") && c["scenario"].is_object()) {
        const json& sc = c["scenario"];
        const json peaks = sc.contains("terrain") && sc["terrain"].is_object() ? sc["terrain"].value("peaks", json::array()) : json::array();
        run << "- scenario `" << sc.value("name", "") << "`: " << sc.value("parafoils", json::array()).size() << " parafoils, "
            << peaks.size() << " peaks, Δt " << sc.value("dt_s", 0.1) << " s\n";
      }
      for (const auto& k : c.value("cases", json::array()))
        if (k.is_object()) run << "- case `" << k.value("name", "") << "`: patch `" << k.value("patch", json::object()).dump() << "`\n";
      if (c.contains("dispersions") && c["dispersions"].is_object())
        for (auto it = c["dispersions"].begin(); it != c["dispersions"].end(); ++it)
          run << "- dispersion " << it.key() << ": `" << it.value().dump() << "`\n";
      md << run.str() << "\n";
    } catch (const std::exception& e) {
      md << "## What was run\n\n" << cj.string() << " could not be read: " << e.what() << "\n\n";
    }
  }
  const json& p = rep["provenance"];
  md << "Provenance: pfmc " << p.value("pfmc_version", "") << " (" << p.value("git_commit", "") << "), " << p.value("compiler", "")
     << ", Boost " << p.value("boost_version", "") << ", oneTBB " << p.value("tbb_version", "") << ", Eigen "
     << p.value("eigen_version", "");
  if (p.contains("execution") && p["execution"].value("threads", 0) > 0)
    md << "; " << p["execution"]["threads"] << " threads, started " << p["execution"].value("start_time_utc", "") << ", "
       << fmt(p["execution"].value("wall_time_s", json(nullptr)), "%.1f") << " s";
  md << ".\n\n";

  static const char* const kFigures[][2] = {{"fig_landing_points.png", "Landing points about each aim point, CEP50/CEP90"},
                                            {"fig_min_separation.png", "Minimum separation per run: histogram and CDF"},
                                            {"fig_event_probabilities.png", "Event probabilities with 95 % intervals"},
                                            {"fig_sensitivity.png", "Terrain strikes and separation against the inputs that matter"}};
  bool any = false;
  auto heading = [&] {
    if (!any) md << "## Figures\n\n";
    any = true;
  };
  for (const auto& fg : kFigures)
    if (fs::exists(dir / "figures" / fg[0])) {
      heading();
      md << "![" << fg[1] << "](figures/" << fg[0] << ")\n\n";
    }
  // Any other figure beside the report or in a run folder under it (e.g. the
  // paper's single-run figures), in name order so the file is deterministic.
  std::vector<std::string> extra;
  if (fs::is_directory(dir))
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
      if (e.path().extension() != ".png") continue;
      const std::string rel = fs::relative(e.path(), dir).generic_string();
      bool known = false;
      for (const auto& fg : kFigures) known = known || rel == std::string("figures/") + fg[0];
      if (!known) extra.push_back(rel);
    }
  std::sort(extra.begin(), extra.end());
  for (const std::string& rel : extra) {
    heading();
    md << "![" << rel << "](" << rel << ")\n\n";
  }

  md << "## Worst runs\n\n";
  for (const auto& name : rep["case_order"]) {
    const json& c = rep["cases"][name.get<std::string>()];
    md << "### " << name.get<std::string>() << "\n\n| by | run | value | replay |\n|---|---|---|---|\n";
    for (const auto& w : c["worst_runs"]["by_min_separation"])
      md << "| min separation (m) | " << w["run"] << " | " << fmt(w["value"]) << " | `" << w["replay"].get<std::string>() << "` |\n";
    for (const auto& w : c["worst_runs"]["by_landing_error"])
      md << "| max landing error (m) | " << w["run"] << " | " << fmt(w["value"]) << " | `" << w["replay"].get<std::string>() << "` |\n";
    md << "\n";
  }
  return md.str();
}

}  // namespace

namespace {

/// stopping.json, checked: the runner writes it, report.md reads every key below.
json read_stopping_file(const std::string& file) {
  const json st = read_json_file(file);
  const auto bad = [&](const std::string& ptr, const std::string& want) {
    throw Error(ErrorKind::bad_input, file + ": " + ptr + ": expected " + want + " (a file pfmc writes; remove it to rebuild the report without it)");
  };
  if (!st.is_object()) bad("/", "an object");
  if (!st.contains("rule") || !st["rule"].is_object() || !st["rule"].contains("statistic") || !st["rule"]["statistic"].is_string() ||
      !st["rule"].contains("half_width") || !st["rule"]["half_width"].is_number())
    bad("/rule", "the stop_when rule with its statistic and half_width");
  for (const char* k : {"stopped_early", "target_met"})
    if (!st.contains(k) || !st[k].is_boolean()) bad(std::string("/") + k, "true or false");
  for (const char* k : {"runs", "configured_runs"})
    if (!st.contains(k) || !st[k].is_number_unsigned()) bad(std::string("/") + k, "a run count");
  if (!st.contains("looks") || !st["looks"].is_array() || st["looks"].empty() || !st["looks"].back().is_object() ||
      !st["looks"].back().contains("half_width") || !st["looks"].back()["half_width"].is_object())
    bad("/looks", "a non-empty array of looks with their half_width");
  return st;
}

}  // namespace

json build_report(const std::string& dir, const ExecutionInfo& exec, std::uint64_t max_runs) {
  std::vector<std::string> order;
  std::map<std::string, CaseAcc> acc;
  PooledCounts overall;
  std::uint64_t max_run = 0;
  const RunsFileSummary file = read_runs_file(dir, [&](const json& h) { refuse_shard(h, dir); }, [&](const json& r) {
    if (r["run"].get<std::uint64_t>() >= max_runs) return;  // a look of stop_when judges only its runs
    acc[r["case"].get<std::string>()].add(r);
    overall.add(r);
    max_run = std::max(max_run, r["run"].get<std::uint64_t>() + 1);
  });
  const json& header = file.header;
  order = file.cases;
  json rep;
  rep["kind"] = "pfmc_report";
  rep["campaign"] = header["campaign"];
  rep["seed"] = header["seed"];
  rep["runs"] = max_run;
  rep["case_order"] = order;
  if (file.torn_last_line) rep["torn_last_line"] = true;  // a running or killed campaign: its last line is not counted
  json cases;
  for (const std::string& name : order) cases[name] = case_json(acc[name], dir, name, true);
  rep["cases"] = cases;
  rep["overall"] = overall_json(overall);
  const fs::path stop_file = fs::path(dir) / "stopping.json";
  if (fs::exists(stop_file)) rep["stopping"] = read_stopping_file(stop_file.string());
  json prov = header["provenance"];
  prov["dispersion_hash"] = header["dispersion_hash"];
  prov["execution"] = execution_json(exec);
  rep["provenance"] = prov;
  return rep;
}

json execution_json(const ExecutionInfo& exec) {
  return {{"threads", exec.threads},
          {"start_time_utc", exec.start_time_utc},
          {"wall_time_s", exec.wall_time_s},
          {"runs_simulated", exec.runs_simulated},
          {"simulations_per_s", exec.wall_time_s > 0 ? static_cast<double>(exec.runs_simulated) / exec.wall_time_s : 0.0},
          {"step_loop_isa", exec.step_loop_isa},
          {"run_timeout_s", exec.run_timeout_s},
          {"mpi_ranks", exec.ranks}};
}

void write_report(const std::string& dir, const json& report) {
  const std::string md = markdown(report, fs::path(dir));  // first: a report that fails to build replaces neither file
  write_file_atomic((fs::path(dir) / "report.json").string(), report.dump(2) + "\n");
  write_file_atomic((fs::path(dir) / "report.md").string(), md);
}

json stop_half_widths(const json& report, const StopRule& rule) {
  json out = json::object();
  for (const auto& name : report["case_order"]) {
    const std::string cs = name.get<std::string>();
    if (!rule.cases.empty() && std::find(rule.cases.begin(), rule.cases.end(), cs) == rule.cases.end()) continue;
    const json& c = report["cases"][cs];
    double lo = std::nan(""), hi = std::nan("");
    if (rule.statistic == "cep50_m" || rule.statistic == "cep90_m") {
      const std::string k = rule.statistic.substr(0, 5);
      lo = num(c["landing"][k + "_ci_low_m"]);
      hi = num(c["landing"][k + "_ci_high_m"]);
    } else {
      lo = num(c["probabilities"][rule.statistic]["ci_low"]);
      hi = num(c["probabilities"][rule.statistic]["ci_high"]);
    }
    const double h = 0.5 * (hi - lo);
    out[cs] = std::isfinite(h) ? json(h) : json(nullptr);
  }
  return out;
}

bool stop_met(const json& half_widths, const StopRule& rule) {
  if (half_widths.empty()) return false;
  for (const auto& [k, v] : half_widths.items())
    if (!v.is_number() || v.get<double>() > rule.half_width) return false;
  return true;
}

std::pair<std::int64_t, std::int64_t> failure_count(const json& report) {
  const json& o = report["overall"];
  const std::int64_t n = o["runs"].get<std::int64_t>();
  const std::int64_t landed = o["status_counts"].value("landed", std::int64_t{0});
  return {n - landed, n};
}

}  // namespace pfmc
