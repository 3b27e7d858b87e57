// Sharded campaigns and `pfmc merge`: the split is contiguous and covers
// every run once; shards of a campaign or a sweep, run with any thread count
// and merged in any order, give the bytes one process writes; merge refuses a
// missing, duplicated, foreign, incomplete or running shard, and the verbs
// that compute statistics refuse a lone shard.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "montecarlo/campaign.hpp"
#include "montecarlo/folder_lock.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using pfmc_test::Result;
using pfmc_test::report_without_execution;
using pfmc_test::scratch;
using pfmc_test::slurp;

namespace {

const std::string kConfigs = std::string(PFMC_SOURCE_DIR) + "/configs";
const std::string kCampaign = kConfigs + "/campaign_paper.json";
constexpr int kRuns = 40;

Result run(const std::string& args, const fs::path& dir) { return pfmc_test::run_pfmc(args, dir); }

std::string shard_cmd(const std::string& verb, const std::string& file, int i, int n, const fs::path& out, int threads = 2) {
  return verb + " " + file + (verb == "campaign" ? " --runs " + std::to_string(kRuns) : std::string()) + " --shard " +
         std::to_string(i) + "/" + std::to_string(n) + " --threads " + std::to_string(threads) + " --out " + out.string();
}

/// The single-process campaign the merges are checked against.
struct Reference {
  std::string runs, report, campaign;
};
const Reference& reference() {
  static const Reference ref = [] {
    const fs::path d = fs::temp_directory_path() / ("pfmc_shards_reference_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    const Result r = run("campaign " + kCampaign + " --runs " + std::to_string(kRuns) + " --no-figures --out " + (d / "out").string(), d);
    EXPECT_EQ(r.code, 0) << r.err;
    return Reference{slurp(d / "out" / "runs.jsonl"), report_without_execution(d / "out"), slurp(d / "out" / "campaign.json")};
  }();
  return ref;
}

/// Four shards of the paper campaign in d/s0 … d/s3, run with 1, 2, 1, 2 threads.
void four_shards(const fs::path& d) {
  for (int i = 0; i < 4; ++i) {
    const Result r = run(shard_cmd("campaign", kCampaign, i, 4, d / ("s" + std::to_string(i)), 1 + i % 2), d);
    ASSERT_EQ(r.code, 0) << r.err;
    ASSERT_NE(r.out.find("shard " + std::to_string(i) + "/4, runs " + std::to_string(i * 10) + " to " + std::to_string(i * 10 + 9)),
              std::string::npos)
        << r.out;
  }
}

std::string dirs(const fs::path& d, std::initializer_list<const char*> names) {
  std::string s;
  for (const char* n : names) s += " " + (d / n).string();
  return s;
}

}  // namespace

// The documented split: shard I of N holds runs [⌊I·T/N⌋, ⌊(I+1)·T/N⌋).
TEST(Shards, TheSplitIsContiguousAndCoversEveryRunOnce) {
  const std::vector<std::pair<std::uint64_t, std::uint64_t>> ten_by_four = {{0, 2}, {2, 5}, {5, 7}, {7, 10}};
  for (std::uint64_t i = 0; i < 4; ++i) EXPECT_EQ(pfmc::shard_runs({i, 4}, 10), ten_by_four[i]) << "shard " << i << "/4 of 10";
  EXPECT_EQ(pfmc::shard_runs({0, 0}, 10), (std::pair<std::uint64_t, std::uint64_t>{0, 10}));  // not sharded
  for (std::uint64_t total : {1ull, 7ull, 40ull, 2000ull, 10000000ull})
    for (std::uint64_t n : {1ull, 2ull, 3ull, 7ull, 64ull, 1000ull}) {
      if (n > total) continue;
      std::uint64_t next = 0;
      for (std::uint64_t i = 0; i < n; ++i) {
        const auto [first, end] = pfmc::shard_runs({i, n}, total);
        ASSERT_EQ(first, next) << i << "/" << n << " of " << total;
        ASSERT_GE(end - first, total / n);  // shares differ by at most one run
        ASSERT_LE(end - first, total / n + 1);
        next = end;
      }
      EXPECT_EQ(next, total) << n << " shards of " << total;
    }
}

TEST(Shards, FourShardsMergedInAnyOrderGiveTheSingleProcessBytes) {
  const fs::path d = scratch();
  four_shards(d);
  // A shard folder holds no report: its runs are not the campaign's.
  EXPECT_FALSE(fs::exists(d / "s1" / "report.json"));
  EXPECT_TRUE(json::parse(slurp(d / "s1" / "runs.jsonl").substr(0, slurp(d / "s1" / "runs.jsonl").find('\n')))["shard"] ==
              (json{{"index", 1}, {"count", 4}, {"runs", kRuns}, {"first_run", 10}, {"end_run", 20}}));
  const Result m = run("merge" + dirs(d, {"s2", "s0", "s3", "s1"}) + " --no-figures --out " + (d / "merged").string(), d);
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_NE(m.out.find("merge: 4 shards of paper, 40 runs x 2 cases, each run once"), std::string::npos) << m.out;
  EXPECT_NE(m.out.find("shard 3/4  runs 30 to 39"), std::string::npos) << m.out;
  EXPECT_TRUE(slurp(d / "merged" / "runs.jsonl") == reference().runs) << "merged runs.jsonl differs from the single process's";
  EXPECT_TRUE(report_without_execution(d / "merged") == reference().report) << "merged report.json differs";
  EXPECT_EQ(slurp(d / "merged" / "campaign.json"), reference().campaign);
  // The execution counts every shard's simulations.
  const json ex = json::parse(slurp(d / "merged" / "report.json"))["provenance"]["execution"];
  EXPECT_EQ(ex["runs_simulated"], 2 * kRuns);
  // The merged folder is a campaign folder like any other: replay reads it.
  const Result rp = run("replay " + (d / "merged").string() + " --run 25 --case strong --out " + (d / "rp").string(), d);
  EXPECT_EQ(rp.code, 0) << rp.err;
}

// Shards of two different splits that still cover every run once merge as well.
TEST(Shards, ShardsOfTwoSplitsThatTileTheRunsMerge) {
  const fs::path d = scratch();
  ASSERT_EQ(run(shard_cmd("campaign", kCampaign, 0, 2, d / "half"), d).code, 0);
  ASSERT_EQ(run(shard_cmd("campaign", kCampaign, 2, 4, d / "q2"), d).code, 0);
  ASSERT_EQ(run(shard_cmd("campaign", kCampaign, 3, 4, d / "q3"), d).code, 0);
  const Result m = run("merge" + dirs(d, {"q3", "half", "q2"}) + " --no-figures --out " + (d / "merged").string(), d);
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_TRUE(slurp(d / "merged" / "runs.jsonl") == reference().runs);
}

TEST(Shards, ASweepShardsAndMergesToTheSingleProcessRanking) {
  const fs::path d = scratch();
  const json sweep = {{"kind", "sweep"},
                      {"name", "small_sweep"},
                      {"campaign", kCampaign},
                      {"case", "strong"},
                      {"runs", 24},
                      {"grid", {{"/formation/k_v_s", {0.5, 1.0}}}},
                      {"objective", {"collision", "landing_error_max_m:p95"}}};
  const fs::path file = d / "sweep.json";
  std::ofstream(file) << sweep.dump(2);
  ASSERT_EQ(run("sweep " + file.string() + " --no-figures --out " + (d / "one").string(), d).code, 0);
  for (int i = 0; i < 3; ++i) {
    const Result r = run(shard_cmd("sweep", file.string(), i, 3, d / ("w" + std::to_string(i))), d);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(d / ("w" + std::to_string(i)) / "ranking.json"));
  }
  const Result m = run("merge" + dirs(d, {"w1", "w2", "w0"}) + " --no-figures --out " + (d / "merged").string(), d);
  ASSERT_EQ(m.code, 0) << m.err;
  for (const char* f : {"runs.jsonl", "campaign.json", "sweep.json", "ranking.json", "comparison.json", "sweep.md", "comparison.md"})
    EXPECT_TRUE(slurp(d / "merged" / f) == slurp(d / "one" / f)) << f << " of the merged sweep differs";
  EXPECT_TRUE(report_without_execution(d / "merged") == report_without_execution(d / "one"));
}

