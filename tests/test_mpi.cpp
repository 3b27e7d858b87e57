// The MPI runner through mpirun (built when CMake found MPI): any number of
// ranks and threads per rank gives the single-process bytes, for a campaign,
// a sweep and a campaign that stops early (one runner session per look); a
// rank killed mid-campaign fails it loudly, keeps the runs written in order,
// and a resume (single-process or MPI) finishes it to the same bytes.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using pfmc_test::report_without_execution;
using pfmc_test::scratch;
using pfmc_test::slurp;

namespace {

const std::string kConfigs = std::string(PFMC_SOURCE_DIR) + "/configs";
const std::string kCampaign = kConfigs + "/campaign_paper.json";

/// `mpirun -np R pfmc ARGS` (OpenMPI; oversubscribed, since this machine may have fewer cores than ranks).
int mpirun(int ranks, const std::string& args, const fs::path& dir) {
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);  // CI containers run as root
  ::setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const std::string cmd = "mpirun --oversubscribe -np " + std::to_string(ranks) + " " + PFMC_BINARY + " " + args + " >" +
                          (dir / "stdout.txt").string() + " 2>" + (dir / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::size_t lines(const fs::path& f) {
  std::ifstream in(f);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

/// The PID of the pfmc process that is rank `rank` of a job writing into `out`, or 0.
pid_t rank_pid(int rank, const fs::path& out) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = slurp(e.path() / "cmdline"), env = slurp(e.path() / "environ");
    for (char& ch : cmd) ch = ch == '\0' ? ' ' : ch;
    if (cmd.rfind(PFMC_BINARY, 0) != 0 || cmd.find(out.string()) == std::string::npos) continue;
    if (env.find(std::string("OMPI_COMM_WORLD_RANK=") + std::to_string(rank) + '\0') != std::string::npos)
      return static_cast<pid_t>(std::stol(name));
  }
  return 0;
}

}  // namespace

TEST(Mpi, TheVersionSaysTheBuildHasTheMpiRunner) {
  const fs::path d = scratch();
  const pfmc_test::Result r = pfmc_test::run_pfmc("--version", d);
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("MPI runner: Open MPI"), std::string::npos) << r.out;
}

TEST(Mpi, AnyRanksAndThreadsGiveTheSingleProcessBytes) {
  const fs::path d = scratch();
  const std::string base = "campaign " + kCampaign + " --runs 120 --no-figures";
  ASSERT_EQ(pfmc_test::run_pfmc(base + " --threads 1 --out " + (d / "one").string(), d).code, 0);
  const std::string runs = slurp(d / "one" / "runs.jsonl"), report = report_without_execution(d / "one");
  for (const auto& [ranks, threads] : {std::pair{1, 1}, std::pair{2, 1}, std::pair{3, 1}, std::pair{2, 2}}) {
    const std::string name = "r" + std::to_string(ranks) + "t" + std::to_string(threads);
    const int code = mpirun(ranks, base + " --threads " + std::to_string(threads) + " --out " + (d / name).string(), d);
    ASSERT_EQ(code, 0) << name << ": " << slurp(d / "stderr.txt");
    EXPECT_TRUE(slurp(d / name / "runs.jsonl") == runs) << name << ": runs.jsonl differs from the single process's";
    EXPECT_TRUE(report_without_execution(d / name) == report) << name << ": report.json differs";
    EXPECT_EQ(json::parse(slurp(d / name / "report.json"))["provenance"]["execution"]["mpi_ranks"], ranks) << name;
  }
}

