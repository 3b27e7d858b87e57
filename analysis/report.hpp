// The campaign report: report.json (schema in docs/report-schema.md) and a
// short report.md beside it, computed by streaming runs.jsonl.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

#include "montecarlo/campaign.hpp"

namespace pfmc {

/// Facts about this execution, kept under provenance.execution: the only
/// part of report.json that differs between two executions of one campaign.
struct ExecutionInfo {
  int threads = 0;
  std::string start_time_utc;
  double wall_time_s = 0.0;
  std::uint64_t runs_simulated = 0;  ///< (run, case) simulations by this execution (not resumed)
  std::string step_loop_isa;         ///< instruction set of the step loop's lanes (core/lanes.hpp)
  double run_timeout_s = 0.0;        ///< the wall-clock watchdog of this execution (0: none)
  int ranks = 1;                     ///< MPI ranks (1: one process); `threads` is per rank
};

/// Reads dir/runs.jsonl (read_runs_file) and returns the report over its
/// first `max_runs` runs (all by default; a look of stop_when passes its run
/// count, so that a resumed file holding more runs is judged as the
/// uninterrupted campaign was at that look). Throws Error (bad_input) for a
/// runs file or stopping.json the reader refuses.
nlohmann::json build_report(const std::string& dir, const ExecutionInfo& exec,
                            std::uint64_t max_runs = std::numeric_limits<std::uint64_t>::max());

/// report.json's provenance.execution (docs/report-schema.md); shard.json holds the same object.
nlohmann::json execution_json(const ExecutionInfo& exec);

/// Writes dir/report.json and dir/report.md (temporary name, then rename).
void write_report(const std::string& dir, const nlohmann::json& report);

/// The half-width of the stop rule's statistic in each case it names (all
/// cases when none), from a report: (ci_high − ci_low)/2 of the event's Wilson
/// interval or of the CEP's interval; null where there is no interval.
nlohmann::json stop_half_widths(const nlohmann::json& report, const StopRule& rule);
/// Whether every half-width is a number no larger than the rule's target.
bool stop_met(const nlohmann::json& half_widths, const StopRule& rule);

/// Records whose status is not `landed`, over all cases, and the total.
std::pair<std::int64_t, std::int64_t> failure_count(const nlohmann::json& report);

}  // namespace pfmc
