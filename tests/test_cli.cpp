// End-to-end tests of the built `pfmc` binary: validate and simulate,
// including bad input (exit 2, a message naming the file and JSON pointer,
// and nothing already written clobbered).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <map>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/lanes.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using pfmc_test::Result;
using pfmc_test::scratch;
using pfmc_test::slurp;

Result run(const std::string& args, const fs::path& dir) { return pfmc_test::run_pfmc(args, dir); }

json paper_json() { return json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/paper.json")); }

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

const std::string kPaper = std::string(PFMC_SOURCE_DIR) + "/configs/paper.json";

}  // namespace

TEST(CliValidate, PaperScenarioIsValid) {
  const fs::path d = scratch();
  const Result r = run("validate " + kPaper, d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("valid scenario (6 parafoils, 3 peaks)"), std::string::npos) << r.out;
}

namespace {
struct BadCase {
  const char* what;
  std::function<void(json&)> edit;
  const char* pointer;  ///< must appear in the message
};
}  // namespace

TEST(CliValidate, EveryKindOfBadInputExitsTwoAndNamesTheKey) {
  const std::vector<BadCase> cases = {
      {"typo in a top-level key", [](json& j) { j["dt"] = 0.1; }, "/dt"},
      {"typo in a nested key", [](json& j) { j["svv"]["omga_mps"] = 3.0; }, "/svv/omga_mps"},
      {"zero time step", [](json& j) { j["dt_s"] = 0.0; }, "/dt_s"},
      {"time step of the wrong type", [](json& j) { j["dt_s"] = "fast"; }, "/dt_s"},
      {"trim airspeed above the maximum", [](json& j) { j["vehicle"]["trim_airspeed_mps"] = 20.0; }, "/vehicle/trim_airspeed_mps"},
      {"steep glide not steeper than shallow", [](json& j) { j["vehicle"]["steep_glide_ratio"] = 3.5; }, "/vehicle/steep_glide_ratio"},
      {"negative peak height", [](json& j) { j["terrain"]["peaks"][1]["height_m"] = -5.0; }, "/terrain/peaks/1/height_m"},
      {"edge to a parafoil that does not exist", [](json& j) { j["formation"]["edges"][0]["to"] = 9; }, "/formation/edges/0/to"},
      {"a follower the leader cannot reach",
       [](json& j) {
         json keep = json::array();  // drop every link of parafoil 5 but one from it: nobody talks to 5
         for (const auto& e : j["formation"]["edges"])
           if (e["to"] != 5) keep.push_back(e);
         j["formation"]["edges"] = keep;
       },
       "/formation/edges"},
      {"offsets for the wrong number of parafoils", [](json& j) { j["formation"]["offsets_m"].erase(5); }, "/formation/offsets_m"},
      {"release point under the terrain",
       [](json& j) { j["parafoils"][0]["release_m"] = {1150.0, 850.0, 300.0}; }, "/parafoils/0/release_m/2"},
      {"unknown enum value", [](json& j) { j["svv"]["mode"] = "potential"; }, "/svv/mode"},
      {"near-miss distance below the collision distance", [](json& j) { j["near_miss_distance_m"] = 4.0; }, "/near_miss_distance_m"},
      {"no parafoils", [](json& j) { j["parafoils"] = json::array(); }, "/parafoils"},
      {"gust spread out of range", [](json& j) { j["wind"]["gusts"]["speed_spread"] = 7.0; }, "/wind/gusts/speed_spread"},
      {"leader offset not zero", [](json& j) { j["formation"]["offsets_m"][0] = {3.0, 0.0}; }, "/formation/offsets_m/0"},
      {"a correlated field of the paper's series",
       [](json& j) { j["wind"]["gusts"] = {{"model", "paper"}, {"field", "correlated"}}; }, "/wind/gusts/field"},
      {"a field of no modes", [](json& j) { j["wind"]["gusts"] = {{"model", "dryden"}, {"modes", 0}}; }, "/wind/gusts/modes"},
      {"modes not a whole number", [](json& j) { j["wind"]["gusts"] = {{"model", "dryden"}, {"modes", 12.5}}; }, "/wind/gusts/modes"},
      {"a zero sample interval",
       [](json& j) { j["wind"]["gusts"] = {{"model", "dryden"}, {"sample_interval_s", 0.0}}; }, "/wind/gusts/sample_interval_s"},
      {"a typo in the sensors", [](json& j) { j["wind"]["sensors"] = {{"gps_sd_mps", 0.1}}; }, "/wind/sensors/gps_sd_mps"},
      {"a negative sensor noise",
       [](json& j) { j["wind"]["sensors"] = {{"airspeed_sd_mps", -0.3}}; }, "/wind/sensors/airspeed_sd_mps"},
      {"an unknown wind estimate", [](json& j) { j["wind"]["estimate"] = "oracle"; }, "/wind/estimate"},
  };
  ASSERT_GE(cases.size(), 10u);
  const fs::path d = scratch();
  for (const BadCase& c : cases) {
    json j = paper_json();
    c.edit(j);
    const fs::path f = write(d, "bad.json", j.dump(2));
    const Result r = run("validate " + f.string(), d);
    EXPECT_EQ(r.code, 2) << c.what << "\n" << r.err;
    EXPECT_NE(r.err.find(f.string() + ": " + c.pointer), std::string::npos)
        << c.what << ": message does not name the file and " << c.pointer << ":\n" << r.err;
    EXPECT_NE(r.err.find("expected"), std::string::npos) << c.what;
  }
}

