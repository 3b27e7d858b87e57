// Campaigns: reproducible seeding, common random numbers, the oneTBB runner,
// resume, dry run, replay and the failure budget, through the library and
// the built binary.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <boost/math/distributions/normal.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/lanes.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/dispersion.hpp"
#include "montecarlo/sweep.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using pfmc_test::scratch;
using pfmc_test::slurp;

int run(const std::string& args, const fs::path& dir, std::string* err = nullptr) {
  const pfmc_test::Result r = pfmc_test::run_pfmc(args, dir);
  if (err) *err = r.err;
  return r.code;
}

/// A small campaign over the paper scenario: every dispersion kind in use.
json small_campaign(std::uint64_t seed, int runs) {
  json c = json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/campaign_paper.json"));
  c["scenario"] = json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/paper.json"));
  c["seed"] = seed;
  c["runs"] = runs;
  // These tests are about files and bits, not about how often a handful of
  // runs over a random extra peak fails: the failure-rate gate stays open.
  c["max_failure_rate"] = 1.0;
  c["dispersions"]["terrain"]["random_peaks"] = {{"count", {{"dist", "choice"}, {"values", {0, 1}}}},
                                                 {"height_m", {{"dist", "uniform"}, {"min", 200}, {"max", 500}}},
                                                 {"scale_m", 150},
                                                 {"region_x_m", {-3000, 3000}},
                                                 {"region_y_m", {-3000, 3000}},
                                                 {"corridor_probability", 0.3}};
  return c;
}

fs::path write_campaign(const fs::path& dir, const json& c, const std::string& name = "campaign.json") {
  const fs::path p = dir / name;
  std::ofstream(p) << c.dump(2);
  return p;
}

using pfmc_test::report_without_execution;

