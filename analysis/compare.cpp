#include "analysis/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>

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
                    std::to_string(common) + " common run indices: run k of each setting saw the same inputs"};
}

/// Two-sided two-proportion z test (pooled), for unpaired binary outcomes.
double two_proportion_p(std::int64_t k1, std::int64_t n1, std::int64_t k2, std::int64_t n2) {
  if (n1 == 0 || n2 == 0) return 1.0;
  const double dn1 = static_cast<double>(n1), dn2 = static_cast<double>(n2);
  const double p = static_cast<double>(k1 + k2) / (dn1 + dn2);
  const double se = std::sqrt(p * (1.0 - p) * (1.0 / dn1 + 1.0 / dn2));
  if (se == 0.0) return 1.0;
  const double z = (static_cast<double>(k2) / dn2 - static_cast<double>(k1) / dn1) / se;
  return 2.0 * boost::math::cdf(boost::math::complement(boost::math::normal_distribution<double>(), std::abs(z)));
}

std::string verdict(double diff, double p_adj, double alpha, bool lower_is_better) {
  if (!(p_adj < alpha) || diff == 0.0 || !std::isfinite(diff)) return "no detectable difference";
  return (diff < 0.0) == lower_is_better ? "better" : "worse";
}

}  // namespace

std::vector<Setting> load_settings(const std::string& dir, const std::string& only_case) {
  const fs::path file = fs::path(dir) / "runs.jsonl";
  std::ifstream f(file, std::ios::binary);
  if (!f) throw Error(ErrorKind::bad_input, file.string() + ": cannot be read (is " + dir + " a campaign output directory?)");
  std::string line;
  json header;
  try {
    if (!std::getline(f, line)) throw std::runtime_error("empty");
    header = json::parse(line);
  } catch (const std::exception&) {
    throw Error(ErrorKind::bad_input, file.string() + ": the first line is not a runs header");
  }
  std::vector<Setting> out;
  std::map<std::string, std::size_t> index;
  for (const auto& c : header["cases"]) {
    const std::string name = c.get<std::string>();
    if (!only_case.empty() && name != only_case) continue;
    Setting s;
    s.label = name;
    s.dir = dir;
    s.case_name = name;
    s.seed = header["seed"].get<std::uint64_t>();
    s.dispersion_hash = header["dispersion_hash"].get<std::string>();
    s.metric.resize(compared_metrics().size());
    s.event.resize(compared_events().size());
    index[name] = out.size();
    out.push_back(std::move(s));
  }
  if (out.empty()) throw Error(ErrorKind::bad_input, file.string() + ": no case named \"" + only_case + "\"");
  std::size_t lineno = 1;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.empty()) continue;
    json r;
    try {
      r = json::parse(line);
    } catch (const json::exception&) {
      if (f.peek() == EOF) break;  // a torn last line of a running or killed campaign
      throw Error(ErrorKind::bad_input, file.string() + ":" + std::to_string(lineno) + ": not JSON");
    }
    const auto it = index.find(r["case"].get<std::string>());
    if (it != index.end()) add_record(out[it->second], r);
  }
  return out;
}