TEST(CliValidate, AllProblemsAreListedNotJustTheFirst) {
  const fs::path d = scratch();
  json j = paper_json();
  j["dt_s"] = -1.0;
  j["svv"]["beta"] = 2.0;
  j["energy"]["colour"] = "red";
  const fs::path f = write(d, "three.json", j.dump());
  const Result r = run("validate " + f.string(), d);
  EXPECT_EQ(r.code, 2);
  for (const char* p : {"/dt_s", "/svv/beta", "/energy/colour"}) EXPECT_NE(r.err.find(p), std::string::npos) << p;
  EXPECT_NE(r.err.find("3 problem(s)"), std::string::npos) << r.err;
}

TEST(CliValidate, MissingFileAndBrokenJsonExitTwo) {
  const fs::path d = scratch();
  const Result missing = run("validate " + (d / "nope.json").string(), d);
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos);
  const fs::path broken = write(d, "broken.json", "{\"dt_s\": 0.1,,}");
  const Result syntax = run("validate " + broken.string(), d);
  EXPECT_EQ(syntax.code, 2);
  EXPECT_NE(syntax.err.find("broken.json"), std::string::npos);
  EXPECT_NE(syntax.err.find("valid JSON"), std::string::npos) << syntax.err;
}

/// The largest miss of Eq. 1 read back from `field`'s trajectory.csv: from a
/// row's position, heading, flight-path angle, airspeed and wind, one step of
/// ẋ = V cos γ cos ψ + w_x, ẏ = V cos γ sin ψ + w_y, ż = V sin γ + w_z gives
/// the next row's position. `steps` gets how many steps were checked.
double eq1_miss_mps(const std::string& field, int& steps) {
  const fs::path d = scratch();
  std::ifstream f(kPaper);
  json j = json::parse(f);
  j["wind"]["gusts"] = {{"model", "dryden"}, {"level", "strong"}, {"field", field}};
  j["wind"]["mean"] = {{"speed_mps", 4.0}, {"toward_deg", 30.0}};
  const fs::path sc = write(d, "dryden.json", j.dump());
  const Result r = run("simulate " + sc.string() + " --seed 5 --out " + (d / "out").string(), d);
  EXPECT_EQ(r.code, 0) << r.err;
  std::istringstream csv(slurp(d / "out/trajectory.csv"));
  std::string line;
  std::getline(csv, line);  // header
  struct Row {
    double t, x, y, z, psi, gamma, v, wx, wy, wz;
    bool landed;
  };
  std::map<int, std::vector<Row>> rows;
  while (std::getline(csv, line)) {
    std::vector<std::string> c;
    std::stringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) c.push_back(cell);
    EXPECT_EQ(c.size(), 21u) << line;
    if (c.size() != 21u) return 1e9;
    const double deg = 3.14159265358979324 / 180.0;
    rows[std::stoi(c[1])].push_back({std::stod(c[0]), std::stod(c[2]), std::stod(c[3]), std::stod(c[4]),
                                     std::stod(c[6]) * deg, std::stod(c[7]) * deg, std::stod(c[8]), std::stod(c[10]),
                                     std::stod(c[11]), std::stod(c[12]), c[20] == "landed"});
  }
  EXPECT_EQ(rows.size(), 6u);
  double worst = 0.0;
  steps = 0;
  for (const auto& [i, rs] : rows)
    for (std::size_t k = 0; k + 1 < rs.size(); ++k) {
      const Row &a = rs[k], &b = rs[k + 1];
      if (b.landed) continue;  // the touchdown row is interpolated within the step
      const double dt = b.t - a.t;
      EXPECT_NEAR(dt, 0.1, 1e-9);
      const double vx = a.v * std::cos(a.gamma) * std::cos(a.psi) + a.wx;
      const double vy = a.v * std::cos(a.gamma) * std::sin(a.psi) + a.wy;
      const double vz = a.v * std::sin(a.gamma) + a.wz;
      worst = std::max({worst, std::fabs((b.x - a.x) / dt - vx), std::fabs((b.y - a.y) / dt - vy),
                        std::fabs((b.z - a.z) / dt - vz)});
      ++steps;
    }
  return worst;
}