std::vector<json> records(const fs::path& dir) {
  std::vector<json> out;
  std::istringstream in(slurp(dir / "runs.jsonl"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

}  // namespace

TEST(Seeding, SameBytesForOneAndTwoThreadsAndForAResumedSplit) {
  const fs::path d = scratch();
  const fs::path cfg = write_campaign(d, small_campaign(7, 24));
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --threads 1 --out " + (d / "t1").string(), d), 0);
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --threads 2 --out " + (d / "t2").string(), d), 0);
  // Two halves: stop after 10 runs, then resume to the end.
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --threads 2 --runs 10 --out " + (d / "split").string(), d), 0);
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --threads 2 --resume --out " + (d / "split").string(), d), 0);
  const std::string ref = slurp(d / "t1/runs.jsonl");
  ASSERT_GT(std::count(ref.begin(), ref.end(), '\n'), 48);
  EXPECT_EQ(slurp(d / "t2/runs.jsonl"), ref);
  EXPECT_EQ(slurp(d / "split/runs.jsonl"), ref);
  EXPECT_TRUE(report_without_execution(d / "t2") == report_without_execution(d / "t1"));
  EXPECT_TRUE(report_without_execution(d / "split") == report_without_execution(d / "t1"));
}

TEST(Seeding, TheRobustnessCampaignWritesTheSameBytesForOneAndTwoThreads_Sec8) {
  // The shipped robustness study: correlated field, vertical gusts, sensed
  // wind, terrain families; 16 runs of each case.
  const fs::path d = scratch();
  const std::string cfg = std::string(PFMC_SOURCE_DIR) + "/configs/campaign_robustness.json";
  // Strong turbulence strikes terrain in a few runs; 16 runs may exceed the
  // campaign's 5 % failure budget (exit 3, every record written).
  int codes[2];
  for (int k = 0; k < 2; ++k) {
    const std::string t = k == 0 ? "1" : "2";
    codes[k] = run("campaign " + cfg + " --runs 16 --no-figures --threads " + t + " --out " + (d / t).string(), d);
    ASSERT_TRUE(codes[k] == 0 || codes[k] == 3) << codes[k];
  }
  EXPECT_EQ(codes[0], codes[1]);
  const std::string ref = slurp(d / "1/runs.jsonl");
  EXPECT_EQ(std::count(ref.begin(), ref.end(), '\n'), 33);
  EXPECT_EQ(slurp(d / "2/runs.jsonl"), ref);
  EXPECT_TRUE(report_without_execution(d / "2") == report_without_execution(d / "1"));
  // Strong turbulence moves the formation differently from mild: the records differ.
  const std::vector<json> recs = records(d / "1");
  int differ = 0;
  for (std::size_t k = 0; k + 1 < recs.size(); k += 2) differ += recs[k]["min_separation_m"] != recs[k + 1]["min_separation_m"];
  EXPECT_GT(differ, 12);
}

TEST(Seeding, SameBytesOnEveryInstructionSetOfTheStepLoop) {
  const fs::path d = scratch();
  const fs::path cfg = write_campaign(d, small_campaign(9, 16));
  std::string ref;
  for (const char* isa : {"avx512", "avx2", "generic"}) {
    ::setenv("PFMC_SIMD", isa, 1);  // the child pfmc inherits it
    const int code = run("campaign " + cfg.string() + " --no-figures --threads 2 --out " + (d / isa).string(), d);
    ::unsetenv("PFMC_SIMD");
    ASSERT_EQ(code, 0) << isa;
    const json rep = json::parse(slurp(d / isa / "report.json"));
    const std::string ran = rep["provenance"]["execution"]["step_loop_isa"];
    bool runnable = false;
    for (pfmc::lanes::Isa i : {pfmc::lanes::Isa::generic, pfmc::lanes::Isa::avx2, pfmc::lanes::Isa::avx512}) {
      if (std::string(pfmc::lanes::isa_name(i)) == isa) runnable = pfmc::lanes::kernels_for(i) != nullptr;
    }
    if (runnable) {
      EXPECT_EQ(ran, isa);
    }
    if (ref.empty()) ref = slurp(d / isa / "runs.jsonl");
    EXPECT_EQ(slurp(d / isa / "runs.jsonl"), ref) << isa;
  }
  EXPECT_GT(std::count(ref.begin(), ref.end(), '\n'), 32);
}

TEST(Seeding, ResumeDropsATornLastLineAndEndsWithTheSameBytes) {
  const fs::path d = scratch();
  const fs::path cfg = write_campaign(d, small_campaign(8, 12));
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "full").string(), d), 0);
  const std::string full = slurp(d / "full/runs.jsonl");
  // A kill in the middle of a line: keep the header, 9 records and half a record.
  std::size_t cut = 0;
  for (int k = 0; k < 10; ++k) cut = full.find('\n', cut) + 1;
  fs::create_directories(d / "killed");
  std::ofstream(d / "killed/runs.jsonl", std::ios::binary) << full.substr(0, cut + 40);
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --resume --out " + (d / "killed").string(), d), 0);
  EXPECT_EQ(slurp(d / "killed/runs.jsonl"), full);
}

TEST(Seeding, ResumeRefusesAnotherConfigurationAndAFreshRunRefusesToClobber) {
  const fs::path d = scratch();
  const fs::path a = write_campaign(d, small_campaign(9, 6), "a.json");
  json other = small_campaign(9, 6);
  other["cases"][0]["patch"]["formation"] = {{"rho0", 0.03}};
  const fs::path b = write_campaign(d, other, "b.json");
  ASSERT_EQ(run("campaign " + a.string() + " --no-figures --out " + (d / "out").string(), d), 0);
  const std::string before = slurp(d / "out/runs.jsonl");
  std::string err;
  EXPECT_EQ(run("campaign " + b.string() + " --no-figures --resume --out " + (d / "out").string(), d, &err), 2);
  EXPECT_NE(err.find("config hash"), std::string::npos) << err;
  EXPECT_EQ(run("campaign " + a.string() + " --no-figures --out " + (d / "out").string(), d, &err), 2);
  EXPECT_NE(err.find("--resume"), std::string::npos) << err;
  EXPECT_EQ(slurp(d / "out/runs.jsonl"), before);
}

