#include "analysis/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "analysis/effects.hpp"
#include "analysis/stats.hpp"
#include "montecarlo/error.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/record_fields.hpp"

namespace fs = std::filesystem;

namespace pfmc {

using nlohmann::json;

const std::vector<MetricSpec>& compared_metrics() {
  static const std::vector<MetricSpec> m = [] {
    std::vector<MetricSpec> out;
    for (const RecordField* f : directed_metrics()) out.push_back({std::string(f->name), f->better == Better::lower});
    return out;
  }();
  return m;
}

const std::vector<MetricSpec>& compared_events() {
  static const std::vector<MetricSpec> e = [] {
    std::vector<MetricSpec> out;
    for (const RecordEvent& ev : record_events()) out.push_back({std::string(ev.name), ev.occurrence_is_bad});
    return out;
  }();
  return e;
}

namespace {

void add_record(Setting& s, const json& r) {
  s.runs.push_back(r["run"].get<std::uint64_t>());
  for (std::size_t m = 0; m < compared_metrics().size(); ++m)
    s.metric[m].push_back(metric_value(*find_record_field(compared_metrics()[m].name), r));
  for (std::size_t e = 0; e < compared_events().size(); ++e)
    s.event[e].push_back(find_record_event(compared_events()[e].name)->occurred(r));
}

/// Values of two settings matched by run index (paired) where both are finite.
void paired_values(const Setting& a, const Setting& b, std::size_t m, std::vector<double>& va, std::vector<double>& vb) {
  std::size_t i = 0, j = 0;
  while (i < a.runs.size() && j < b.runs.size()) {
    if (a.runs[i] < b.runs[j]) ++i;
    else if (b.runs[j] < a.runs[i]) ++j;
    else {
      const double x = a.metric[m][i], y = b.metric[m][j];
      if (std::isfinite(x) && std::isfinite(y)) {
        va.push_back(x);
        vb.push_back(y);
      }
      ++i;
      ++j;
    }
  }
}

std::vector<double> finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? std::nan("") : s / static_cast<double>(v.size());
}

double variance(const std::vector<double>& v) {
  if (v.size() < 2) return std::nan("");
  const double m = mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return s / static_cast<double>(v.size() - 1);
}

json n(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

/// Why two settings can (or cannot) be paired run by run.
std::pair<bool, std::string> pairing(const Setting& a, const Setting& b) {
  if (a.seed != b.seed) return {false, "campaign seeds differ (" + std::to_string(a.seed) + " vs " + std::to_string(b.seed) + ")"};
  if (a.dispersion_hash != b.dispersion_hash)
    return {false, "dispersion hashes differ (" + a.dispersion_hash + " vs " + b.dispersion_hash + "): the runs saw different inputs"};
  std::size_t common = 0;
  std::size_t i = 0, j = 0;
  while (i < a.runs.size() && j < b.runs.size()) {
    if (a.runs[i] < b.runs[j]) ++i;
    else if (b.runs[j] < a.runs[i]) ++j;
    else ++common, ++i, ++j;
  }
  if (common < 2) return {false, "fewer than two run indices in common"};
  return {true, "same campaign seed " + std::to_string(a.seed) + ", dispersion hash " + a.dispersion_hash + " and " +
                    std::to_string(common) + " common run indices: run k of each setting drew its inputs from the same random numbers"};
}

const char* direction_word(bool other_higher, bool lower_is_better) {
  return other_higher == lower_is_better ? "worse" : "better";
}

/// The endpoints a comparison tests, as given or from the baseline's campaign; empty: all.
std::vector<std::string> primary_endpoints(const std::vector<Setting>& settings, const CompareOptions& opt) {
  std::vector<std::string> p;
  for (const std::string& name : opt.primary.empty() ? settings[0].primary_endpoints : opt.primary)
    if (std::find(p.begin(), p.end(), name) == p.end()) p.push_back(name);  // a name listed twice is one test
  for (const std::string& name : p) {
    bool known = false;
    for (const MetricSpec& m : compared_metrics()) known |= m.name == name;
    for (const MetricSpec& e : compared_events()) known |= e.name == name;
    if (!known) {
      std::string valid;
      for (const MetricSpec& m : compared_metrics()) valid += (valid.empty() ? "" : ", ") + m.name;
      for (const MetricSpec& e : compared_events()) valid += ", " + e.name;
      throw Error(ErrorKind::bad_input, "primary endpoint \"" + name + "\": expected one of " + valid);
    }
  }
  return p;
}

}  // namespace

std::vector<Setting> load_settings(const std::string& dir, const std::string& only_case) {
  std::vector<Setting> out;
  std::map<std::string, std::size_t> index;
  const auto on_header = [&](const json& header) {
    refuse_shard(header, dir);
    for (const auto& c : header["cases"]) {
      const std::string name = c.get<std::string>();
      if (!only_case.empty() && name != only_case) continue;
      Setting s;
      s.label = name;
      s.dir = dir;
      s.case_name = name;
      s.seed = header["seed"].get<std::uint64_t>();
      s.dispersion_hash = header["dispersion_hash"].get<std::string>();
      if (header.contains("primary_endpoints"))
        for (const auto& p : header["primary_endpoints"]) s.primary_endpoints.push_back(p.get<std::string>());
      s.metric.resize(compared_metrics().size());
      s.event.resize(compared_events().size());
      index[name] = out.size();
      out.push_back(std::move(s));
    }
    if (out.empty())
      throw Error(ErrorKind::bad_input, (fs::path(dir) / "runs.jsonl").string() + ": no case named \"" + only_case + "\"");
  };
  read_runs_file(dir, on_header, [&](const json& r) {
    const auto it = index.find(r["case"].get<std::string>());
    if (it != index.end()) add_record(out[it->second], r);
  });
  return out;
}

json compare_settings(const std::vector<Setting>& settings, const CompareOptions& opt) {
  if (settings.size() < 2) throw Error(ErrorKind::bad_input, "compare needs at least two settings");
  const Setting& base = settings[0];
  const std::vector<std::string> primary = primary_endpoints(settings, opt);
  const auto confirmatory = [&primary](const std::string& name) {
    return primary.empty() || std::find(primary.begin(), primary.end(), name) != primary.end();
  };
  // Bonferroni over every confirmatory test of every comparison: each verdict's
  // interval is at the same level as its test, so the two cannot disagree.
  const std::size_t per_comparison =
      primary.empty() ? compared_metrics().size() + compared_events().size() : primary.size();
  const std::size_t family = (settings.size() - 1) * per_comparison;
  const double level = opt.alpha / static_cast<double>(family);
  const auto adjust = [family](double p) { return std::min(1.0, static_cast<double>(family) * p); };
  json comps = json::array(), flat = json::array();
  for (std::size_t s = 1; s < settings.size(); ++s) {
    const Setting& other = settings[s];
    const auto [paired, reason] = pairing(base, other);
    json c = {{"baseline", base.label}, {"other", other.label}, {"paired", paired}, {"pairing_reason", reason}};
    json metrics = json::array();
    for (std::size_t m = 0; m < compared_metrics().size(); ++m) {
      const MetricSpec& spec = compared_metrics()[m];
      const bool conf = confirmatory(spec.name);
      const double a_test = conf ? level : opt.alpha;
      json e = {{"metric", spec.name}, {"lower_is_better", spec.lower_is_better},
                {"role", conf ? "confirmatory" : "exploratory"}};
      std::vector<double> a, b;
      if (paired) paired_values(base, other, m, a, b);
      else a = finite(base.metric[m]), b = finite(other.metric[m]);
      if (paired) e["n_pairs"] = a.size();
      else e["n_baseline"] = a.size(), e["n_other"] = b.size();
      if (paired) {
        e["n_missing"] = std::min(base.runs.size(), other.runs.size()) - a.size();  // common runs with a null on either side
      } else {
        e["n_missing_baseline"] = base.metric[m].size() - a.size();
        e["n_missing_other"] = other.metric[m].size() - b.size();
      }
      if (a.size() < 2 || b.size() < 2) {
        e["verdict"] = conf ? "insufficient data" : "exploratory";
        e["note"] = "fewer than two values";
        metrics.push_back(e);
        continue;
      }
      std::vector<double> d;
      if (paired) {
        d.resize(a.size());
        for (std::size_t k = 0; k < a.size(); ++k) d[k] = b[k] - a[k];
      }
      const Shift sh = paired ? signed_rank_shift(d, a_test) : rank_sum_shift(b, a, a_test);
      e["baseline_mean"] = n(mean(a));
      e["other_mean"] = n(mean(b));
      e["mean_difference"] = n(mean(b) - mean(a));
      if (paired) e["n_changed"] = sh.n;
      e["difference"] = n(sh.estimate);
      e["difference_kind"] = paired ? "Hodges-Lehmann shift of the changed pairs (other - baseline)"
                                    : "Hodges-Lehmann shift (other - baseline)";
      e["ci_low"] = n(sh.low);
      e["ci_high"] = n(sh.high);
      e["ci_low_open"] = sh.low_open;
      e["ci_high_open"] = sh.high_open;
      e["ci_level"] = 1.0 - a_test;
      e["ci_method"] = sh.interval_method;
      e["p"] = n(sh.test.p_value);
      e["test"] = sh.test.method;
      // The rank-biserial correlation of the same statistic: (2T − N)/N over the N Walsh averages or pairs.
      const double npairs = paired ? 0.5 * static_cast<double>(sh.n) * static_cast<double>(sh.n + 1)
                                   : static_cast<double>(a.size()) * static_cast<double>(b.size());
      const double rb = npairs > 0.0 ? (2.0 * sh.test.statistic - npairs) / npairs : 0.0;
      if (paired) {
        e["effect_size"] = {{"rank_biserial", rb}, {"cohens_d_paired", n(cohens_d_paired(b, a))}};
        e["correlation"] = n(pearson_correlation(a, b));
        // What common random numbers bought: Var(A) + Var(B) over Var(B − A).
        e["variance_reduction"] = n((variance(a) + variance(b)) / variance(d));
      } else {
        e["effect_size"] = {{"cliffs_delta", rb}, {"hedges_g", n(hedges_g(b, a))}};
      }
      if (conf) {
        const double padj = adjust(sh.test.p_value);
        e["p_adjusted"] = padj;
        // Without ties the two conditions are one (the interval inverts the test); with ties
        // both are asked, so the verdict never disagrees with the interval beside it.
        const bool rejects = padj < opt.alpha, excludes = !sh.contains_zero();
        e["verdict"] = rejects && excludes ? direction_word(sh.low >= 0.0, spec.lower_is_better) : "no detectable difference";
        if (rejects != excludes)
          e["note"] = "tied values: the exact test and the interval disagree at this level, so there is no verdict";
        else if (rejects && excludes && (mean(b) - mean(a)) * sh.estimate < 0.0)
          e["note"] = "the mean difference has the other sign: a few large changes go the other way";
      } else {
        e["verdict"] = "exploratory";
      }
      flat.push_back({{"metric", spec.name}, {"baseline", c["baseline"]}, {"other", c["other"]}, {"role", e["role"]},
                      {"difference", e["difference"]}, {"ci_low", e["ci_low"]}, {"ci_high", e["ci_high"]},
                      {"ci_level", e["ci_level"]}, {"p_adjusted", e.value("p_adjusted", json(nullptr))},
                      {"verdict", e["verdict"]}});
      metrics.push_back(e);
    }
    json events = json::array();
    for (std::size_t v = 0; v < compared_events().size(); ++v) {
      const MetricSpec& spec = compared_events()[v];
      const bool conf = confirmatory(spec.name);
      const double a_test = conf ? level : opt.alpha;
      json e = {{"event", spec.name}, {"occurrence_is_bad", spec.lower_is_better},
                {"role", conf ? "confirmatory" : "exploratory"}};
      std::int64_t ka = 0, kb = 0, na = 0, nb = 0;
      TestResult t;
      RiskDifference rd;
      if (paired) {
        std::int64_t b10 = 0, b01 = 0;  // baseline yes / other no, and the reverse
        std::size_t i = 0, j = 0;
        while (i < base.runs.size() && j < other.runs.size()) {
          if (base.runs[i] < other.runs[j]) ++i;
          else if (other.runs[j] < base.runs[i]) ++j;
          else {
            const bool x = base.event[v][i], y = other.event[v][j];
            ka += x;
            kb += y;
            ++na;
            b10 += x && !y;
            b01 += !x && y;
            ++i;
            ++j;
          }
        }
        nb = na;
        t = mcnemar_test(b10, b01);
        rd = paired_risk_difference(b10, b01, na, a_test);
        e["discordant"] = {{"baseline_only", b10}, {"other_only", b01}};
      } else {
        for (char x : base.event[v]) ka += x;
        for (char y : other.event[v]) kb += y;
        na = static_cast<std::int64_t>(base.event[v].size());
        nb = static_cast<std::int64_t>(other.event[v].size());
        t = fisher_exact_test(ka, na, kb, nb);
        rd = unpaired_risk_difference(ka, na, kb, nb, a_test);
      }
      const Proportion pa = wilson_interval(ka, na, opt.alpha), pb = wilson_interval(kb, nb, opt.alpha);
      e["baseline"] = {{"count", ka}, {"n", na}, {"estimate", pa.estimate}, {"ci_low", pa.ci_low}, {"ci_high", pa.ci_high}};
      e["other"] = {{"count", kb}, {"n", nb}, {"estimate", pb.estimate}, {"ci_low", pb.ci_low}, {"ci_high", pb.ci_high}};
      e["difference"] = n(rd.estimate);
      e["difference_kind"] = "risk difference (other - baseline)";
      e["ci_low"] = n(rd.low);
      e["ci_high"] = n(rd.high);
      e["ci_level"] = 1.0 - a_test;
      e["ci_method"] = rd.interval_method;
      e["p"] = n(t.p_value);
      e["test"] = t.method;
      if (conf) {
        const double padj = adjust(t.p_value);
        e["p_adjusted"] = padj;
        const bool excludes = rd.low > 0.0 || rd.high < 0.0;
        // The exact test decides; the score interval must agree, or there is no verdict.
        if (padj < opt.alpha && excludes) e["verdict"] = direction_word(rd.low > 0.0, spec.lower_is_better);
        else e["verdict"] = "no detectable difference";
        if ((padj < opt.alpha) != excludes)
          e["note"] = excludes ? "the interval excludes 0 but the exact test does not reject: no verdict"
                               : "the exact test rejects but the interval includes 0: no verdict";
      } else {
        e["verdict"] = "exploratory";
      }
      events.push_back(e);
    }
    c["metrics"] = metrics;
    c["events"] = events;
    comps.push_back(c);
  }
  json labels = json::array();
  for (const Setting& s : settings) labels.push_back(s.label);
  json prim = json::array();
  for (const std::string& p : primary) prim.push_back(p);
  return {{"kind", "pfmc_comparison"},
          {"alpha", opt.alpha},
          {"baseline", base.label},
          {"settings", labels},
          {"multiplicity",
           {{"method", "Bonferroni"},
            {"family_size", family},
            {"level_per_test", level},
            {"primary_endpoints", prim},
            {"family", primary.empty() ? "every metric and event of every comparison against the baseline"
                                       : "the primary endpoints of every comparison against the baseline; "
                                         "the other endpoints are exploratory (unadjusted, no verdict)"}}},
          {"comparisons", comps},
          {"metrics", flat},
          {"provenance", static_provenance()}};
}

namespace {
std::string f(const json& v, const char* fmt = "%.3g") {
  if (!v.is_number()) return "–";
  char b[64];
  std::snprintf(b, sizeof b, fmt, v.get<double>());
  return b;
}
}  // namespace

namespace {
/// "[a, b]" with a parenthesis at an open end.
std::string interval(const json& e) {
  if (!e.contains("ci_low")) return "–";
  // A null end is unbounded: no shift on that side is rejected at this level.
  const std::string lo = e["ci_low"].is_null() ? "−∞" : f(e["ci_low"]), hi = e["ci_high"].is_null() ? "∞" : f(e["ci_high"]);
  return std::string(e.value("ci_low_open", false) ? "(" : "[") + lo + ", " + hi +
         (e.value("ci_high_open", false) ? ")" : "]");
}
}  // namespace

std::string comparison_markdown(const json& cmp) {
  std::ostringstream md;
  const json& mult = cmp["multiplicity"];
  const double alpha = cmp["alpha"].get<double>();
  md << "# pfmc comparison\n\nBaseline: **" << cmp["baseline"].get<std::string>() << "**. Differences are other − baseline.\n\n"
     << "How to read it:\n"
     << "- **Family-wise error.** " << mult["family_size"].get<std::size_t>() << " confirmatory tests ("
     << mult["family"].get<std::string>() << "), Bonferroni-adjusted: each is run at level α/" << mult["family_size"]
     << " = " << f(mult["level_per_test"]) << ", and its interval is at confidence 1 − α/" << mult["family_size"]
     << ", so the chance of any false verdict in this file is at most α = " << alpha << ".";
  if (!mult["primary_endpoints"].empty()) {
    md << " Primary endpoints:";
    for (const json& p : mult["primary_endpoints"]) md << " " << p.get<std::string>();
    md << "; the rest are exploratory: unadjusted " << f(json(100.0 * (1.0 - alpha)), "%g")
       << " % intervals and p-values, no verdict.";
  }
  md << "\n- **Metrics.** The shift is the Hodges–Lehmann estimate; its interval is the set of shifts the rank test "
        "does not reject (Wilcoxon signed-rank on the pairs that changed when paired, Mann–Whitney otherwise), so a "
        "verdict is given exactly when the interval excludes 0 and points the way the interval lies. Under common random "
        "numbers many pairs do not change at all; the shift describes the ones that did (\"changed\" counts them) and "
        "the mean difference over all pairs is shown beside it.\n"
     << "- **Events.** Risk difference with a score interval (Tango when paired, Newcombe otherwise); p from an exact "
        "test (McNemar's binomial test when paired, Fisher otherwise). A verdict needs both the adjusted p below α and "
        "the interval clear of 0.\n\n";
  for (const json& c : cmp["comparisons"]) {
    const bool paired = c["paired"].get<bool>();
    md << "## " << c["other"].get<std::string>() << " vs " << c["baseline"].get<std::string>() << "\n\n"
       << (paired ? "Paired: " : "Unpaired: ") << c["pairing_reason"].get<std::string>() << ".\n\n"
       << "| endpoint | baseline mean | other mean | mean difference | " << (paired ? "changed | " : "")
       << "shift or risk difference [interval] | level | p | adjusted p | verdict |\n|---|---|---|---|"
       << (paired ? "---|" : "") << "---|---|---|---|---|\n";
    for (const json& e : c["metrics"]) {
      md << "| " << e["metric"].get<std::string>() << " | " << f(e.value("baseline_mean", json(nullptr))) << " | "
         << f(e.value("other_mean", json(nullptr))) << " | " << f(e.value("mean_difference", json(nullptr))) << " | ";
      if (paired) md << (e.contains("n_changed") ? std::to_string(e["n_changed"].get<std::size_t>()) + "/" + std::to_string(e["n_pairs"].get<std::size_t>()) : "–") << " | ";
      md << f(e.value("difference", json(nullptr))) << " " << interval(e) << " | " << f(e.value("ci_level", json(nullptr)), "%.4g")
         << " | " << f(e.value("p", json(nullptr))) << " | " << f(e.value("p_adjusted", json(nullptr))) << " | "
         << e.value("verdict", std::string("–")) << (e.contains("note") ? " (" + e["note"].get<std::string>() + ")" : "") << " |\n";
    }
    for (const json& e : c["events"]) {
      md << "| P(" << e["event"].get<std::string>() << ") | " << f(e["baseline"]["estimate"], "%.4f") << " | "
         << f(e["other"]["estimate"], "%.4f") << " | " << f(e["difference"], "%.4f") << " | ";
      if (paired) md << e["discordant"]["baseline_only"].get<std::int64_t>() + e["discordant"]["other_only"].get<std::int64_t>() << " discordant | ";
      md << f(e["difference"], "%.4f") << " " << interval(e) << " | " << f(e.value("ci_level", json(nullptr)), "%.4g") << " | "
         << f(e.value("p", json(nullptr))) << " | " << f(e.value("p_adjusted", json(nullptr))) << " | "
         << e.value("verdict", std::string("–")) << (e.contains("note") ? " (" + e["note"].get<std::string>() + ")" : "") << " |\n";
    }
    if (paired) {
      md << "\nCorrelation between paired runs (what common random numbers bought, as Var(A)+Var(B) over Var(B−A)):\n\n";
      for (const json& e : c["metrics"])
        if (e.contains("correlation"))
          md << "- " << e["metric"].get<std::string>() << ": ρ = " << f(e["correlation"]) << ", variance reduction ×"
             << f(e["variance_reduction"]) << "\n";
    }
    md << "\n";
  }
  return md.str();
}

}  // namespace pfmc
