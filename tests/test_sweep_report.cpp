// A sweep's ranking and sweep.md (analysis/sweep_report.cpp), on hand-made
// settings: lexicographic on the estimates, each criterion's direction, ties
// in the settings' order, a missing estimate last, intervals beside them.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analysis/compare.hpp"
#include "analysis/sweep_report.hpp"

using nlohmann::json;

namespace {

json proportion(double estimate) { return {{"estimate", estimate}, {"ci_low", estimate / 2}, {"ci_high", estimate * 2 + 0.01}}; }

/// A report case: P(collision), and landing_error_max_m's p95 as the report gives it.
json report_case(double p_collision, json p95) {
  return {{"probabilities", {{"collision", proportion(p_collision)}, {"mission_success", proportion(1.0 - p_collision)}}},
          {"metrics", {{"landing_error_max_m", {{"p95", p95}, {"max", p95}}}, {"min_separation_m", {{"mean", 10.0}}}}}};
}

/// A setting whose per-run min_separation_m values are `sep` (other metrics empty).
pfmc::Setting setting(const std::string& name, std::vector<double> sep) {
  pfmc::Setting s;
  s.label = s.case_name = name;
  s.metric.resize(pfmc::compared_metrics().size());
  for (std::size_t m = 0; m < pfmc::compared_metrics().size(); ++m)
    if (pfmc::compared_metrics()[m].name == "min_separation_m") s.metric[m] = sep;
  return s;
}

std::vector<std::string> order(const json& ranking) {
  std::vector<std::string> o;
  for (const json& r : ranking) o.push_back(r["setting"]);
  return o;
}

}  // namespace

TEST(SweepReport, RanksLexicographicallyOnTheEstimatesWithTiesInSettingOrder) {
  const json report = {{"cases",
                        {{"base", report_case(0.02, 40.0)},
                         {"a", report_case(0.01, 55.0)},
                         {"b", report_case(0.01, 35.0)},
                         {"c", report_case(0.02, 40.0)},  // ties base on both criteria
                         {"d", report_case(0.00, nullptr)}}}};
  const std::vector<pfmc::Setting> settings = {setting("base", {}), setting("a", {}), setting("b", {}), setting("c", {}),
                                               setting("d", {})};
  std::vector<pfmc::Objective> obj = {{"collision", "", false}, {"landing_error_max_m", "p95", false}};
  const json ranking = pfmc::sweep_ranking(obj, report, settings);
  // d has the lowest P(collision); b beats a on p95; base before c (a tie).
  EXPECT_EQ(order(ranking), (std::vector<std::string>{"d", "b", "a", "base", "c"}));
  EXPECT_EQ(ranking[0]["rank"], 1);
  EXPECT_EQ(ranking[0]["objective"][0]["criterion"], "collision");
  EXPECT_EQ(ranking[0]["objective"][1]["criterion"], "landing_error_max_m:p95");
  EXPECT_DOUBLE_EQ(ranking[0]["objective"][0]["ci_high"].get<double>(), 0.01);

  // The same settings ranked by p95 first: the missing estimate (d) goes last.
  obj = {{"landing_error_max_m", "p95", false}, {"collision", "", false}};
  EXPECT_EQ(order(pfmc::sweep_ranking(obj, report, settings)), (std::vector<std::string>{"b", "base", "c", "a", "d"}));
  // Higher is better: mission success ranks the lowest collision probability first as well.
  obj = {{"mission_success", "", true}};
  EXPECT_EQ(order(pfmc::sweep_ranking(obj, report, settings)).front(), "d");
}

TEST(SweepReport, MetricObjectivesGetIntervalsFromThePerRunValues) {
  const pfmc::Setting s = setting("base", {10.0, 12.0, 14.0, 16.0, 18.0});
  const json rc = report_case(0.0, 1.0);
  const json mean = pfmc::objective_value({"min_separation_m", "mean", true}, rc, s);
  EXPECT_DOUBLE_EQ(mean["estimate"].get<double>(), 14.0);
  EXPECT_LT(mean["ci_low"].get<double>(), 14.0);
  EXPECT_GT(mean["ci_high"].get<double>(), 14.0);
  const json p50 = pfmc::objective_value({"min_separation_m", "p50", true}, rc, s);
  EXPECT_DOUBLE_EQ(p50["estimate"].get<double>(), 14.0);
  EXPECT_TRUE(p50.contains("ci_low"));
  // min and max have no interval; fewer than two values fall back to the report's statistic.
  EXPECT_FALSE(pfmc::objective_value({"landing_error_max_m", "max", false}, rc, s).contains("ci_low"));
  EXPECT_DOUBLE_EQ(pfmc::objective_value({"landing_error_max_m", "p95", false}, rc, s)["estimate"].get<double>(), 1.0);
}

TEST(SweepReport, MarkdownHasOneRowPerSettingWithItsIntervals) {
  const json report = {{"cases", {{"base", report_case(0.02, 40.0)}, {"a", report_case(0.01, 55.0)}}}};
  const std::vector<pfmc::Objective> obj = {{"collision", "", false}, {"landing_error_max_m", "p95", false}};
  const json ranking = pfmc::sweep_ranking(obj, report, {setting("base", {}), setting("a", {})});
  const json cmp = {{"baseline", "base"}, {"alpha", 0.05}, {"comparisons", json::array()}};
  const std::string md = pfmc::sweep_markdown("tiny", 2, 30, obj, ranking, cmp);
  EXPECT_NE(md.find("# pfmc sweep: tiny\n\n2 settings on the same 30 dispersed runs"), std::string::npos) << md;
  EXPECT_NE(md.find("| rank | setting | P(collision) | landing_error_max_m p95 |\n|---|---|---|---|\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1 | a | 0.01 [0.005, 0.03] | 55 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 | base | 0.02 [0.01, 0.05] | 40 |\n"), std::string::npos) << md;
  EXPECT_NE(md.find("# pfmc comparison"), std::string::npos);
  EXPECT_EQ(pfmc::ranking_json(ranking)["kind"], "pfmc_sweep_ranking");
}
