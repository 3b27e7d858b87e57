// Sweeps: a grid (or list) of gain settings run as the cases of one campaign,
// so every setting flies the same dispersed runs (common random numbers).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "montecarlo/campaign.hpp"

namespace pfmc {

/// One ranking criterion: an event probability ("collision") or a metric
/// statistic ("landing_error_max_m:p95"); lower is better unless noted.
struct Objective {
  std::string name;       ///< event or metric name
  std::string statistic;  ///< "" for events; mean, p50, p95, p99, max for metrics
  bool higher_is_better = false;
};

struct Sweep {
  std::string name = "sweep";
  Campaign campaign;                ///< cases: the baseline first, then every setting
  std::vector<Objective> objective;
  nlohmann::json resolved;          ///< the sweep file with its campaign inlined
};

/// `pfmc sweep` runs a grid of more settings than this only with --force:
/// each setting multiplies the campaign's cost, and a typo in a grid
/// (a value list pasted twice, an extra axis) is more likely than a study of
/// that size.
inline constexpr std::size_t kMaxSweepSettings = 256;
/// No sweep expands beyond this many settings, --force or not (each is a
/// validated scenario in memory, and every one flies every run).
inline constexpr std::size_t kHardMaxSweepSettings = 10000;

/// Reads a sweep file: {"kind": "sweep", "name", "campaign": path or inline,
/// "case": the campaign case to start from, "runs" (optional), "grid":
/// {"/json/pointer": [values…]} or "settings": [{"name", "patch"}], "objective": [...]}.
/// Throws ConfigError listing every problem.
Sweep load_sweep(const std::string& path);

/// The sweep a folder ran, from what it wrote: sweep.json (the resolved
/// sweep, for its name and objective) and campaign.json (its campaign, the
/// settings as cases). `pfmc merge` ranks a sharded sweep with it.
Sweep read_resolved_sweep(const std::string& sweep_json, const std::string& campaign_json);

}  // namespace pfmc