TEST(CliSimulate, EveryRowOfTheTrajectoryIsOneInstant_Eq1) {
  // In strong Dryden gusts the wind changes by metres per second from step to
  // step, so a row that paired one step's state with another's wind misses
  // by that much; the file's rounding (1 mm, 0.001°, 1 mm/s) allows 0.05 m/s.
  // The correlated field has a vertical gust, which the z column must carry.
  for (const char* field : {"independent", "correlated"}) {
    int steps = 0;
    const double worst = eq1_miss_mps(field, steps);
    EXPECT_GT(steps, 10000) << field;
    EXPECT_LT(worst, 0.05) << field << ": m/s, the largest miss of Eq. 1 over " << steps << " steps";
  }
}

TEST(CliSimulate, WritesTrajectoryAndSummaryWithTheContractColumnsAndKeys) {
  const fs::path d = scratch();
  const Result r = run("simulate " + kPaper + " --gusts mild --seed 3 --out " + (d / "out").string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = slurp(d / "out/trajectory.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header,
            "t_s,parafoil,x_m,y_m,z_m,terrain_m,heading_deg,gamma_deg,airspeed_mps,bank_deg,wind_x_mps,wind_y_mps,wind_z_mps,"
            "vt_x,vt_y,vp_x,vp_y,vg_x,vg_y,formation_error_m,phase");
  const json s = json::parse(slurp(d / "out/summary.json"));
  for (const char* k : {"status", "min_separation_m", "min_separation_pair", "min_separation_time_s", "collision_events",
                        "near_miss_events", "min_terrain_clearance_m", "formation_rms_error_m", "max_bank_deg",
                        "flight_time_s", "landing_error_m", "parafoil_status", "inputs", "provenance"})
    EXPECT_TRUE(s.contains(k)) << k;
  EXPECT_EQ(s["landing_error_m"].size(), 6u);
  // summary.json's shape is the one replay writes (docs/report-schema.md §6):
  // what was flown under "source", the seed under "provenance".
  EXPECT_EQ(s["source"]["verb"], "simulate");
  EXPECT_EQ(s["source"]["scenario"]["wind"]["gusts"]["level"], "mild");
  EXPECT_EQ(s["provenance"]["campaign_seed"], 3);
  EXPECT_EQ(s["run"], 0);
  EXPECT_EQ(s["case"], "nominal");
  EXPECT_TRUE(s["provenance"].contains("git_commit"));
  // Rows of a landed parafoil stop at its touchdown row.
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::string> last_phase;
  std::set<std::string> after_touchdown;
  while (std::getline(in, line)) {
    const std::string id = line.substr(line.find(',') + 1, line.find(',', line.find(',') + 1) - line.find(',') - 1);
    if (last_phase[id] == "landed") after_touchdown.insert(id);
    last_phase[id] = line.substr(line.rfind(',') + 1);
  }
  EXPECT_TRUE(after_touchdown.empty()) << "rows after a touchdown row";
  for (const auto& [id, ph] : last_phase) EXPECT_EQ(ph, "landed") << "parafoil " << id;
}

TEST(CliSimulate, SameConfigAndSeedGiveByteIdenticalFiles) {
  const fs::path d = scratch();
  for (const char* out : {"a", "b"})
    ASSERT_EQ(run("simulate " + kPaper + " --gusts strong --seed 9 --out " + (d / out).string(), d).code, 0);
  ASSERT_EQ(run("simulate " + kPaper + " --gusts strong --seed 10 --out " + (d / "c").string(), d).code, 0);
  for (const char* f : {"trajectory.csv", "summary.json"}) {
    EXPECT_EQ(slurp(d / "a" / f), slurp(d / "b" / f)) << f;
    EXPECT_NE(slurp(d / "a" / f), slurp(d / "c" / f)) << f << ": another seed changed nothing";
  }
}

TEST(CliSimulate, BadInputExitsTwoAndLeavesEarlierOutputsUntouched) {
  const fs::path d = scratch();
  const fs::path out = d / "out";
  ASSERT_EQ(run("simulate " + kPaper + " --out " + out.string(), d).code, 0);
  const std::string before_csv = slurp(out / "trajectory.csv"), before_json = slurp(out / "summary.json");
  json j = paper_json();
  j["svv"]["epsilon"] = -1.0;
  const fs::path bad = write(d, "bad.json", j.dump());
  const Result r = run("simulate " + bad.string() + " --out " + out.string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/svv/epsilon"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(out / "trajectory.csv"), before_csv);
  EXPECT_EQ(slurp(out / "summary.json"), before_json);
  const Result g = run("simulate " + kPaper + " --gusts hurricane --out " + out.string(), d);
  EXPECT_EQ(g.code, 2);
  EXPECT_NE(g.err.find("--gusts"), std::string::npos) << g.err;
  EXPECT_EQ(slurp(out / "summary.json"), before_json);
}

TEST(CliUsage, UnknownCommandOrMissingArgumentExitsTwo) {
  const fs::path d = scratch();
  EXPECT_EQ(run("fly", d).code, 2);
  EXPECT_EQ(run("simulate", d).code, 2);
  EXPECT_EQ(run("", d).code, 2);
  EXPECT_EQ(run("--help", d).code, 0);
}

// Formations of other sizes than the paper's six take the lane kernels'
// other paths: a leader alone (1, lane 0 of every kernel and no pairs), the
// smallest formation (2), fewer lanes than a register (3),
// more parafoils than the AVX-512 pair kernel keeps in registers (7), the
// largest formation the guidance, control, actuation and event kernels take
// (8), more than one block of eight (10, the scalar code throughout). Every
// instruction set must write the same bytes as the scalar build.
TEST(CliSimulate, EveryFormationSizeWritesTheSameBytesOnEveryInstructionSet) {
  const fs::path d = scratch();
  const json paper = json::parse(slurp(kPaper));
  for (const int n : {1, 2, 3, 7, 8, 10}) {
    json sc = paper;
    json& pf = sc["parafoils"];
    json& off = sc["formation"]["offsets_m"];
    pf.erase(pf.begin() + std::min<int>(n, 6), pf.end());
    off.erase(off.begin() + std::min<int>(n, 6), off.end());
    json edges = json::array();
    for (const json& e : sc["formation"]["edges"])
      if (e["to"].get<int>() < n && e["from"].get<int>() < n) edges.push_back(e);
    for (int i = 6; i < n; ++i) {
      pf.push_back({{"release_m", {400.0 + 160.0 * (i - 6), 2100.0, 2000.0}}, {"heading_deg", -120.0}});
      off.push_back({-50.0 * (i - 5), 60.0});
      edges.push_back({{"to", i}, {"from", 0}, {"weight", 1.0}});
    }
    sc["formation"]["edges"] = edges;
    const fs::path cfg = d / ("n" + std::to_string(n) + ".json");
    std::ofstream(cfg) << sc.dump(2);
    std::string summary, trajectory;
    for (const char* isa : {"generic", "avx2", "avx512"}) {
      const fs::path out = d / (std::to_string(n) + isa);
      ::setenv("PFMC_SIMD", isa, 1);
      const Result r = run("simulate " + cfg.string() + " --gusts strong --seed 5 --out " + out.string(), d);
      const Result version = run("--version", d);
      ::unsetenv("PFMC_SIMD");
      // The set asked for ran where this processor has it (else the widest it has).
      bool runnable = false;
      for (pfmc::lanes::Isa i : {pfmc::lanes::Isa::generic, pfmc::lanes::Isa::avx2, pfmc::lanes::Isa::avx512}) {
        if (std::string(pfmc::lanes::isa_name(i)) == isa) runnable = pfmc::lanes::kernels_for(i) != nullptr;
      }
      if (runnable) {
        EXPECT_NE(version.out.find(std::string("step loop ") + isa + ","), std::string::npos) << version.out;  // the MPI field follows
      }
      ASSERT_EQ(r.code, 0) << n << " parafoils, " << isa << ": " << r.err;
      if (summary.empty()) {
        summary = slurp(out / "summary.json");
        trajectory = slurp(out / "trajectory.csv");
        const json s = json::parse(summary);
        EXPECT_EQ(s["landing_error_m"].size(), static_cast<std::size_t>(n));
        EXPECT_NE(s["status"], "numerical_failure");
        EXPECT_GT(s["steps"].get<int>(), 1000);
      }
      EXPECT_EQ(slurp(out / "summary.json"), summary) << n << " parafoils, " << isa;
      EXPECT_EQ(slurp(out / "trajectory.csv"), trajectory) << n << " parafoils, " << isa;
    }
  }
}

// The scenario options the paper scenario does not use take other branches
// of the step loop and its kernels (the leader's homing traction and glide
// slope, the wind estimate's filter and mean, log shear, independent Dryden
// gusts, the correlated field's mode sums, APF guidance). Every instruction set must write the same bytes.
TEST(CliSimulate, ScenarioOptionsWriteTheSameBytesOnEveryInstructionSet) {
  const fs::path d = scratch();
  const json paper = json::parse(slurp(kPaper));
  const json mean_wind = {{"speed_mps", 4.0}, {"toward_deg", 200.0}, {"shear", "log"}};
  const std::vector<std::pair<std::string, json>> variants = {
      {"homing", {{"/energy/mode", "homing"}}},
      {"lowpass", {{"/wind/estimate", "lowpass"}, {"/wind/mean", mean_wind}}},
      {"mean", {{"/wind/estimate", "mean"}, {"/wind/mean", mean_wind}}},
      {"dryden", {{"/wind/gusts/model", "dryden"}, {"/wind/gusts/field", "independent"}}},
      {"correlated", {{"/wind/gusts/model", "dryden"}, {"/wind/gusts/field", "correlated"}, {"/wind/mean", mean_wind}}},
      {"apf", {{"/svv/mode", "apf"}, {"/energy/mode", "homing"}}},
  };
  for (const auto& [name, changes] : variants) {
    json sc = paper;
    for (const auto& [pointer, value] : changes.items()) sc[json::json_pointer(pointer)] = value;
    const fs::path cfg = d / (name + ".json");
    std::ofstream(cfg) << sc.dump(2);
    std::string summary, trajectory;
    for (const char* isa : {"generic", "avx2", "avx512"}) {
      const fs::path out = d / (name + isa);
      ::setenv("PFMC_SIMD", isa, 1);
      const Result r = run("simulate " + cfg.string() + " --gusts strong --seed 3 --out " + out.string(), d);
      ::unsetenv("PFMC_SIMD");
      ASSERT_EQ(r.code, 0) << name << ", " << isa << ": " << r.err;
      if (summary.empty()) {
        summary = slurp(out / "summary.json");
        trajectory = slurp(out / "trajectory.csv");
        const json s = json::parse(summary);
        EXPECT_NE(s["status"], "numerical_failure") << name;
        EXPECT_GT(s["steps"].get<int>(), 1000) << name;
      }
      EXPECT_EQ(slurp(out / "summary.json"), summary) << name << ", " << isa;
      EXPECT_EQ(slurp(out / "trajectory.csv"), trajectory) << name << ", " << isa;
    }
  }
}

// With a traction of 1e-12 m/s no follower has an SVV resultant above the
// 1e-9 m/s the control stage needs for a direction, so every step takes the
// fallback to the parafoil's heading (in the AVX-512 control kernel, lane by
// lane). The files must still be the same bytes on every instruction set.
TEST(CliSimulate, VanishingSvvResultantWritesTheSameBytesOnEveryInstructionSet) {
  const fs::path d = scratch();
  json sc = json::parse(slurp(kPaper));
  sc["svv"]["omega_mps"] = 1e-12;
  sc["time_limit_s"] = 120.0;
  // A broad peak under the release points, its top 10 m below them: the
  // followers are inside its SVV buffer from the start, so the avoidance
  // priority a > 0 hands their reference velocity to v_svv.
  sc["terrain"]["peaks"].push_back({{"x_m", 1200.0}, {"y_m", 1100.0}, {"height_m", 1990.0}, {"xs_m", 1000.0}, {"ys_m", 1000.0}});
  const fs::path cfg = d / "weak_traction.json";
  std::ofstream(cfg) << sc.dump(2);
  std::string summary, trajectory;
  for (const char* isa : {"generic", "avx2", "avx512"}) {
    const fs::path out = d / isa;
    ::setenv("PFMC_SIMD", isa, 1);
    const Result r = run("simulate " + cfg.string() + " --gusts strong --seed 3 --out " + out.string(), d);
    ::unsetenv("PFMC_SIMD");
    ASSERT_EQ(r.code, 0) << isa << ": " << r.err;
    if (summary.empty()) {
      summary = slurp(out / "summary.json");
      trajectory = slurp(out / "trajectory.csv");
      EXPECT_GT(json::parse(summary)["steps"].get<int>(), 100);
    }
    EXPECT_EQ(slurp(out / "summary.json"), summary) << isa;
    EXPECT_EQ(slurp(out / "trajectory.csv"), trajectory) << isa;
  }
}

// --run-timeout-s through the real binary: a limit already passed stops every
// simulation as `watchdog`, which the report counts and warns about; a limit
// never reached gives the runs file of a campaign without one.
TEST(CliCampaign, TheWallClockWatchdogMarksItsRunsAndTheReportSaysSo) {
  const fs::path d = scratch();
  const std::string campaign = std::string(PFMC_SOURCE_DIR) + "/configs/campaign_paper.json";
  const std::string base = "campaign " + campaign + " --runs 2 --no-figures --out ";
  const Result cut = run(base + (d / "cut").string() + " --run-timeout-s 1e-12", d);
  EXPECT_EQ(cut.code, 3) << cut.err;  // every simulation failed: above max_failure_rate
  std::istringstream lines(slurp(d / "cut" / "runs.jsonl"));
  std::string line;
  std::getline(lines, line);  // the header
  int records = 0;
  while (std::getline(lines, line)) {
    EXPECT_EQ(json::parse(line)["status"], "watchdog") << line.substr(0, 200);
    ++records;
  }
  EXPECT_EQ(records, 4);
  const json rep = json::parse(slurp(d / "cut" / "report.json"));
  for (const auto& [name, c] : rep["cases"].items()) EXPECT_EQ(c["status_counts"]["watchdog"], 2) << name;
  EXPECT_DOUBLE_EQ(rep["provenance"]["execution"]["run_timeout_s"].get<double>(), 1e-12);
  EXPECT_NE(slurp(d / "cut" / "report.md").find("4 simulations were stopped by the wall-clock watchdog"), std::string::npos);

  ASSERT_EQ(run(base + (d / "plain").string(), d).code, 0);
  ASSERT_EQ(run(base + (d / "loose").string() + " --run-timeout-s 1000", d).code, 0);
  EXPECT_TRUE(slurp(d / "plain" / "runs.jsonl") == slurp(d / "loose" / "runs.jsonl"));
  EXPECT_EQ(slurp(d / "loose" / "report.md").find("watchdog**"), std::string::npos);
}