TEST(Shards, MergeRefusesMissingDuplicatedForeignIncompleteRunningAndUnshardedFolders) {
  const fs::path d = scratch();
  four_shards(d);
  const auto refused = [&](const std::string& what, const std::string& in, std::initializer_list<std::string> says) {
    const fs::path out = d / ("out_" + std::to_string(std::hash<std::string>()(what)));
    const Result m = run("merge" + in + " --no-figures --out " + out.string(), d);
    EXPECT_EQ(m.code, 2) << what << ": " << m.err;
    for (const std::string& s : says) EXPECT_NE(m.err.find(s), std::string::npos) << what << ": " << m.err;
    EXPECT_FALSE(fs::exists(out / "runs.jsonl")) << what;
  };
  refused("a missing shard", dirs(d, {"s0", "s1", "s3"}), {"runs 20 to 29 of the 40 are in none of the folders given"});
  refused("a missing last shard", dirs(d, {"s0", "s1", "s2"}), {"runs 30 to 39 of the 40", "a shard is missing"});
  refused("a folder given twice", dirs(d, {"s0", "s1", "s1", "s2", "s3"}), {"s1: given twice"});
  fs::copy(d / "s1", d / "s1_copy", fs::copy_options::recursive);
  refused("a shard given twice", dirs(d, {"s0", "s1", "s1_copy", "s2", "s3"}), {"both hold runs 10 to 19"});
  refused("a folder that does not exist", dirs(d, {"s0", "s1", "s2", "nope"}), {"nope: not found"});

  // A shard of the same campaign with another seed.
  json c = json::parse(slurp(kCampaign));
  c["seed"] = 7;
  c["scenario"] = kConfigs + "/" + c["scenario"].get<std::string>();
  std::ofstream(d / "other.json") << c.dump();
  ASSERT_EQ(run(shard_cmd("campaign", (d / "other.json").string(), 3, 4, d / "foreign"), d).code, 0);
  refused("a foreign shard", dirs(d, {"s0", "s1", "s2", "foreign"}), {"foreign: is not a shard of the campaign in", "a foreign shard"});
  // A shard of another --runs.
  ASSERT_EQ(run("campaign " + kCampaign + " --runs 80 --shard 3/8 --out " + (d / "r80").string(), d).code, 0);
  refused("a shard of another --runs", dirs(d, {"s0", "s1", "s2", "r80"}), {"/shard/runs: 80 runs here and 40"});
  // A shard whose header names another build (git commit) but the same model hash merges.
  fs::copy(d / "s3", d / "rebuilt", fs::copy_options::recursive);
  {
    std::string text = slurp(d / "rebuilt" / "runs.jsonl");
    json h = json::parse(text.substr(0, text.find('\n')));
    h["provenance"]["git_commit"] = "0123456789ab";
    std::ofstream(d / "rebuilt" / "runs.jsonl", std::ios::binary | std::ios::trunc) << h.dump() << text.substr(text.find('\n'));
  }
  const Result rebuilt = run("merge" + dirs(d, {"s0", "s1", "s2", "rebuilt"}) + " --no-figures --out " + (d / "rb").string(), d);
  EXPECT_EQ(rebuilt.code, 0) << rebuilt.err;
  EXPECT_TRUE(slurp(d / "rb" / "runs.jsonl") == reference().runs) << "the merged header is shard 0's";
  // A campaign that was not sharded.
  run("campaign " + kCampaign + " --runs 10 --no-figures --out " + (d / "plain").string(), d);  // exit 0, or 3 over its budget
  ASSERT_TRUE(fs::exists(d / "plain" / "runs.jsonl"));
  refused("an unsharded folder", dirs(d, {"plain", "s1", "s2", "s3"}), {"plain/runs.jsonl: /shard:", "not sharded"});

  // A shard killed before its end: the last run's records are gone.
  fs::copy(d / "s2", d / "cut", fs::copy_options::recursive);
  {
    std::string text = slurp(d / "cut" / "runs.jsonl");
    for (int k = 0; k < 3; ++k) text.erase(text.rfind('\n', text.size() - 2) + 1);  // drop three records
    std::ofstream(d / "cut" / "runs.jsonl", std::ios::binary | std::ios::trunc) << text;
  }
  refused("an incomplete shard", dirs(d, {"s0", "s1", "cut", "s3"}),
          {"cut: shard 2/4 is incomplete: it holds runs 20 to 27 of its runs 20 to 29", "--resume"});
  // It resumes to the bytes of the shard that was not killed, and then merges.
  const Result rs = run(shard_cmd("campaign", kCampaign, 2, 4, d / "cut") + " --resume", d);
  ASSERT_EQ(rs.code, 0) << rs.err;
  EXPECT_TRUE(slurp(d / "cut" / "runs.jsonl") == slurp(d / "s2" / "runs.jsonl"));
  // A resume with another shard is refused.
  const Result wrong = run(shard_cmd("campaign", kCampaign, 1, 4, d / "cut") + " --resume", d);
  EXPECT_EQ(wrong.code, 2);
  EXPECT_NE(wrong.err.find("/shard: expected"), std::string::npos) << wrong.err;

  // A shard still running holds its folder's lock.
  {
    const pfmc::FolderLock busy((d / "s3").string(), "a campaign still running");
    refused("a shard in use", dirs(d, {"s0", "s1", "s2", "s3"}), {"in use by another pfmc process"});
  }
  // An --out that already holds a campaign.
  const Result again = run("merge" + dirs(d, {"s0", "s1", "s2", "s3"}) + " --no-figures --out " + (d / "plain").string(), d);
  EXPECT_EQ(again.code, 2);
  EXPECT_NE(again.err.find("plain/runs.jsonl already exists and is not the merge of these shards"), std::string::npos) << again.err;
  const std::string plain_runs = slurp(d / "plain" / "runs.jsonl");
  EXPECT_EQ(slurp(d / "plain" / "runs.jsonl"), plain_runs);
  fs::create_directories(d / "busy");
  std::ofstream(d / "busy" / "notes.txt") << "the user's";
  const Result busy = run("merge" + dirs(d, {"s0", "s1", "s2", "s3"}) + " --no-figures --out " + (d / "busy").string(), d);
  EXPECT_EQ(busy.code, 2);
  EXPECT_NE(busy.err.find("holds files already (notes.txt): merge into a new or empty --out"), std::string::npos) << busy.err;
  EXPECT_FALSE(fs::exists(d / "busy" / "runs.jsonl"));
  const Result fine = run("merge" + dirs(d, {"s0", "s1", "cut", "s3"}) + " --no-figures --out " + (d / "merged").string(), d);
  EXPECT_EQ(fine.code, 0) << fine.err;
  EXPECT_TRUE(slurp(d / "merged" / "runs.jsonl") == reference().runs);
  // A merge that stopped after its runs.jsonl (here: the report removed) is finished by the same command.
  fs::remove(d / "merged" / "report.json");
  const Result rerun = run("merge" + dirs(d, {"s0", "s1", "cut", "s3"}) + " --no-figures --out " + (d / "merged").string(), d);
  EXPECT_EQ(rerun.code, 0) << rerun.err;
  EXPECT_NE(rerun.out.find("runs.jsonl was merged already: finishing"), std::string::npos) << rerun.out;
  EXPECT_TRUE(report_without_execution(d / "merged") == reference().report);
}