TEST(Seeding, ResumeRefusesRecordsOfAnotherSimulationCode) {
  // A runs.jsonl whose header names another model hash (records made by other
  // simulation code) must not be continued: the campaign would mix two models.
  const fs::path d = scratch();
  const fs::path cfg = write_campaign(d, small_campaign(10, 6));
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "full").string(), d), 0);
  const std::string full = slurp(d / "full/runs.jsonl");
  const std::size_t at = full.find("\"model_hash\":\"");
  ASSERT_NE(at, std::string::npos) << "the header must carry the model hash";
  std::string other = full.substr(0, full.find('\n', full.find('\n') + 1) + 1);  // header and one record
  other.replace(at + 14, 16, "0123456789abcdef");
  fs::create_directories(d / "old");
  std::ofstream(d / "old/runs.jsonl", std::ios::binary) << other;
  std::string err;
  EXPECT_EQ(run("campaign " + cfg.string() + " --no-figures --resume --out " + (d / "old").string(), d, &err), 2);
  EXPECT_NE(err.find("model hash 0123456789abcdef"), std::string::npos) << err;
  EXPECT_EQ(slurp(d / "old/runs.jsonl"), other);  // nothing written
}

TEST(CommonRandomNumbers, RunKOfEveryCaseSeesTheSameTerrainReleaseAndScaledGusts) {
  const pfmc::Campaign c = pfmc::parse_campaign(small_campaign(11, 5), "inline", PFMC_SOURCE_DIR);
  ASSERT_EQ(c.cases.size(), 2u);  // mild, strong
  for (std::uint64_t k = 0; k < 5; ++k) {
    EXPECT_EQ(pfmc::sampled_inputs(c, k, 0), pfmc::sampled_inputs(c, k, 1)) << "run " << k;
    // The gust noise: record the wind each parafoil 0 feels, minus the mean wind.
    struct Winds final : pfmc::StepObserver {
      std::vector<pfmc::Vec2> w;
      void on_step(const pfmc::StepSample& s) override {
        if (s.parafoil == 0 && !s.touchdown) w.push_back(s.wind_mps);
      }
    } mild, strong;
    const json rm = pfmc::simulate_record(c, k, 0, &mild);
    pfmc::simulate_record(c, k, 1, &strong);
    const double sp = rm["inputs"]["mean_wind"]["speed_mps"], to = rm["inputs"]["mean_wind"]["toward_deg"];
    const pfmc::Vec2 mean = sp * pfmc::Vec2(std::cos(to * M_PI / 180.0), std::sin(to * M_PI / 180.0));
    const std::size_t steps = std::min(mild.w.size(), strong.w.size());
    ASSERT_GT(steps, 1000u);
    for (std::size_t t = 0; t < steps; t += 97) {
      const pfmc::Vec2 gm = mild.w[t] - mean, gs = strong.w[t] - mean;
      EXPECT_NEAR(gs.x(), 2.5 * gm.x(), 1e-9) << "run " << k << " step " << t;  // 5 m/s over 2 m/s
      EXPECT_NEAR(gs.y(), 2.5 * gm.y(), 1e-9) << "run " << k << " step " << t;
    }
  }
}

TEST(Seeding, NeighbouringCampaignSeedsShareNoRuns) {
  const pfmc::Campaign a = pfmc::parse_campaign(small_campaign(1000, 50), "a", PFMC_SOURCE_DIR);
  const pfmc::Campaign b = pfmc::parse_campaign(small_campaign(1001, 50), "b", PFMC_SOURCE_DIR);
  std::set<double> seen;
  for (std::uint64_t k = 0; k < 50; ++k) seen.insert(pfmc::sampled_inputs(a, k, 0)["mean_wind"]["toward_deg"].get<double>());
  for (std::uint64_t k = 0; k < 50; ++k) {
    // With `seed + k` streams, run k of seed 1001 would be run k+1 of seed 1000.
    const json ib = pfmc::sampled_inputs(b, k, 0);
    EXPECT_EQ(seen.count(ib["mean_wind"]["toward_deg"].get<double>()), 0u) << "run " << k;
    for (std::uint64_t j = 0; j < 50; ++j) ASSERT_NE(ib, pfmc::sampled_inputs(a, j, 0)) << k << " vs " << j;
  }
}

