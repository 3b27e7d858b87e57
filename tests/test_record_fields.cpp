// The one table of record fields (montecarlo/record_fields.hpp) against what
// is written and read: the schema lists exactly the keys of a real record, in
// order, with their units and summaries; the report, compare and the sweep
// use exactly the table's metrics and events; the docs describe every field.
// These tests keep docs/extending.md's "How to add a metric" true.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "analysis/compare.hpp"
#include "analysis/report.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/config.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/record_fields.hpp"
#include "montecarlo/sweep.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using pfmc_test::scratch;
using pfmc_test::slurp;

namespace {

json paper_campaign_json(int runs) {
  json c = json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/campaign_paper.json"));
  c["scenario"] = json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/paper.json"));
  c["runs"] = runs;
  return c;
}

pfmc::Campaign paper_campaign(int runs) {
  return pfmc::parse_campaign(paper_campaign_json(runs), "paper campaign", PFMC_SOURCE_DIR);
}

std::vector<std::string> keys(const json& j) {
  std::vector<std::string> k;
  for (auto it = j.begin(); it != j.end(); ++it) k.push_back(it.key());
  return k;
}

std::vector<std::string> names(const std::vector<const pfmc::RecordField*>& fs) {
  std::vector<std::string> n;
  for (const auto* f : fs) n.emplace_back(f->name);
  return n;
}

std::vector<std::string> event_names() {
  std::vector<std::string> n;
  for (const auto& e : pfmc::record_events()) n.emplace_back(e.name);
  return n;
}

}  // namespace

TEST(RecordFields, SchemaListsExactlyTheKeysARealRecordHasInOrder) {
  const pfmc::Campaign c = paper_campaign(4);
  const json rec = pfmc::simulate_record(c, 3, 1);  // run 3 of case strong
  // A record's keys are the table's stored fields (result and run), written in name order.
  std::vector<std::string> stored, result;
  for (const pfmc::RecordField& f : pfmc::record_fields()) {
    if (f.origin != pfmc::FieldOrigin::derived) stored.emplace_back(f.name);
    if (f.origin == pfmc::FieldOrigin::result) result.emplace_back(f.name);
  }
  std::sort(stored.begin(), stored.end());
  std::sort(result.begin(), result.end());
  EXPECT_EQ(keys(rec), stored);
  // The runs.jsonl line itself, in the order its bytes have.
  const std::string line = rec.dump();
  std::size_t at = 0;
  for (const std::string& k : stored) {
    const std::size_t p = line.find("\"" + k + "\":", at);
    ASSERT_NE(p, std::string::npos) << k << " missing or out of order in " << line.substr(0, 200);
    at = p;
  }

  // The exported schema is the table, field by field.
  const json schema = pfmc::record_schema();
  EXPECT_EQ(schema["kind"], "pfmc_schema");
  ASSERT_EQ(schema["record"].size(), pfmc::record_fields().size());
  std::size_t i = 0;
  for (const pfmc::RecordField& f : pfmc::record_fields()) {
    const json& s = schema["record"][i++];
    EXPECT_EQ(s["name"], std::string(f.name));
    EXPECT_EQ(s["unit"], std::string(f.unit)) << f.name;
    EXPECT_FALSE(s["meaning"].get<std::string>().empty()) << f.name;
    EXPECT_EQ(s.contains("derivation"), f.origin == pfmc::FieldOrigin::derived) << f.name;
    const std::string how = s["summarised"];
    const json* v = rec.contains(std::string(f.name)) ? &rec[std::string(f.name)] : nullptr;
    if (f.origin == pfmc::FieldOrigin::derived) {
      EXPECT_EQ(v, nullptr) << f.name << " is derived, so it is not stored";
      EXPECT_TRUE(rec.contains(s["derived_from"].get<std::string>())) << f.name;
      continue;
    }
    ASSERT_NE(v, nullptr) << f.name;
    // The value has the shape its summary says.
    if (how == "per_run") {
      EXPECT_TRUE(v->is_number() || v->is_null()) << f.name;
    }
    if (how == "per_parafoil") {
      EXPECT_EQ(v->size(), static_cast<std::size_t>(c.base.n_parafoils)) << f.name;
    }
    if (how == "event_count") {
      EXPECT_TRUE(v->is_number_integer()) << f.name;
    }
    if (how == "category") {
      const std::vector<std::string> values = s["values"];
      EXPECT_NE(std::find(values.begin(), values.end(), v->get<std::string>()), values.end()) << f.name;
    }
    // A unit in the name is the unit the table gives.
    const std::string n(f.name);
    const std::string want_unit = n.ends_with("_m") ? "m" : n.ends_with("_s") ? "s" : n.ends_with("_deg") ? "deg" : "";
    if (!want_unit.empty()) {
      EXPECT_EQ(f.unit, want_unit) << n;
    }
  }
  // record_json writes exactly the result fields.
  std::vector<std::string> written = keys(pfmc::record_json(pfmc::RunResult{}));
  EXPECT_EQ(written, result);
  ASSERT_EQ(schema["events"].size(), pfmc::record_events().size());
  for (std::size_t k = 0; k < schema["events"].size(); ++k) EXPECT_EQ(schema["events"][k]["name"], event_names()[k]);
}

