// The bad-input suite: every class of bad input a user can give the real
// binary (scenario, campaign and sweep files, JSON that is not JSON, command
// line numbers and verbs, damaged runs files) ends with exit 2 and a message
// that names the file and the JSON pointer (or the option) concerned, and
// what was already written stays as it was.
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using pfmc_test::Result;
using pfmc_test::scratch;
using pfmc_test::slurp;

namespace {

const fs::path kConfigs = fs::path(PFMC_SOURCE_DIR) / "configs";

json load(const std::string& name) { return json::parse(slurp(kConfigs / name)); }

fs::path write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

/// The paper campaign with its scenario given by absolute path, 20 runs.
json campaign() {
  json c = load("campaign_paper.json");
  c["scenario"] = (kConfigs / "paper.json").string();
  c["runs"] = 20;
  return c;
}

json sweep() {
  json s = load("sweep_gains.json");
  s["campaign"] = (kConfigs / "campaign_paper.json").string();
  s["runs"] = 20;
  return s;
}

/// One bad input: what it is, the arguments after `pfmc` (written into the
/// case's own folder), the exit code, and what the message must contain.
struct Bad {
  std::string what;
  std::string args;
  std::vector<std::string> must;
  int code = 2;
};

using Maker = std::function<Bad(const fs::path& dir)>;

Maker scenario_edit(std::string what, std::function<void(json&)> edit, std::string pointer, std::string verb = "validate") {
  return [=](const fs::path& d) {
    json j = load("paper.json");
    edit(j);
    const fs::path f = write(d / "scenario.json", j.dump(2));
    const std::string args = verb == "simulate" ? "simulate " + f.string() + " --out " + (d / "sim").string() : verb + " " + f.string();
    return Bad{what, args, {f.string() + ": " + pointer, "expected"}};
  };
}

Maker campaign_edit(std::string what, std::function<void(json&)> edit, std::string pointer, std::string verb = "validate") {
  return [=](const fs::path& d) {
    json j = campaign();
    edit(j);
    const fs::path f = write(d / "campaign.json", j.dump(2));
    const std::string args =
        verb == "campaign" ? "campaign " + f.string() + " --no-figures --out " + (d / "out").string() : verb + " " + f.string();
    return Bad{what, args, {f.string(), pointer, "expected"}};
  };
}

Maker sweep_edit(std::string what, std::function<void(json&)> edit, std::string pointer, std::string verb = "validate") {
  return [=](const fs::path& d) {
    json j = sweep();
    edit(j);
    const fs::path f = write(d / "sweep.json", j.dump(2));
    const std::string args = verb == "sweep" ? "sweep " + f.string() + " --no-figures --out " + (d / "out").string() : verb + " " + f.string();
    return Bad{what, args, {f.string(), pointer, "expected"}};
  };
}

Maker raw_text(std::string what, std::string text, std::string must) {
  return [=](const fs::path& d) {
    const fs::path f = write(d / "raw.json", text);
    return Bad{what, "validate " + f.string(), {f.string(), must}};
  };
}

Maker command(std::string what, std::function<std::string(const fs::path&)> args, std::vector<std::string> must) {
  return [=](const fs::path& d) { return Bad{what, args(d), must}; };
}

const std::string kPaper = (kConfigs / "paper.json").string();
const std::string kCampaign = (kConfigs / "campaign_paper.json").string();

/// Runs `pfmc ARGS` and checks the exit code and message of one case.
void expect_bad(const Bad& b, const fs::path& d) {
  const Result r = pfmc_test::run_pfmc(b.args, d);
  EXPECT_EQ(r.code, b.code) << b.what << "\n  pfmc " << b.args << "\n" << r.err;
  for (const std::string& m : b.must)
    EXPECT_NE(r.err.find(m), std::string::npos) << b.what << ": the message does not say \"" << m << "\":\n" << r.err;
  EXPECT_EQ(r.err.find("terminate called"), std::string::npos) << b.what;
  EXPECT_EQ(r.err.find("[json.exception"), r.err.find("a syntax error") == std::string::npos ? std::string::npos : r.err.find("[json.exception"))
      << b.what << ": a raw library message outside a syntax error:\n" << r.err;
}

std::vector<Maker> file_cases() {
  std::vector<Maker> m;
  // Scenario files (validate, and simulate where the verb matters).
  m.push_back(scenario_edit("an unknown top-level key", [](json& j) { j["dt"] = 0.1; }, "/dt"));
  m.push_back(scenario_edit("a zero step", [](json& j) { j["dt_s"] = 0.0; }, "/dt_s"));
  m.push_back(scenario_edit("a step given as text", [](json& j) { j["dt_s"] = "fast"; }, "/dt_s"));
  m.push_back(scenario_edit("a step of a nanosecond: 10^12 steps", [](json& j) { j["dt_s"] = 1e-9; }, "/time_limit_s"));
  m.push_back(scenario_edit("a time limit of 10^12 s", [](json& j) { j["time_limit_s"] = 1e12; }, "/time_limit_s"));
  m.push_back(scenario_edit("a negative time limit", [](json& j) { j["time_limit_s"] = -5.0; }, "/time_limit_s"));
  m.push_back(scenario_edit("a response time below the step", [](json& j) { j["vehicle"]["response_time_s"] = 1e-300; },
                            "/vehicle/response_time_s"));
  m.push_back(scenario_edit("one parafoil's response time below the step",
                            [](json& j) { j["parafoils"][2]["vehicle"] = {{"response_time_s", 0.01}}; },
                            "/parafoils/2/vehicle/response_time_s"));
  m.push_back(scenario_edit("a trim airspeed above the maximum", [](json& j) { j["vehicle"]["trim_airspeed_mps"] = 20.0; },
                            "/vehicle/trim_airspeed_mps"));
  m.push_back(scenario_edit("a negative peak height", [](json& j) { j["terrain"]["peaks"][1]["height_m"] = -5.0; },
                            "/terrain/peaks/1/height_m"));
  m.push_back(scenario_edit("a peak without a height", [](json& j) { j["terrain"]["peaks"][0].erase("height_m"); },
                            "/terrain/peaks/0"));
  m.push_back(scenario_edit("an edge to a parafoil that does not exist", [](json& j) { j["formation"]["edges"][0]["to"] = 9; },
                            "/formation/edges/0/to"));
  m.push_back(scenario_edit("offsets for five of six parafoils", [](json& j) { j["formation"]["offsets_m"].erase(5); },
                            "/formation/offsets_m"));
  m.push_back(scenario_edit("a release under the terrain", [](json& j) { j["parafoils"][0]["release_m"] = {1150.0, 850.0, 300.0}; },
                            "/parafoils/0/release_m/2"));
  m.push_back(scenario_edit("a release of two coordinates", [](json& j) { j["parafoils"][1]["release_m"] = {0.0, 0.0}; },
                            "/parafoils/1/release_m"));
  m.push_back(scenario_edit("no parafoils", [](json& j) { j["parafoils"] = json::array(); }, "/parafoils"));
  m.push_back(scenario_edit("parafoils given as an object", [](json& j) { j["parafoils"] = json::object(); }, "/parafoils"));
  m.push_back(scenario_edit("an unknown avoidance mode", [](json& j) { j["svv"]["mode"] = "potential"; }, "/svv/mode"));
  m.push_back(scenario_edit("an unknown wind estimate", [](json& j) { j["wind"]["estimate"] = "oracle"; }, "/wind/estimate"));
  m.push_back(scenario_edit("an unknown gust level", [](json& j) { j["wind"]["gusts"]["level"] = "hurricane"; }, "/wind/gusts/level"));
  m.push_back(scenario_edit("a gust field of no modes", [](json& j) { j["wind"]["gusts"] = {{"model", "dryden"}, {"modes", 0}}; },
                            "/wind/gusts/modes"));
  m.push_back(scenario_edit("a negative sensor noise", [](json& j) { j["wind"]["sensors"] = {{"airspeed_sd_mps", -0.3}}; },
                            "/wind/sensors/airspeed_sd_mps"));
  m.push_back(scenario_edit("a near-miss distance below the collision distance", [](json& j) { j["near_miss_distance_m"] = 4.0; },
                            "/near_miss_distance_m"));
  m.push_back(scenario_edit("a target of two coordinates", [](json& j) { j["target_m"] = {0.0, 0.0}; }, "/target_m"));
  m.push_back(scenario_edit("a kind that is not a scenario's", [](json& j) { j["kind"] = "banana"; }, "/kind"));
  m.push_back(scenario_edit("a bad scenario given to simulate", [](json& j) { j["dt_s"] = -1.0; }, "/dt_s", "simulate"));
  m.push_back(scenario_edit("a nanosecond step given to simulate", [](json& j) { j["dt_s"] = 1e-9; }, "/time_limit_s", "simulate"));

  // Campaign files.
  m.push_back(campaign_edit("a campaign without runs", [](json& j) { j.erase("runs"); }, "/runs"));
  m.push_back(campaign_edit("zero runs", [](json& j) { j["runs"] = 0; }, "/runs"));
  m.push_back(campaign_edit("more runs than the file limit", [](json& j) { j["runs"] = 100000000; }, "/runs"));
  m.push_back(campaign_edit("fractional runs", [](json& j) { j["runs"] = 12.5; }, "/runs"));
  m.push_back(campaign_edit("a negative seed", [](json& j) { j["seed"] = -1; }, "/seed"));
  m.push_back(campaign_edit("a seed given as text", [](json& j) { j["seed"] = "42"; }, "/seed"));
  m.push_back(campaign_edit("no seed", [](json& j) { j.erase("seed"); }, "/seed"));
  m.push_back(campaign_edit("a failure budget above one", [](json& j) { j["max_failure_rate"] = 1.5; }, "/max_failure_rate"));
  m.push_back(campaign_edit("an unknown top-level key", [](json& j) { j["run"] = 5; }, "/run"));
  m.push_back(campaign_edit("no cases", [](json& j) { j["cases"] = json::array(); }, "/cases"));
  m.push_back(campaign_edit("a case patch that breaks the scenario", [](json& j) { j["cases"][1]["patch"] = {{"dt_s", -1.0}}; },
                            "/cases/1/patch"));
  m.push_back(campaign_edit("a case patch that is not an object", [](json& j) { j["cases"][0]["patch"] = 3; }, "/cases/0/patch"));
  m.push_back(campaign_edit("an unknown dispersion", [](json& j) { j["dispersions"]["gravity"] = 1; }, "/dispersions/gravity"));
  m.push_back(campaign_edit("an unknown distribution", [](json& j) { j["dispersions"]["mean_wind"]["speed_mps"]["dist"] = "cauchy"; },
                            "/dispersions/mean_wind/speed_mps/dist"));
  m.push_back(campaign_edit("a uniform with max below min",
                            [](json& j) { j["dispersions"]["mean_wind"]["toward_deg"] = {{"dist", "uniform"}, {"min", 10}, {"max", 5}}; },
                            "/dispersions/mean_wind/toward_deg/max"));
  m.push_back(campaign_edit("a release deviation of 10^300 m",
                            [](json& j) { j["dispersions"]["release"]["position_m"]["std"] = 1e300; },
                            "/dispersions/release/position_m/std"));
  m.push_back(campaign_edit("a release altitude offset of 10 km",
                            [](json& j) { j["dispersions"]["release"]["altitude_m"] = {{"dist", "fixed"}, {"value", 1e4}}; },
                            "/dispersions/release/altitude_m/value"));
  m.push_back(campaign_edit("a peak offset choice 100 km away",
                            [](json& j) { j["dispersions"]["terrain"]["peak_position_m"] = {{"dist", "choice"}, {"values", {0, 1e5}}}; },
                            "/dispersions/terrain/peak_position_m/values/1"));
  m.push_back(campaign_edit("a choice whose weights are all zero",
                            [](json& j) {
                              j["dispersions"]["mean_wind"]["speed_mps"] = {{"dist", "choice"}, {"values", {1, 2}}, {"weights", {0, 0}}};
                            },
                            "/dispersions/mean_wind/speed_mps/weights"));
  m.push_back(campaign_edit("a negative standard deviation",
                            [](json& j) { j["dispersions"]["release"]["heading_deg"]["std"] = -10.0; },
                            "/dispersions/release/heading_deg/std"));
  m.push_back(campaign_edit("a plain normal on a bounded quantity",
                            [](json& j) { j["dispersions"]["vehicle"]["airspeed_scale"] = {{"dist", "normal"}, {"mean", 1}, {"std", 0.1}}; },
                            "/dispersions/vehicle/airspeed_scale/dist"));
  m.push_back(campaign_edit("an unknown primary endpoint", [](json& j) { j["primary_endpoints"] = {"happiness"}; },
                            "/primary_endpoints/0"));
  m.push_back(campaign_edit("a stop rule without its half-width", [](json& j) { j["stop_when"] = {{"statistic", "collision"}}; },
                            "/stop_when/half_width"));
  m.push_back(campaign_edit("a stop rule on a case that does not exist",
                            [](json& j) { j["stop_when"] = {{"statistic", "collision"}, {"half_width", 0.01}, {"cases", {"calm"}}}; },
                            "/stop_when/cases/0"));
  m.push_back(campaign_edit("a scenario path that does not exist", [](json& j) { j["scenario"] = "/nonexistent/paper.json"; },
                            "/nonexistent/paper.json"));
  m.push_back(campaign_edit("a bad campaign given to campaign", [](json& j) { j["runs"] = -3; }, "/runs", "campaign"));

  // Sweep files.
  m.push_back(sweep_edit("a grid key that is not a pointer", [](json& j) { j["grid"] = {{"formation/rho0", {0.01}}}; },
                         "/grid/formation/rho0"));
  m.push_back(sweep_edit("a grid key with a ~2 escape", [](json& j) { j["grid"] = {{"/formation/rho~20", {0.01}}}; }, "/grid/"));
  m.push_back(sweep_edit("a grid axis without values", [](json& j) { j["grid"]["/formation/rho0"] = json::array(); },
                         "/grid//formation/rho0"));
  m.push_back(sweep_edit("a grid and a settings list", [](json& j) { j["settings"] = json::array({{{"name", "a"}}}); }, "/grid"));
  m.push_back(sweep_edit("an unknown objective", [](json& j) { j["objective"] = {"happiness"}; }, "/objective/0"));
  m.push_back(sweep_edit("an objective statistic that does not exist", [](json& j) { j["objective"] = {"landing_error_max_m:p42"}; },
                         "/objective/0"));
  m.push_back(sweep_edit("a case the campaign does not have", [](json& j) { j["case"] = "calm"; }, "/case"));
  m.push_back(sweep_edit("a grid value that breaks the scenario", [](json& j) { j["grid"] = {{"/dt_s", {0.1, -1.0}}}; }, "/dt_s"));
  m.push_back(sweep_edit("an unknown top-level key", [](json& j) { j["grids"] = 1; }, "/grids"));
  m.push_back(sweep_edit("a grid of 306 settings without --force",
                         [](json& j) {
                           json a = json::array(), b = json::array();
                           for (int k = 0; k < 17; ++k) a.push_back(0.01 + 0.001 * k);
                           for (int k = 0; k < 18; ++k) b.push_back(0.25 + 0.05 * k);
                           j["grid"] = {{"/formation/rho0", a}, {"/formation/k_v_s", b}};
                         },
                         "--force", "sweep"));

  // Text that is not a configuration.
  m.push_back(raw_text("an empty file", "", "valid JSON"));
  m.push_back(raw_text("a syntax error", "{\"dt_s\": 0.1,,}", "valid JSON"));
  m.push_back(raw_text("trailing garbage", "{\"dt_s\": 0.1} x", "valid JSON"));
  m.push_back(raw_text("a number beyond a double", "{\"dt_s\": 1e400}", "valid JSON"));
  m.push_back(raw_text("100,000 nested arrays", std::string(100000, '['), "nested at most 64 levels"));
  m.push_back(raw_text("100,000 nested objects", [] {
    std::string s;
    for (int k = 0; k < 100000; ++k) s += "{\"a\":";
    return s;
  }(), "nested at most 64 levels"));
  m.push_back(raw_text("an array instead of an object", "[1, 2, 3]", "an object"));
  m.push_back(raw_text("a string instead of an object", "\"paper\"", "an object"));
  return m;
}

std::vector<Maker> command_cases() {
  std::vector<Maker> m;
  m.push_back(command("--runs -5", [](const fs::path& d) { return "campaign " + kCampaign + " --runs -5 --out " + (d / "o").string(); },
                      {"--runs", "\"-5\""}));
  m.push_back(command("--runs -1", [](const fs::path& d) { return "campaign " + kCampaign + " --runs -1 --out " + (d / "o").string(); },
                      {"--runs", "\"-1\""}));
  m.push_back(command("--runs 0", [](const fs::path& d) { return "campaign " + kCampaign + " --runs 0 --out " + (d / "o").string(); },
                      {"--runs", "[1, 10000000]"}));
  m.push_back(command("--runs 10^9",
                      [](const fs::path& d) { return "campaign " + kCampaign + " --runs 1000000000 --out " + (d / "o").string(); },
                      {"--runs", "1000000000"}));
  m.push_back(command("--runs 1e3", [](const fs::path& d) { return "campaign " + kCampaign + " --runs 1e3 --out " + (d / "o").string(); },
                      {"--runs", "\"1e3\""}));
  m.push_back(command("--runs twelve",
                      [](const fs::path& d) { return "campaign " + kCampaign + " --runs twelve --out " + (d / "o").string(); },
                      {"--runs", "twelve"}));
  m.push_back(command("--threads -1", [](const fs::path& d) { return "campaign " + kCampaign + " --threads -1 --out " + (d / "o").string(); },
                      {"--threads"}));
  for (const char* t : {"0", "-1", "1e7", "soon", "nan"})
    m.push_back(command(std::string("--run-timeout-s ") + t,
                        [t](const fs::path& d) { return "campaign " + kCampaign + " --run-timeout-s " + t + " --out " + (d / "o").string(); },
                        {"--run-timeout-s", std::string("\"") + t + "\""}));
  for (const char* t : {"4/4", "1", "a/b", "0/0", "-1/4", "1/-4", "0/41"})
    m.push_back(command(std::string("--shard ") + t,
                        [t](const fs::path& d) { return "campaign " + kCampaign + " --runs 40 --shard " + t + " --out " + (d / "o").string(); },
                        {"--shard"}));
  m.push_back(command("--shard without --out", [](const fs::path&) { return "campaign " + kCampaign + " --shard 0/4"; },
                      {"--shard: expected --out too"}));
  m.push_back(command("--shard with --dry-run",
                      [](const fs::path& d) { return "campaign " + kCampaign + " --shard 0/4 --dry-run --out " + (d / "o").string(); },
                      {"--shard: a dry run"}));
  m.push_back(command("sweep --shard with --confirm",
                      [](const fs::path& d) {
                        return "sweep " + (kConfigs / "sweep_gains.json").string() + " --shard 0/2 --confirm 10 --out " + (d / "o").string();
                      },
                      {"--shard: --confirm runs after the merge"}));
  m.push_back(command("merge without --out", [](const fs::path& d) { return "merge " + (d / "a").string(); }, {"--out"}));
  m.push_back(command("merge of a folder that is not a shard",
                      [](const fs::path& d) {
                        fs::create_directories(d / "empty");
                        return "merge " + (d / "empty").string() + " --out " + (d / "m").string();
                      },
                      {"empty/runs.jsonl: cannot be read"}));
  m.push_back(command("sweep --run-timeout-s 0",
                      [](const fs::path& d) { return "sweep " + (kConfigs / "sweep_gains.json").string() + " --run-timeout-s 0 --out " + (d / "o").string(); },
                      {"--run-timeout-s", "\"0\""}));
  m.push_back(command("simulate --seed -1", [](const fs::path& d) { return "simulate " + kPaper + " --seed -1 --out " + (d / "s").string(); },
                      {"--seed", "\"-1\""}));
  m.push_back(command("simulate --seed 2^64",
                      [](const fs::path& d) { return "simulate " + kPaper + " --seed 18446744073709551616 --out " + (d / "s").string(); },
                      {"--seed", "18446744073709551616"}));
  m.push_back(command("simulate --gusts hurricane",
                      [](const fs::path& d) { return "simulate " + kPaper + " --gusts hurricane --out " + (d / "s").string(); },
                      {"--gusts", "hurricane"}));
  m.push_back(command("sweep --confirm -1",
                      [](const fs::path& d) { return "sweep " + (kConfigs / "sweep_gains.json").string() + " --confirm -1 --out " + (d / "o").string(); },
                      {"--confirm", "\"-1\""}));
  m.push_back(command("replay of a folder that is not a campaign's",
                      [](const fs::path& d) {
                        fs::create_directories(d / "empty");
                        return "replay " + (d / "empty").string() + " --run 0";
                      },
                      {"campaign.json", "not found"}));
  m.push_back(command("an unknown verb", [](const fs::path&) { return std::string("simulat ") + kPaper; },
                      {"unknown command 'simulat'", "did you mean 'simulate'?"}));
  m.push_back(command("another unknown verb", [](const fs::path&) { return std::string("campain ") + kCampaign; },
                      {"unknown command 'campain'", "did you mean 'campaign'?"}));
  m.push_back(command("a verb with no near match", [](const fs::path&) { return std::string("frobnicate"); },
                      {"unknown command 'frobnicate'", "commands:"}));
  m.push_back(command("a scenario given to campaign", [](const fs::path& d) { return "campaign " + kPaper + " --out " + (d / "o").string(); },
                      {kPaper + ": /kind: expected a campaign file", "`pfmc simulate` takes it"}));
  m.push_back(command("a campaign given to simulate", [](const fs::path& d) { return "simulate " + kCampaign + " --out " + (d / "s").string(); },
                      {kCampaign + ": /kind: expected a scenario file", "`pfmc campaign` takes it"}));
  m.push_back(command("a campaign given to sweep", [](const fs::path& d) { return "sweep " + kCampaign + " --out " + (d / "o").string(); },
                      {kCampaign + ": /kind: expected a sweep file", "`pfmc campaign` takes it"}));
  m.push_back(command("a sweep given to campaign",
                      [](const fs::path& d) { return "campaign " + (kConfigs / "sweep_gains.json").string() + " --out " + (d / "o").string(); },
                      {"/kind: expected a campaign file", "`pfmc sweep` takes it"}));
  m.push_back(command("--out naming a file (campaign)",
                      [](const fs::path& d) {
                        write(d / "afile", "x");
                        return "campaign " + kCampaign + " --runs 2 --no-figures --out " + (d / "afile").string();
                      },
                      {"afile", "expected an output folder"}));
  m.push_back(command("--out naming a file (simulate)",
                      [](const fs::path& d) {
                        write(d / "afile", "x");
                        return "simulate " + kPaper + " --out " + (d / "afile").string();
                      },
                      {"afile", "expected an output folder"}));
  m.push_back(command("report of a folder that does not exist", [](const fs::path& d) { return "report " + (d / "nope").string(); },
                      {"nope", "expected an output folder"}));
  m.push_back(command("report of an empty folder",
                      [](const fs::path& d) {
                        fs::create_directories(d / "empty");
                        return "report " + (d / "empty").string();
                      },
                      {"empty", "runs.jsonl, trajectory.csv or comparison.json"}));
  m.push_back(command("compare --alpha 2",
                      [](const fs::path& d) { return "compare " + (d / "a").string() + " --alpha 2 --out " + (d / "c").string(); },
                      {"--alpha"}));
  m.push_back(command("compare of a folder without runs", [](const fs::path& d) {
                        fs::create_directories(d / "a");
                        return "compare " + (d / "a").string() + " " + (d / "a").string() + " --out " + (d / "c").string();
                      },
                      {(fs::path("a") / "runs.jsonl").string()}));
  m.push_back(command("validate of a directory", [](const fs::path& d) { return "validate " + d.string(); },
                      {"a readable JSON file"}));
  m.push_back(command("validate of a file that does not exist", [](const fs::path& d) { return "validate " + (d / "nope.json").string(); },
                      {"nope.json", "a readable JSON file"}));
  return m;
}

/// A small real campaign folder to damage: 6 runs of the paper campaign's two cases.
const fs::path& campaign_folder() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("pfmc_" + std::to_string(::getpid()) + "_bad_input_campaign");
    fs::remove_all(d);
    fs::create_directories(d);
    const Result r = pfmc_test::run_pfmc("campaign " + kCampaign + " --runs 6 --threads 2 --no-figures --out " + (d / "c").string(), d);
    EXPECT_EQ(r.code, 0) << r.err;
    return d / "c";
  }();
  return dir;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::string join(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

/// A copy of the campaign folder with its runs.jsonl lines edited; `verb`
/// runs on it. Line 0 is the header, line k the record k - 1.
Maker damaged(std::string what, std::function<void(std::vector<std::string>&)> edit, std::vector<std::string> must,
              std::string verb = "report") {
  return [=](const fs::path& d) {
    const fs::path c = d / "c";
    fs::copy(campaign_folder(), c, fs::copy_options::recursive);
    std::vector<std::string> lines = lines_of(slurp(c / "runs.jsonl"));
    edit(lines);
    write(c / "runs.jsonl", join(lines));
    std::string args = verb + " " + c.string();
    if (verb == "report") args += " --no-figures";
    if (verb == "compare") args += " --no-figures --out " + (d / "cmp").string();
    if (verb == "export") args += " --out " + (d / "tables").string();
    if (verb == "resume") args = "campaign " + kCampaign + " --runs 6 --no-figures --resume --out " + c.string();
    std::vector<std::string> m = must;
    m.push_back((c / "runs.jsonl").string());
    return Bad{what, args, m};
  };
}

json header_of(const std::vector<std::string>& lines) { return json::parse(lines[0]); }

void edit_header(std::vector<std::string>& lines, const std::function<void(json&)>& f) {
  json h = header_of(lines);
  f(h);
  lines[0] = h.dump();
}

void edit_record(std::vector<std::string>& lines, std::size_t k, const std::function<void(json&)>& f) {
  json r = json::parse(lines[k]);
  f(r);
  lines[k] = r.dump();
}

std::vector<Maker> runs_file_cases() {
  std::vector<Maker> m;
  m.push_back(damaged("a duplicated record", [](auto& l) { l.insert(l.begin() + 4, l[3]); }, {"runs.jsonl:5", "/run", "duplicate"}));
  m.push_back(damaged("a missing record", [](auto& l) { l.erase(l.begin() + 3); }, {"runs.jsonl:4", "/run", "gap"}));
  m.push_back(damaged("records swapped", [](auto& l) { std::swap(l[1], l[2]); }, {"runs.jsonl:2", "/run"}));
  m.push_back(damaged("the header without its seed", [](auto& l) { edit_header(l, [](json& h) { h.erase("seed"); }); },
                      {"runs.jsonl:1", "/seed", "got nothing"}));
  m.push_back(damaged("the header's config hash a number", [](auto& l) { edit_header(l, [](json& h) { h["config_hash"] = 5; }); },
                      {"runs.jsonl:1", "/config_hash", "a string"}));
  m.push_back(damaged("the header's cases a string", [](auto& l) { edit_header(l, [](json& h) { h["cases"] = "mild"; }); },
                      {"runs.jsonl:1", "/cases"}));
  m.push_back(damaged("the header listing one case of two", [](auto& l) { edit_header(l, [](json& h) { h["cases"] = {"mild"}; }); },
                      {"runs.jsonl:3", "/run"}));
  m.push_back(damaged("a record of a case the header does not list",
                      [](auto& l) { edit_record(l, 2, [](json& r) { r["case"] = "calm"; }); }, {"runs.jsonl:3", "/case", "calm"}));
  m.push_back(damaged("a header that is not one", [](auto& l) { l[0] = l[1]; }, {"runs.jsonl:1", "/kind"}));
  m.push_back(damaged("a record without its status", [](auto& l) { edit_record(l, 3, [](json& r) { r.erase("status"); }); },
                      {"runs.jsonl:4", "/status", "got nothing"}));
  m.push_back(damaged("a metric given as text", [](auto& l) { edit_record(l, 2, [](json& r) { r["min_separation_m"] = "far"; }); },
                      {"runs.jsonl:3", "/min_separation_m", "a number or null"}));
  m.push_back(damaged("landing errors not an array", [](auto& l) { edit_record(l, 1, [](json& r) { r["landing_error_m"] = 3.0; }); },
                      {"runs.jsonl:2", "/landing_error_m"}));
  m.push_back(damaged("a record without its inputs", [](auto& l) { edit_record(l, 5, [](json& r) { r.erase("inputs"); }); },
                      {"runs.jsonl:6", "/inputs"}));
  m.push_back(damaged("a line in the middle that is not JSON", [](auto& l) { l[4] = l[4].substr(0, 100); }, {"runs.jsonl:5", "not JSON"}));
  m.push_back(damaged("an empty runs file", [](auto& l) { l.clear(); }, {"empty"}));
  m.push_back(damaged("compare on a duplicated record", [](auto& l) { l.insert(l.begin() + 4, l[3]); }, {"runs.jsonl:5", "/run"},
                      "compare"));
  m.push_back(damaged("export on a header without its cases", [](auto& l) { edit_header(l, [](json& h) { h.erase("cases"); }); },
                      {"runs.jsonl:1", "/cases"}, "export"));
  m.push_back(damaged("resume on a header whose seed was edited", [](auto& l) { edit_header(l, [](json& h) { h["seed"] = 7; }); },
                      {"/seed", "refusing to resume"}, "resume"));
  m.push_back(damaged("resume on a header whose cases were edited",
                      [](auto& l) {
                        edit_header(l, [](json& h) { h["cases"] = {"strong", "mild"}; });
                        l.resize(1);  // no records, so the order check cannot speak first
                      },
                      {"/cases", "refusing to resume"}, "resume"));
  m.push_back(damaged("resume on a duplicated record", [](auto& l) { l.insert(l.begin() + 4, l[3]); }, {"runs.jsonl:5", "/run"},
                      "resume"));
  return m;
}

/// With PFMC_FUZZ_CORPUS set, every JSON file a case wrote is copied there:
/// the seed corpus of the fuzzer (scripts/fuzz.sh) starts from the bad inputs.
void add_to_corpus(const fs::path& case_dir, const std::string& name) {
  const char* corpus = std::getenv("PFMC_FUZZ_CORPUS");
  if (!corpus || !*corpus) return;
  fs::create_directories(corpus);
  for (const auto& e : fs::recursive_directory_iterator(case_dir))
    if (e.is_regular_file() && (e.path().extension() == ".json" || e.path().filename() == "runs.jsonl"))
      fs::copy_file(e.path(), fs::path(corpus) / (name + "_" + e.path().filename().string()), fs::copy_options::overwrite_existing);
}

void run_all(const std::vector<Maker>& makers, const std::string& tag, std::size_t& count) {
  const fs::path root = scratch();
  for (std::size_t k = 0; k < makers.size(); ++k) {
    const fs::path d = root / (tag + std::to_string(k));
    fs::create_directories(d);
    // What was there before (an output folder with a file in it) is there after, and no temporary is left.
    write(d / "out" / "keep.txt", "written before\n");
    const Bad b = makers[k](d);
    expect_bad(b, d);
    EXPECT_EQ(slurp(d / "out" / "keep.txt"), "written before\n") << b.what;
    for (const auto& e : fs::recursive_directory_iterator(d)) EXPECT_NE(e.path().extension(), ".pfmc-tmp") << b.what << ": " << e.path();
    add_to_corpus(d, tag + std::to_string(k));
    ++count;
  }
}

}  // namespace