TEST(DryRun, InputsFileHoldsTheValuesTheRunsRecord) {
  const fs::path d = scratch();
  const fs::path cfg = write_campaign(d, small_campaign(12, 8));
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --dry-run --out " + (d / "dry").string(), d), 0);
  EXPECT_FALSE(fs::exists(d / "dry/runs.jsonl")) << "a dry run simulated";
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "wet").string(), d), 0);
  std::istringstream in(slurp(d / "dry/inputs.jsonl"));
  std::string line;
  std::getline(in, line);
  const std::vector<json> recs = records(d / "wet");
  std::size_t k = 0;
  while (std::getline(in, line)) {
    const json dry = json::parse(line);
    ASSERT_LT(k, recs.size());
    EXPECT_EQ(dry["run"], recs[k]["run"]);
    EXPECT_EQ(dry["case"], recs[k]["case"]);
    EXPECT_EQ(dry["inputs"].dump(), recs[k]["inputs"].dump()) << "record " << k;
    ++k;
  }
  EXPECT_EQ(k, recs.size());
}

TEST(Replay, ReSimulatesARunBitForBit) {
  const fs::path d = scratch();
  const fs::path cfg = write_campaign(d, small_campaign(13, 6));
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "c").string(), d), 0);
  for (const json& rec : records(d / "c")) {
    if (rec["run"] != 4) continue;
    const std::string cs = rec["case"];
    ASSERT_EQ(run("replay " + (d / "c").string() + " --run 4 --case " + cs + " --out " + (d / ("r" + cs)).string(), d), 0);
    json replayed = json::parse(slurp(d / ("r" + cs) / "summary.json"));
    EXPECT_EQ(replayed["source"]["verb"], "replay");
    replayed.erase("provenance");
    replayed.erase("source");
    EXPECT_EQ(replayed.dump(), rec.dump()) << "case " << cs;
    EXPECT_GT(slurp(d / ("r" + cs) / "trajectory.csv").size(), 10000u);
  }
}

TEST(FailureBudget, ExitThreeWhenTheFailureRateExceedsTheBudgetAndEveryFailureIsARecord) {
  const fs::path d = scratch();
  json c = small_campaign(14, 6);
  c["cases"][1]["patch"]["time_limit_s"] = 60.0;  // every strong run times out
  c["max_failure_rate"] = 0.25;
  const fs::path cfg = write_campaign(d, c);
  std::string err;
  EXPECT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "c").string(), d, &err), 3);
  EXPECT_NE(err.find("exceeds max_failure_rate"), std::string::npos) << err;
  const std::vector<json> recs = records(d / "c");
  ASSERT_EQ(recs.size(), 12u);
  for (const json& r : recs) {
    if (r["case"] == "strong") {
      EXPECT_EQ(r["status"], "timeout");
    }
  }
  const json rep = json::parse(slurp(d / "c/report.json"));
  EXPECT_EQ(rep["cases"]["strong"]["status_counts"]["timeout"], 6);
  EXPECT_EQ(rep["cases"]["strong"]["probabilities"]["timeout"]["estimate"], 1.0);
}

TEST(Dispersions, TruncatedNormalIsResampledNotClipped_Sec9) {
  pfmc::Distribution d;
  d.kind = pfmc::Distribution::Kind::truncated_normal;
  d.mean = 0.0;
  d.stddev = 1.0;
  d.min = -0.5;
  d.max = 2.0;
  pfmc::Engine e = pfmc::make_engine(3, 0, pfmc::StreamTag::terrain, 0);
  const int n = 200000;
  double sum = 0.0;
  int at_bounds = 0;
  for (int k = 0; k < n; ++k) {
    const double x = d.sample(e);
    ASSERT_GE(x, -0.5);
    ASSERT_LE(x, 2.0);
    sum += x;
    at_bounds += x == -0.5 || x == 2.0;
  }
  // Mean of N(0,1) truncated to [a, b]: (φ(a) − φ(b)) / (Φ(b) − Φ(a)).
  const boost::math::normal_distribution<double> nd;
  const double z = boost::math::cdf(nd, 2.0) - boost::math::cdf(nd, -0.5);
  const double mean = (boost::math::pdf(nd, -0.5) - boost::math::pdf(nd, 2.0)) / z;  // = 0.45796…
  // Std of the truncated normal < 1, so 5/sqrt(n) is more than 5 standard errors.
  EXPECT_NEAR(sum / n, mean, 5.0 / std::sqrt(static_cast<double>(n)));
  EXPECT_EQ(at_bounds, 0) << "clipping piles probability on the bounds";
}