// A sweep is one runner session; a campaign that may stop early is one per look.
TEST(Mpi, ASweepAndAnEarlyStoppingCampaignGiveTheSingleProcessBytes) {
  const fs::path d = scratch();
  const json sweep = {{"kind", "sweep"},  {"name", "small_sweep"}, {"campaign", kCampaign}, {"case", "strong"},
                      {"runs", 24},       {"grid", {{"/formation/k_v_s", {0.5, 1.0}}}}};
  std::ofstream(d / "sweep.json") << sweep.dump(2);
  ASSERT_EQ(pfmc_test::run_pfmc("sweep " + (d / "sweep.json").string() + " --no-figures --out " + (d / "w1").string(), d).code, 0);
  ASSERT_EQ(mpirun(3, "sweep " + (d / "sweep.json").string() + " --threads 1 --no-figures --out " + (d / "w3").string(), d), 0)
      << slurp(d / "stderr.txt");
  for (const char* f : {"runs.jsonl", "ranking.json", "comparison.json", "sweep.md"})
    EXPECT_TRUE(slurp(d / "w3" / f) == slurp(d / "w1" / f)) << f;

  json c = json::parse(slurp(kCampaign));
  c["scenario"] = kConfigs + "/" + c["scenario"].get<std::string>();
  c["runs"] = 400;
  c["stop_when"] = {{"statistic", "terrain_strike"}, {"half_width", 0.02}, {"min_runs", 40}, {"look_every", 40}};
  std::ofstream(d / "stop.json") << c.dump();
  ASSERT_EQ(pfmc_test::run_pfmc("campaign " + (d / "stop.json").string() + " --no-figures --out " + (d / "s1").string(), d).code, 0);
  ASSERT_EQ(mpirun(2, "campaign " + (d / "stop.json").string() + " --threads 1 --no-figures --out " + (d / "s2").string(), d), 0)
      << slurp(d / "stderr.txt");
  EXPECT_TRUE(slurp(d / "s2" / "runs.jsonl") == slurp(d / "s1" / "runs.jsonl"));
  EXPECT_EQ(slurp(d / "s2" / "stopping.json"), slurp(d / "s1" / "stopping.json"));
  EXPECT_GE(json::parse(slurp(d / "s1" / "stopping.json"))["looks"].size(), 3u) << "the rule should need several looks here";
}

TEST(Mpi, ARankThatDiesFailsTheCampaignLoudlyAndAResumeFinishesIt) {
  const fs::path d = scratch();
  const std::string base = "campaign " + kCampaign + " --runs 400 --no-figures";
  ASSERT_EQ(pfmc_test::run_pfmc(base + " --out " + (d / "one").string(), d).code, 0);
  const std::string runs = slurp(d / "one" / "runs.jsonl");
  for (const bool mpi_resume : {false, true}) {
    const fs::path out = d / (mpi_resume ? "killed_mpi" : "killed");
    std::thread killer([&] {
      // Once some records are on disk, SIGKILL rank 2: a node lost mid-campaign.
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
      while (std::chrono::steady_clock::now() < until && lines(out / "runs.jsonl") < 130)
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      const pid_t victim = rank_pid(2, out);
      if (victim > 0) ::kill(victim, SIGKILL);
    });
    const int code = mpirun(3, base + " --threads 1 --out " + out.string(), d);
    killer.join();
    const std::string err = slurp(d / "stderr.txt");
    EXPECT_NE(code, 0) << "the campaign went on as if no rank had died\n" << err;
    const std::size_t kept = lines(out / "runs.jsonl");
    EXPECT_GE(kept, 129u) << err;
    EXPECT_LT(kept, 801u) << "every run was written although a rank died";
    EXPECT_FALSE(fs::exists(out / "report.json"));
    const std::string kept_text = slurp(out / "runs.jsonl");
    const std::size_t cut = kept_text.rfind('\n') + 1;  // a torn last line is the resume's to drop
    EXPECT_TRUE(kept_text.compare(0, cut, runs, 0, cut) == 0) << "the records kept are not the single process's first ones";
    const std::string resume = base + " --out " + out.string() + " --resume";
    const int rc = mpi_resume ? mpirun(2, resume + " --threads 1", d) : pfmc_test::run_pfmc(resume, d).code;
    ASSERT_EQ(rc, 0) << slurp(d / "stderr.txt");
    EXPECT_TRUE(slurp(out / "runs.jsonl") == runs) << (mpi_resume ? "MPI" : "single-process") << " resume differs";
  }
}