json compare_settings(const std::vector<Setting>& settings, const CompareOptions& opt) {
  if (settings.size() < 2) throw Error(ErrorKind::bad_input, "compare needs at least two settings");
  const Setting& base = settings[0];
  json comps = json::array();
  // Raw p-values per metric/event across comparisons, for Holm.
  std::map<std::string, std::vector<double>> raw_p;
  for (std::size_t s = 1; s < settings.size(); ++s) {
    const Setting& other = settings[s];
    const auto [paired, reason] = pairing(base, other);
    json c = {{"baseline", base.label}, {"other", other.label}, {"paired", paired}, {"pairing_reason", reason}};
    json metrics = json::array();
    for (std::size_t m = 0; m < compared_metrics().size(); ++m) {
      const MetricSpec& spec = compared_metrics()[m];
      json e = {{"metric", spec.name}, {"lower_is_better", spec.lower_is_better}};
      if (paired) {
        std::vector<double> a, b;
        paired_values(base, other, m, a, b);
        e["n_pairs"] = a.size();
        if (a.size() >= 2) {
          std::vector<double> d(a.size());
          for (std::size_t k = 0; k < a.size(); ++k) d[k] = b[k] - a[k];
          const Interval ci = paired_bootstrap_mean_difference(b, a, opt.bootstrap_resamples, opt.bootstrap_seed + m, opt.alpha);
          const TestResult w = wilcoxon_signed_rank(b, a);
          const TestResult t = paired_t_test(b, a);
          const double rho = pearson_correlation(a, b);
          e["baseline_mean"] = n(mean(a));
          e["other_mean"] = n(mean(b));
          e["difference"] = n(mean(d));
          e["ci_low"] = n(ci.low);
          e["ci_high"] = n(ci.high);
          e["ci_method"] = "paired bootstrap (BCa), " + std::to_string(opt.bootstrap_resamples) + " resamples";
          e["p"] = n(w.p_value);
          e["test"] = w.method;
          e["paired_t_p"] = n(t.p_value);
          e["effect_size"] = {{"cohens_d_paired", n(cohens_d_paired(b, a))}, {"rank_biserial", n(rank_biserial_paired(b, a))}};
          e["correlation"] = n(rho);
          // What common random numbers bought: Var(A) + Var(B) over Var(B − A).
          e["variance_reduction"] = n((variance(a) + variance(b)) / variance(d));
        }
      } else {
        const std::vector<double> a = finite(base.metric[m]), b = finite(other.metric[m]);
        e["n_baseline"] = a.size();
        e["n_other"] = b.size();
        if (a.size() >= 2 && b.size() >= 2) {
          const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
          const double va = variance(a) / na, vb = variance(b) / nb;
          const double df = (va + vb) * (va + vb) / (va * va / (na - 1.0) + vb * vb / (nb - 1.0));
          const double half = (va + vb) > 0.0
                                  ? boost::math::quantile(boost::math::students_t_distribution<double>(df), 1.0 - opt.alpha / 2.0) *
                                        std::sqrt(va + vb)
                                  : 0.0;
          const double diff = mean(b) - mean(a);
          const TestResult u = mann_whitney_u(b, a);
          e["baseline_mean"] = n(mean(a));
          e["other_mean"] = n(mean(b));
          e["difference"] = n(diff);
          e["ci_low"] = n(diff - half);
          e["ci_high"] = n(diff + half);
          e["ci_method"] = "Welch t";
          e["p"] = n(u.p_value);
          e["test"] = u.method;
          e["welch_t_p"] = n(welch_t_test(b, a).p_value);
          e["effect_size"] = {{"hedges_g", n(hedges_g(b, a))}, {"cliffs_delta", n(cliffs_delta(b, a))}};
        }
      }
      raw_p[spec.name].push_back(e.contains("p") && e["p"].is_number() ? e["p"].get<double>() : 1.0);
      metrics.push_back(e);
    }
    json events = json::array();
    for (std::size_t v = 0; v < compared_events().size(); ++v) {
      const MetricSpec& spec = compared_events()[v];
      json e = {{"event", spec.name}, {"occurrence_is_bad", spec.lower_is_better}};
      std::int64_t ka = 0, kb = 0, na = 0, nb = 0;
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
            ++nb;
            b10 += x && !y;
            b01 += !x && y;
            ++i;
            ++j;
          }
        }
        const TestResult mc = mcnemar_test(b10, b01);
        e["discordant"] = {{"baseline_only", b10}, {"other_only", b01}};
        e["p"] = n(mc.p_value);
        e["test"] = mc.method;
      } else {
        for (char x : base.event[v]) ka += x;
        for (char y : other.event[v]) kb += y;
        na = static_cast<std::int64_t>(base.event[v].size());
        nb = static_cast<std::int64_t>(other.event[v].size());
        e["p"] = n(two_proportion_p(ka, na, kb, nb));
        e["test"] = "two-proportion z (pooled)";
      }
      const Proportion pa = wilson_interval(ka, na, opt.alpha), pb = wilson_interval(kb, nb, opt.alpha);
      e["baseline"] = {{"count", ka}, {"n", na}, {"estimate", pa.estimate}, {"ci_low", pa.ci_low}, {"ci_high", pa.ci_high}};
      e["other"] = {{"count", kb}, {"n", nb}, {"estimate", pb.estimate}, {"ci_low", pb.ci_low}, {"ci_high", pb.ci_high}};
      e["difference"] = pb.estimate - pa.estimate;
      raw_p[spec.name].push_back(e["p"].is_number() ? e["p"].get<double>() : 1.0);
      events.push_back(e);
    }
    c["metrics"] = metrics;
    c["events"] = events;
    comps.push_back(c);
  }
  // Holm across the comparisons against the baseline, per metric and per event.
  json flat = json::array();
  for (auto& [name, ps] : raw_p) {
    const std::vector<double> adj = holm_adjust(ps);
    for (std::size_t s = 0; s < adj.size(); ++s) {
      json& c = comps[s];
      for (json* list : {&c["metrics"], &c["events"]})
        for (json& e : *list) {
          const bool is_metric = e.contains("metric");
          if ((is_metric ? e["metric"] : e["event"]) != name) continue;
          e["p_adjusted"] = adj[s];
          const bool lower = is_metric ? e["lower_is_better"].get<bool>() : e["occurrence_is_bad"].get<bool>();
          const double diff = e.contains("difference") && e["difference"].is_number() ? e["difference"].get<double>() : 0.0;
          e["verdict"] = verdict(diff, adj[s], opt.alpha, lower);
          if (is_metric)
            flat.push_back({{"metric", name}, {"baseline", c["baseline"]}, {"other", c["other"]}, {"difference", e.value("difference", json(nullptr))},
                            {"ci_low", e.value("ci_low", json(nullptr))}, {"ci_high", e.value("ci_high", json(nullptr))},
                            {"p_adjusted", adj[s]}, {"verdict", e["verdict"]}});
        }
    }
  }
  json labels = json::array();
  for (const Setting& s : settings) labels.push_back(s.label);
  return {{"kind", "pfmc_comparison"},
          {"alpha", opt.alpha},
          {"baseline", base.label},
          {"settings", labels},
          {"holm", "p-values adjusted by Holm across the comparisons against the baseline, per metric and per event"},
          {"bootstrap", {{"resamples", opt.bootstrap_resamples}, {"seed", opt.bootstrap_seed}}},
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

std::string comparison_markdown(const json& cmp) {
  std::ostringstream md;
  md << "# pfmc comparison\n\nBaseline: **" << cmp["baseline"].get<std::string>() << "**. α = " << cmp["alpha"]
     << "; p-values Holm-adjusted across the " << cmp["comparisons"].size()
     << " comparison(s) against the baseline. Differences are other − baseline. For metrics the interval is for the "
        "mean difference (paired bootstrap BCa, or Welch t when unpaired) and p is from a rank test of location (Wilcoxon "
        "signed-rank when paired, Mann–Whitney otherwise), so a heavy-tailed metric can show a detectable shift with a "
        "mean interval that includes 0. Events use McNemar (paired) or a two-proportion z test. The verdict follows the "
        "adjusted p.\n\n";
  for (const json& c : cmp["comparisons"]) {
    md << "## " << c["other"].get<std::string>() << " vs " << c["baseline"].get<std::string>() << "\n\n"
       << (c["paired"].get<bool>() ? "Paired: " : "Unpaired: ") << c["pairing_reason"].get<std::string>() << ".\n\n"
       << "| metric | baseline | other | difference [" << f(json(100.0 * (1.0 - cmp["alpha"].get<double>())), "%g")
       << " % CI] | p | adjusted p | verdict |\n|---|---|---|---|---|---|---|\n";
    for (const json& e : c["metrics"])
      md << "| " << e["metric"].get<std::string>() << " | " << f(e.value("baseline_mean", json(nullptr))) << " | "
         << f(e.value("other_mean", json(nullptr))) << " | " << f(e.value("difference", json(nullptr))) << " ["
         << f(e.value("ci_low", json(nullptr))) << ", " << f(e.value("ci_high", json(nullptr))) << "] | "
         << f(e.value("p", json(nullptr))) << " | " << f(e.value("p_adjusted", json(nullptr))) << " | "
         << e.value("verdict", std::string("–")) << " |\n";
    for (const json& e : c["events"])
      md << "| P(" << e["event"].get<std::string>() << ") | " << f(e["baseline"]["estimate"], "%.4f") << " | "
         << f(e["other"]["estimate"], "%.4f") << " | " << f(e["difference"], "%.4f") << " | " << f(e.value("p", json(nullptr)))
         << " | " << f(e.value("p_adjusted", json(nullptr))) << " | " << e.value("verdict", std::string("–")) << " |\n";
    if (c["paired"].get<bool>()) {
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