TEST(Dispersions, TerrainOnAnAimPointIsRejectedAndTheRedrawIsReproducible_Sec9) {
  json c = small_campaign(15, 40);
  // Random peaks anywhere near the target: many samples land on an aim point.
  c["dispersions"]["terrain"]["random_peaks"] = {{"count", 2}, {"height_m", 400}, {"scale_m", 150},
                                                 {"region_x_m", {-600, 600}}, {"region_y_m", {-600, 600}}};
  const pfmc::Campaign camp = pfmc::parse_campaign(c, "inline", PFMC_SOURCE_DIR);
  int redrawn = 0;
  for (std::uint64_t k = 0; k < 40; ++k) {
    const pfmc::RunDraws a = pfmc::draw_run(camp.dispersions, camp.base, camp.seed, k);
    const pfmc::RunDraws b = pfmc::draw_run(camp.dispersions, camp.base, camp.seed, k);
    redrawn += a.terrain_redraws > 0;
    ASSERT_EQ(a.terrain_redraws, b.terrain_redraws);
    ASSERT_EQ(a.extra_peaks.size(), 2u);
    for (std::size_t p = 0; p < 2; ++p) {
      EXPECT_EQ(a.extra_peaks[p].x_m, b.extra_peaks[p].x_m);
      for (int i = 0; i < camp.base.n_parafoils; ++i) {
        const pfmc::Vec2 aim = camp.base.target_m.head<2>() + camp.base.formation.landing_offsets_m[i];
        EXPECT_GE((pfmc::Vec2(a.extra_peaks[p].x_m, a.extra_peaks[p].y_m) - aim).norm(), camp.dispersions.aim_clearance_m);
      }
    }
  }
  EXPECT_GT(redrawn, 5) << "the test did not exercise rejection";
}

TEST(CampaignFile, BadDispersionsNameTheKey) {
  const fs::path d = scratch();
  json c = small_campaign(16, 4);
  c["dispersions"]["mean_wind"]["speed_mps"] = {{"dist", "normal"}, {"mean", 2}, {"std", 1}};  // unbounded on a bounded key
  c["dispersions"]["release"]["jitter"] = 3;
  c["cases"][0]["patch"]["svv"] = {{"beta", 3.0}};
  const fs::path cfg = write_campaign(d, c);
  std::string err;
  EXPECT_EQ(run("validate " + cfg.string(), d, &err), 2);
  EXPECT_NE(err.find("/dispersions/mean_wind/speed_mps/dist"), std::string::npos) << err;
  EXPECT_NE(err.find("/dispersions/release/jitter"), std::string::npos) << err;
  EXPECT_NE(err.find("/svv/beta"), std::string::npos) << err;
  EXPECT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "out").string(), d), 2);
  EXPECT_FALSE(fs::exists(d / "out"));
}

TEST(CampaignFile, PrimaryEndpointsAreCheckedCarriedInTheHeaderAndUsedByCompare) {
  const fs::path d = scratch();
  json c = small_campaign(16, 4);
  c["primary_endpoints"] = {"landing_error_mean_m", "collisions", 3};
  const fs::path bad = write_campaign(d, c);
  std::string err;
  EXPECT_EQ(run("validate " + bad.string(), d, &err), 2);
  EXPECT_NE(err.find("/primary_endpoints/1"), std::string::npos) << err;
  EXPECT_NE(err.find("/primary_endpoints/2"), std::string::npos) << err;
  EXPECT_NE(err.find("landing_error_mean_m"), std::string::npos) << err;  // the list of valid names
  c["primary_endpoints"] = {"landing_error_mean_m", "collision"};
  const fs::path good = write_campaign(d, c);
  ASSERT_EQ(run("campaign " + good.string() + " --no-figures --out " + (d / "out").string(), d, &err), 0) << err;
  const std::string runs = slurp(d / "out/runs.jsonl");
  const json header = json::parse(runs.substr(0, runs.find('\n')));
  EXPECT_EQ(header["primary_endpoints"], c["primary_endpoints"]);
  ASSERT_EQ(run("compare " + (d / "out").string() + " --no-figures --out " + (d / "cmp").string(), d, &err), 0) << err;
  const json cmp = json::parse(slurp(d / "cmp/comparison.json"));
  EXPECT_EQ(cmp["multiplicity"]["family_size"].get<std::size_t>(), 2 * (cmp["settings"].size() - 1));
  // --primary overrides the campaign's list; an unknown name is a bad-input error.
  ASSERT_EQ(run("compare " + (d / "out").string() + " --primary min_separation_m --no-figures --out " + (d / "cmp2").string(), d, &err), 0) << err;
  EXPECT_EQ(json::parse(slurp(d / "cmp2/comparison.json"))["multiplicity"]["primary_endpoints"], json::array({"min_separation_m"}));
  EXPECT_EQ(run("compare " + (d / "out").string() + " --primary landing --no-figures --out " + (d / "cmp3").string(), d, &err), 2);
  EXPECT_NE(err.find("primary endpoint \"landing\""), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(d / "cmp3/comparison.json"));
}

