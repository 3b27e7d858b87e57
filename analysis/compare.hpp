// Comparing settings (gain sets, gust levels, campaigns): paired under common
// random numbers when the runs share seed and dispersions, unpaired otherwise.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pfmc {

/// One setting: one case of one campaign output directory, as per-run values.
struct Setting {
  std::string label;            ///< "case" or "dir:case"
  std::string dir, case_name;
  std::uint64_t seed = 0;
  std::string dispersion_hash;
  std::vector<std::uint64_t> runs;                    ///< run indices, ascending
  std::vector<std::vector<double>> metric;            ///< [metric][k], NaN if missing
  std::vector<std::vector<char>> event;               ///< [event][k]
};

/// A compared metric or event and its direction.
struct MetricSpec {
  std::string name;
  bool lower_is_better;  ///< for an event: an occurrence is bad
};
/// The continuous metrics compared: every per-run metric of the table of
/// record fields with a direction (montecarlo/record_fields.hpp), in table order.
const std::vector<MetricSpec>& compared_metrics();
/// The binary outcomes compared: every event of the table, in table order.
const std::vector<MetricSpec>& compared_events();

/// Reads every case (or only `only_case`) of a campaign directory.
/// Throws Error (kind bad_input) naming the file on a missing or malformed runs.jsonl.
std::vector<Setting> load_settings(const std::string& dir, const std::string& only_case);

struct CompareOptions {
  double alpha = 0.05;
  int bootstrap_resamples = 2000;
  std::uint64_t bootstrap_seed = 1;  ///< the resampling stream is seeded: reports are reproducible
};

/// Every setting against the first (the baseline). Returns comparison.json.
nlohmann::json compare_settings(const std::vector<Setting>& settings, const CompareOptions& opt);

/// comparison.md from comparison.json.
std::string comparison_markdown(const nlohmann::json& comparison);

}  // namespace pfmc