TEST(BadInput, EveryFileCaseExitsTwoNamingFileAndPointer) {
  std::size_t n = 0;
  run_all(file_cases(), "f", n);
  EXPECT_GE(n, 60u);
}

TEST(BadInput, EveryCommandLineCaseExitsTwoNamingTheOption) {
  std::size_t n = 0;
  run_all(command_cases(), "c", n);
  EXPECT_GE(n, 25u);
}

TEST(BadInput, EveryDamagedRunsFileExitsTwoNamingFileLineAndKey) {
  std::size_t n = 0;
  run_all(runs_file_cases(), "r", n);
  EXPECT_GE(n, 20u);
}

TEST(BadInput, TheSuiteHasAtLeastEightyCases) {
  std::cout << "[ cases ] files " << file_cases().size() << ", command line " << command_cases().size() << ", runs files "
            << runs_file_cases().size() << "\n";
  EXPECT_GE(file_cases().size() + command_cases().size() + runs_file_cases().size(), 80u);
}

TEST(BadInput, AFailedReportClobbersNothing) {
  // A report that refuses a damaged runs file leaves the folder's report as it was.
  const fs::path d = scratch();
  fs::copy(campaign_folder(), d / "c", fs::copy_options::recursive);
  const std::string before = slurp(d / "c" / "report.json"), md = slurp(d / "c" / "report.md");
  ASSERT_FALSE(before.empty());
  std::vector<std::string> lines = lines_of(slurp(d / "c" / "runs.jsonl"));
  lines.insert(lines.begin() + 2, lines[1]);
  write(d / "c" / "runs.jsonl", join(lines));
  const Result r = pfmc_test::run_pfmc("report " + (d / "c").string() + " --no-figures", d);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(slurp(d / "c" / "report.json"), before);
  EXPECT_EQ(slurp(d / "c" / "report.md"), md);
  for (const auto& e : fs::directory_iterator(d / "c")) EXPECT_NE(e.path().extension(), ".pfmc-tmp") << e.path();
}

TEST(BadInput, ATornLastLineIsToleratedAndSaid) {
  // A running or killed campaign's last line is incomplete: report counts the
  // complete records, says so, and exits 0, as compare and --resume do.
  const fs::path d = scratch();
  fs::copy(campaign_folder(), d / "c", fs::copy_options::recursive);
  const std::string full = slurp(d / "c" / "runs.jsonl");
  const std::size_t last = full.rfind('\n', full.size() - 2);
  write(d / "c" / "runs.jsonl", full.substr(0, last + 1 + 200));
  const Result r = pfmc_test::run_pfmc("report " + (d / "c").string() + " --no-figures", d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("incomplete line"), std::string::npos) << r.err;
  const json rep = json::parse(slurp(d / "c" / "report.json"));
  EXPECT_TRUE(rep.value("torn_last_line", false));
  EXPECT_EQ(rep["cases"]["mild"]["runs"], 6);
  EXPECT_EQ(rep["cases"]["strong"]["runs"], 5);
  const Result cmp = pfmc_test::run_pfmc("compare " + (d / "c").string() + " --no-figures --out " + (d / "cmp").string(), d);
  EXPECT_EQ(cmp.code, 0) << cmp.err;
}