TEST(CampaignFile, CasesPatchDispersionsAndAreStillPairedRunByRun) {
  // Two mean-wind levels as cases of one campaign: run k of both sees the same uniform
  // number, so the speeds differ by exactly the shift of the range, and everything else
  // drawn (terrain, release, vehicles) is identical.
  const fs::path d = scratch();
  json c = small_campaign(16, 6);
  c["dispersions"]["mean_wind"]["speed_mps"] = {{"dist", "uniform"}, {"min", 0.0}, {"max", 2.0}};
  c["cases"] = json::array({json{{"name", "light"}, {"patch", json::object()}},
                            json{{"name", "windy"},
                                 {"patch", json::object()},
                                 {"dispersions", {{"mean_wind", {{"speed_mps", {{"dist", "uniform"}, {"min", 4.0}, {"max", 6.0}}}}}}}}});
  const fs::path cfg = write_campaign(d, c);
  std::string err;
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "out").string(), d, &err), 0) << err;
  std::ifstream f(d / "out/runs.jsonl");
  std::string line;
  std::getline(f, line);
  std::map<std::string, std::vector<json>> by_case;
  while (std::getline(f, line)) {
    const json r = json::parse(line);
    by_case[r["case"].get<std::string>()].push_back(r["inputs"]);
  }
  ASSERT_EQ(by_case["light"].size(), 6u);
  ASSERT_EQ(by_case["windy"].size(), 6u);
  for (std::size_t k = 0; k < 6; ++k) {
    const json& a = by_case["light"][k];
    const json& b = by_case["windy"][k];
    const double va = a["mean_wind"]["speed_mps"].get<double>(), vb = b["mean_wind"]["speed_mps"].get<double>();
    EXPECT_LE(va, 2.0);
    EXPECT_GE(vb, 4.0);
    EXPECT_NEAR(vb - va, 4.0, 1e-12) << "run " << k;
    EXPECT_EQ(a["mean_wind"]["toward_deg"], b["mean_wind"]["toward_deg"]);
    EXPECT_EQ(a["terrain"], b["terrain"]);
    EXPECT_EQ(a["release"], b["release"]);
  }
  // compare pairs them.
  ASSERT_EQ(run("compare " + (d / "out").string() + " --no-figures --out " + (d / "cmp").string(), d, &err), 0) << err;
  EXPECT_TRUE(json::parse(slurp(d / "cmp/comparison.json"))["comparisons"][0]["paired"].get<bool>());
}