// report, compare and export on one shard would pass a quarter of the runs off as the campaign.
TEST(Shards, StatisticsOfALoneShardAreRefused) {
  const fs::path d = scratch();
  ASSERT_EQ(run(shard_cmd("campaign", kCampaign, 1, 4, d / "s1"), d).code, 0);
  for (const std::string& verb : {"report " + (d / "s1").string() + " --no-figures",
                                  "compare " + (d / "s1").string() + " " + (d / "s1").string() + " --no-figures --out " + (d / "c").string(),
                                  "export " + (d / "s1").string()}) {
    const Result r = run(verb, d);
    EXPECT_EQ(r.code, 2) << verb;
    EXPECT_NE(r.err.find("/shard: holds shard 1/4 of campaign \"paper\" (runs 10 to 19 only)"), std::string::npos) << verb << ": " << r.err;
    EXPECT_NE(r.err.find("pfmc merge"), std::string::npos) << r.err;
  }
}

// stop_when decides at looks over the first N runs in order, which a shard does not have.
TEST(Shards, ACampaignThatMayStopEarlyIsNotSharded) {
  const fs::path d = scratch();
  json c = json::parse(slurp(kCampaign));
  c["scenario"] = kConfigs + "/" + c["scenario"].get<std::string>();
  c["stop_when"] = {{"statistic", "terrain_strike"}, {"half_width", 0.01}};
  std::ofstream(d / "stopping.json") << c.dump();
  const Result r = run(shard_cmd("campaign", (d / "stopping.json").string(), 0, 2, d / "s0"), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("/stop_when: a campaign that may stop early"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "s0" / "runs.jsonl"));
}