TEST(RecordFields, DerivedMetricsAreComputedAsTheTableSays) {
  const pfmc::RecordField* mean = pfmc::find_record_field("landing_error_mean_m");
  const pfmc::RecordField* max = pfmc::find_record_field("landing_error_max_m");
  ASSERT_TRUE(mean && max);
  EXPECT_EQ(mean->derived_from, "landing_error_m");
  const json r = {{"landing_error_m", {3.0, nullptr, 6.0, 1.5}}};
  EXPECT_DOUBLE_EQ(pfmc::metric_value(*mean, r), 3.5);
  EXPECT_DOUBLE_EQ(pfmc::metric_value(*max, r), 6.0);
  const json none = {{"landing_error_m", {nullptr, nullptr}}};
  EXPECT_TRUE(std::isnan(pfmc::metric_value(*mean, none)));
  EXPECT_TRUE(std::isnan(pfmc::metric_value(*max, json::object())));
  // A stored metric reads the record; null is NaN.
  const pfmc::RecordField* sep = pfmc::find_record_field("min_separation_m");
  EXPECT_DOUBLE_EQ(pfmc::metric_value(*sep, json{{"min_separation_m", 12.5}}), 12.5);
  EXPECT_TRUE(std::isnan(pfmc::metric_value(*sep, json{{"min_separation_m", nullptr}})));
  EXPECT_EQ(pfmc::per_parafoil_key(*pfmc::find_record_field("landing_error_m"), 4), "landing_error_p4_m");
  // Events read the fields their derivation names.
  const pfmc::RecordEvent* success = pfmc::find_record_event("mission_success");
  ASSERT_TRUE(success);
  EXPECT_TRUE(success->occurred(json{{"status", "landed"}, {"collision_events", 0}}));
  EXPECT_FALSE(success->occurred(json{{"status", "landed"}, {"collision_events", 2}}));
  EXPECT_FALSE(success->occurred(json{{"status", "timeout"}, {"collision_events", 0}}));
  EXPECT_TRUE(pfmc::find_record_event("near_miss")->occurred(json{{"near_miss_events", 1}}));
}