TEST(CampaignFile, APatchThatADispersionWouldOverrideIsAnError) {
  // The paper campaign disperses the mean wind speed: a case patching the scenario's speed
  // would fly the other cases' winds. validate says so, and where to put the patch instead.
  const fs::path d = scratch();
  json c = small_campaign(16, 4);
  c["cases"][1]["patch"]["wind"] = {{"mean", {{"speed_mps", 6.0}}}};
  const fs::path cfg = write_campaign(d, c);
  std::string err;
  EXPECT_EQ(run("validate " + cfg.string(), d, &err), 2);
  EXPECT_NE(err.find("/cases/1/patch/wind/mean/speed_mps"), std::string::npos) << err;
  EXPECT_NE(err.find("/cases/1/dispersions/mean_wind/speed_mps"), std::string::npos) << err;
  // So does a sweep over that key (it used to fly three identical settings and say "ok").
  json sw = {{"kind", "sweep"}, {"name", "w"}, {"campaign", small_campaign(16, 4)}, {"case", "mild"},
             {"grid", {{"/wind/mean/speed_mps", {1, 3, 5}}}}, {"objective", {"collision"}}};
  std::ofstream(d / "sweep.json") << sw.dump();
  EXPECT_EQ(run("validate " + (d / "sweep.json").string(), d, &err), 2);
  EXPECT_NE(err.find("/patch/wind/mean/speed_mps"), std::string::npos) << err;
  // A grid over the dispersion itself is what works: three paired mean-wind levels.
  sw["grid"] = {{"/dispersions/mean_wind/speed_mps/mean", {1, 3, 5}}};
  std::ofstream(d / "sweep.json") << sw.dump();
  EXPECT_EQ(run("validate " + (d / "sweep.json").string(), d, &err), 0) << err;
  const pfmc::Sweep s = pfmc::load_sweep((d / "sweep.json").string());
  ASSERT_EQ(s.campaign.cases.size(), 4u);
  EXPECT_EQ(s.campaign.cases[3].dispersions.wind_speed_mps.mean, 5.0);
  EXPECT_EQ(s.campaign.cases[3].dispersions.wind_speed_mps.stddev, 1.5);  // the rest of the distribution kept
  EXPECT_EQ(s.campaign.cases[0].dispersions.wind_speed_mps.mean, 2.0);
}

TEST(EarlyStopping, StopsAtTheFirstLookThatMeetsTheTargetTheSameForAnyThreadCountAndResume) {
  const fs::path d = scratch();
  json c = small_campaign(16, 300);
  // P(collision) of these runs is 0: at 100 runs its Wilson half-width is 0.0185 ≤ 0.03.
  c["stop_when"] = {{"statistic", "collision"}, {"half_width", 0.03}, {"min_runs", 100}, {"look_every", 100}};
  const fs::path cfg = write_campaign(d, c);
  std::string err;
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --threads 2 --out " + (d / "a").string(), d, &err), 0) << err;
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --threads 1 --out " + (d / "b").string(), d, &err), 0) << err;
  EXPECT_EQ(slurp(d / "a/runs.jsonl"), slurp(d / "b/runs.jsonl"));
  const json st = json::parse(slurp(d / "a/stopping.json"));
  EXPECT_EQ(st["runs"], 100);
  EXPECT_TRUE(st["stopped_early"].get<bool>());
  EXPECT_EQ(st["looks"].size(), 1u);
  const json rep = json::parse(slurp(d / "a/report.json"));
  EXPECT_EQ(rep["runs"], 100);
  EXPECT_EQ(rep["stopping"]["runs"], 100);
  EXPECT_NE(slurp(d / "a/report.md").find("**Stopped early** at 100 of 300 runs"), std::string::npos);
  // The stopped file equals the first 100 runs of an unstopped campaign: the records do not know.
  json plain = small_campaign(16, 100);
  fs::create_directories(d / "p");
  fs::create_directories(d / "n");
  fs::create_directories(d / "x");
  const fs::path cfg2 = write_campaign(d / "p", plain);
  ASSERT_EQ(run("campaign " + cfg2.string() + " --no-figures --out " + (d / "p/out").string(), d, &err), 0) << err;
  const std::string a = slurp(d / "a/runs.jsonl"), p = slurp(d / "p/out/runs.jsonl");
  EXPECT_EQ(a.substr(a.find('\n')), p.substr(p.find('\n')));  // every record after the header (its configured_runs differ)
  // A resume of a stopped campaign changes nothing.
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --resume --out " + (d / "a").string(), d, &err), 0) << err;
  EXPECT_EQ(slurp(d / "a/runs.jsonl"), slurp(d / "b/runs.jsonl"));
  // A target no number of runs can meet: every look, then all 300 runs.
  c["stop_when"]["half_width"] = 1e-9;
  c["runs"] = 250;
  const fs::path cfg3 = write_campaign(d / "n", c);
  ASSERT_EQ(run("campaign " + cfg3.string() + " --no-figures --out " + (d / "n/out").string(), d, &err), 0) << err;
  const json st3 = json::parse(slurp(d / "n/out/stopping.json"));
  EXPECT_EQ(st3["runs"], 250);
  EXPECT_EQ(st3["looks"].size(), 3u);  // 100, 200, 250
  EXPECT_FALSE(st3["target_met"].get<bool>());
  EXPECT_NE(slurp(d / "n/out/report.md").find("**Target not met** at 250 of 250 runs"), std::string::npos);
  // Bad rules are errors naming the key.
  c["stop_when"] = {{"statistic", "collisions"}, {"half_width", -1}};
  const fs::path bad = write_campaign(d / "x", c);
  EXPECT_EQ(run("validate " + bad.string(), d, &err), 2);
  EXPECT_NE(err.find("/stop_when/statistic"), std::string::npos) << err;
  EXPECT_NE(err.find("/stop_when/half_width"), std::string::npos) << err;
}