// docs/cluster.md's Slurm scripts, run as the document says, with a stand-in
// for sbatch (tests/data/fake-sbatch) that runs the array's tasks here: the
// merged study is the single-process campaign. The document shows the scripts
// verbatim, so what it tells users to copy is what this test runs.
TEST(Shards, TheSlurmScriptsOfTheClusterGuideRunAsAnArrayAndMerge) {
  const fs::path d = scratch();
  const fs::path src(PFMC_SOURCE_DIR);
  const std::string guide = slurp(src / "docs" / "cluster.md");
  for (const char* f : {"submit.sh", "pfmc-array.sbatch", "pfmc-merge.sbatch"}) {
    const std::string text = slurp(src / "scripts" / "cluster" / f);
    ASSERT_FALSE(text.empty()) << f;
    EXPECT_NE(guide.find(text), std::string::npos) << "docs/cluster.md does not show scripts/cluster/" << f << " as it is";
  }
  fs::create_directories(d / "bin");
  fs::create_directories(d / "slurm");
  fs::create_symlink(src / "tests" / "data" / "fake-sbatch", d / "bin" / "sbatch");
  const std::string env = "PATH=" + (d / "bin").string() + ":$PATH FAKE_SLURM_DIR=" + (d / "slurm").string() +
                          " PFMC=" + std::string(PFMC_BINARY) + " EXTRA='--runs " + std::to_string(kRuns) + "'";
  const std::string cmd = env + " bash " + (src / "scripts" / "cluster" / "submit.sh").string() + " campaign " + kCampaign + " " +
                          (d / "study").string() + " 4 >" + (d / "stdout.txt").string() + " 2>" + (d / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(d / "stderr.txt") << slurp(d / "slurm" / "1002.out");
  EXPECT_NE(slurp(d / "stdout.txt").find("array job 1001 (4 shards), merge job 1002"), std::string::npos) << slurp(d / "stdout.txt");
  const std::string submitted = slurp(d / "slurm" / "submitted");
  EXPECT_NE(submitted.find("--array=0-3"), std::string::npos) << submitted;
  EXPECT_NE(submitted.find("--dependency=afterok:1001"), std::string::npos) << submitted;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(fs::exists(d / "study" / ("shard-" + std::to_string(i)) / "shard.json")) << i;
  EXPECT_TRUE(slurp(d / "study" / "merged" / "runs.jsonl") == reference().runs) << slurp(d / "slurm" / "1002.out");
  EXPECT_TRUE(report_without_execution(d / "study" / "merged") == reference().report);
}
