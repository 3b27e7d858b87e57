// A sweep's ranking (ranking.json) and its Markdown view (sweep.md),
// docs/compare.md §4 and docs/report-schema.md §5.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/compare.hpp"
#include "montecarlo/sweep.hpp"

namespace pfmc {

/// The value a setting is ranked by on one criterion, with its 95 % interval
/// where there is one: {estimate[, ci_low, ci_high]}. `report_case` is the
/// setting's case in report.json, `s` its per-run values.
nlohmann::json objective_value(const Objective& o, const nlohmann::json& report_case, const Setting& s);

/// The "ranking" array of ranking.json: every setting, best first,
/// lexicographic over the criteria on their estimates (a missing estimate
/// last); ties keep the settings' order.
nlohmann::json sweep_ranking(const std::vector<Objective>& objective, const nlohmann::json& report,
                             const std::vector<Setting>& settings);

/// ranking.json: {"kind": "pfmc_sweep_ranking", "ranking", "provenance"}.
nlohmann::json ranking_json(const nlohmann::json& ranking);

/// sweep.md: the ranking table, then comparison.md.
std::string sweep_markdown(const std::string& name, std::size_t settings, std::uint64_t runs,
                           const std::vector<Objective>& objective, const nlohmann::json& ranking,
                           const nlohmann::json& comparison);

}  // namespace pfmc