TEST(ThreadSafety, ConcurrentRunsOfOneCampaignGiveTheSerialRecords) {
  // Plain std::threads on one shared Campaign: the simulation's own shared
  // state (the campaign, lazily built tables, the global instruction set) is
  // exercised without oneTBB, whose hand-over ThreadSanitizer cannot see in
  // Debian's uninstrumented library, so that scripts/sanitize.sh checks it
  // for races with nothing suppressed. The paper campaign and the robustness
  // campaign (terrain families, the correlated gust field, the sensed wind).
  json robust = json::parse(slurp(fs::path(PFMC_SOURCE_DIR) / "configs/campaign_robustness.json"));
  robust["runs"] = 8;
  for (const json& cj : {small_campaign(77, 8), robust}) {
    const pfmc::Campaign c = pfmc::parse_campaign(cj, "inline", (fs::path(PFMC_SOURCE_DIR) / "configs").string());
    const std::size_t nc = c.cases.size(), items = 8 * nc;
    std::vector<std::string> serial(items), parallel(items);
    for (std::size_t k = 0; k < items; ++k) serial[k] = pfmc::simulate_record(c, k / nc, k % nc).dump();
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < 4; ++t)
      threads.emplace_back([&, t] {
        for (std::size_t k = t; k < items; k += 4) parallel[k] = pfmc::simulate_record(c, k / nc, k % nc).dump();
      });
    for (std::thread& th : threads) th.join();
    for (std::size_t k = 0; k < items; ++k) EXPECT_EQ(parallel[k], serial[k]) << c.name << " record " << k;
  }
}

TEST(EarlyStopping, AResumeJudgesEachLookOnItsOwnRunsAndEndsAsTheUninterruptedCampaign) {
  // A rule met at the second look: P(collision) is 0 here, its Wilson half-width
  // 0.0185 at 100 runs and 0.0094 at 200, against a target of 0.012.
  const fs::path d = scratch();
  json c = small_campaign(16, 300);
  c["stop_when"] = {{"statistic", "collision"}, {"half_width", 0.012}, {"min_runs", 100}, {"look_every", 100}};
  const fs::path cfg = write_campaign(d, c);
  std::string err;
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --out " + (d / "a").string(), d, &err), 0) << err;
  const std::string runs = slurp(d / "a/runs.jsonl"), stopping = slurp(d / "a/stopping.json");
  const json st = json::parse(stopping);
  ASSERT_EQ(st["runs"], 200);
  ASSERT_EQ(st["looks"].size(), 2u);
  // Resuming the finished folder: the first look is judged on its 100 runs, not on the 200 in the file.
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --resume --out " + (d / "a").string(), d, &err), 0) << err;
  EXPECT_EQ(slurp(d / "a/stopping.json"), stopping);
  EXPECT_EQ(slurp(d / "a/runs.jsonl"), runs);
  // A campaign stopped between the looks (164 runs on disk) resumes to the same bytes.
  fs::create_directories(d / "cut");
  std::size_t at = 0;
  for (int line = 0; line < 1 + 164 * 2; ++line) at = runs.find('\n', at) + 1;
  std::ofstream(d / "cut/runs.jsonl", std::ios::binary) << runs.substr(0, at);
  fs::copy_file(d / "a/campaign.json", d / "cut/campaign.json");
  ASSERT_EQ(run("campaign " + cfg.string() + " --no-figures --resume --out " + (d / "cut").string(), d, &err), 0) << err;
  EXPECT_EQ(slurp(d / "cut/runs.jsonl"), runs);
  EXPECT_EQ(slurp(d / "cut/stopping.json"), stopping);
  EXPECT_TRUE(report_without_execution(d / "cut") == report_without_execution(d / "a"));
}