TEST(RecordFields, ReportCompareAndSweepUseExactlyTheTablesMetricsAndEvents) {
  const fs::path d = scratch();
  const pfmc::Campaign c = paper_campaign(4);
  pfmc::RunnerOptions opt;
  opt.threads = 1;
  pfmc::run_campaign(c, (d / "c").string(), opt);

  // The report: a summary per per-run metric and per parafoil, a probability per event.
  const json rep = pfmc::build_report((d / "c").string(), pfmc::ExecutionInfo{});
  std::set<std::string> want_metrics;
  for (const auto* f : pfmc::summarised_metrics()) want_metrics.insert(std::string(f->name));
  for (int i = 0; i < c.base.n_parafoils; ++i)
    want_metrics.insert(pfmc::per_parafoil_key(*pfmc::find_record_field("landing_error_m"), static_cast<std::size_t>(i)));
  for (const std::string cs : {"mild", "strong"}) {
    const json& k = rep["cases"][cs];
    const std::vector<std::string> got = keys(k["metrics"]);
    EXPECT_EQ(std::set<std::string>(got.begin(), got.end()), want_metrics) << cs;
    const std::vector<std::string> ev = keys(k["probabilities"]);
    const std::vector<std::string> want_ev = event_names();
    EXPECT_EQ(std::set<std::string>(ev.begin(), ev.end()), std::set<std::string>(want_ev.begin(), want_ev.end())) << cs;
  }

  // Compare: every metric with a direction and every event, in table order, with the table's direction.
  const json cmp = pfmc::compare_settings(pfmc::load_settings((d / "c").string(), ""), pfmc::CompareOptions{});
  const json& one = cmp["comparisons"][0];
  const std::vector<std::string> directed = names(pfmc::directed_metrics());
  ASSERT_EQ(one["metrics"].size(), directed.size());
  for (std::size_t m = 0; m < directed.size(); ++m) {
    EXPECT_EQ(one["metrics"][m]["metric"], directed[m]);
    EXPECT_EQ(one["metrics"][m]["lower_is_better"].get<bool>(),
              pfmc::find_record_field(directed[m])->better == pfmc::Better::lower);
  }
  ASSERT_EQ(one["events"].size(), pfmc::record_events().size());
  for (std::size_t e = 0; e < one["events"].size(); ++e) {
    EXPECT_EQ(one["events"][e]["event"], event_names()[e]);
    EXPECT_EQ(one["events"][e]["occurrence_is_bad"].get<bool>(), pfmc::record_events()[e].occurrence_is_bad);
  }

  // The sweep accepts every event and every directed metric, with the table's
  // direction, and refuses a field that is not a ranked metric, listing the table's.
  json objective = json::array();
  for (const std::string& e : event_names()) objective.push_back(e);
  for (const std::string& m : directed) objective.push_back(m + ":p95");
  json sw = {{"kind", "sweep"}, {"campaign", paper_campaign_json(4)}, {"settings", {{{"name", "a"}, {"patch", json::object()}}}},
             {"objective", objective}};
  std::ofstream(d / "sweep.json") << sw.dump();
  const pfmc::Sweep loaded = pfmc::load_sweep((d / "sweep.json").string());
  ASSERT_EQ(loaded.objective.size(), objective.size());
  for (const pfmc::Objective& o : loaded.objective) {
    const pfmc::RecordEvent* e = pfmc::find_record_event(o.name);
    const bool higher = e ? !e->occurrence_is_bad : pfmc::find_record_field(o.name)->better == pfmc::Better::higher;
    EXPECT_EQ(o.higher_is_better, higher) << o.name;
  }
  for (const char* bad : {"formed_time_s:mean", "steps:p50", "landing_error_m:p95", "flight_time_s"}) {
    sw["objective"] = {bad};
    std::ofstream(d / "bad.json") << sw.dump();
    try {
      pfmc::load_sweep((d / "bad.json").string());
      ADD_FAILURE() << bad << " accepted";
    } catch (const pfmc::ConfigError& err) {
      const std::string msg = err.what();
      EXPECT_NE(msg.find("/objective/0"), std::string::npos) << msg;
      for (const std::string& m : directed) EXPECT_NE(msg.find(m), std::string::npos) << m << " not offered: " << msg;
      for (const std::string& ev : event_names()) EXPECT_NE(msg.find(ev), std::string::npos) << ev << " not offered: " << msg;
    }
  }
}

// The recipe in docs/extending.md has a field described in the docs: a stored
// field in model.md §10 or report-schema.md §2, a summarised metric and an
// event in report-schema.md §1.
TEST(RecordFields, TheDocsDescribeEveryFieldAndEvent) {
  const std::string model = slurp(fs::path(PFMC_SOURCE_DIR) / "docs/model.md");
  const std::string schema = slurp(fs::path(PFMC_SOURCE_DIR) / "docs/report-schema.md");
  for (const pfmc::RecordField& f : pfmc::record_fields()) {
    const std::string quoted = "`" + std::string(f.name) + "`";
    if (f.origin != pfmc::FieldOrigin::derived) {
      EXPECT_TRUE(model.find(quoted) != std::string::npos || schema.find(quoted) != std::string::npos) << f.name;
    }
    if (f.summarised == pfmc::Summarised::per_run) {
      EXPECT_NE(schema.find("| " + quoted + " |"), std::string::npos) << f.name;
    }
  }
  for (const std::string& e : event_names()) EXPECT_NE(schema.find("| `" + e + "` |"), std::string::npos) << e;
  const std::string ext = slurp(fs::path(PFMC_SOURCE_DIR) / "docs/extending.md");
  EXPECT_NE(ext.find("\n## How to add a metric\n"), std::string::npos);
}
