// Killed, interrupted and concurrent campaigns through the real binary: a
// campaign killed with SIGKILL at any moment (before its header, between
// blocks, while it writes its report) resumes to the bytes of an
// uninterrupted one; SIGINT and SIGTERM stop it cleanly with exit 130 and 143
// and a resume hint; a second process on a folder in use is refused and the
// first finishes intact.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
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

const std::string kCampaign = std::string(PFMC_SOURCE_DIR) + "/configs/campaign_paper.json";
constexpr int kRuns = 200;

/// The campaign command; `threads` 1 (the serial path, twice as slow) where a
/// test needs time to act while the campaign runs. The bytes are the same.
std::vector<std::string> campaign_args(const fs::path& out, bool resume, const char* threads = "2") {
  std::vector<std::string> a = {PFMC_BINARY, "campaign", kCampaign, "--runs", std::to_string(kRuns), "--threads", threads,
                                "--no-figures", "--out", out.string()};
  if (resume) a.push_back("--resume");
  return a;
}

/// Starts pfmc with its output in dir/stdout.txt and dir/stderr.txt.
pid_t spawn(const std::vector<std::string>& args, const fs::path& dir) {
  const std::string out = (dir / "stdout.txt").string(), err = (dir / "stderr.txt").string();
  const pid_t pid = ::fork();
  if (pid == 0) {
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr)) ::_exit(127);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits for pid; its exit code, or 128 + the signal that ended it.
int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::size_t line_count(const fs::path& f) {
  if (!fs::exists(f)) return 0;
  const std::string s = slurp(f);
  return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n'));
}

/// Polls (every 200 µs, at most 20 s) until `ready` holds.
template <class F>
bool wait_until(F ready) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (std::chrono::steady_clock::now() < end) {
    if (ready()) return true;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return false;
}

using pfmc_test::report_without_execution;

struct Reference {
  std::string runs;
  std::string report;
  double wall_s = 0.0;
};

const Reference& reference() {
  static const Reference ref = [] {
    const fs::path d = fs::temp_directory_path() / ("pfmc_" + std::to_string(::getpid()) + "_interrupt_reference");
    fs::remove_all(d);
    fs::create_directories(d);
    const auto t0 = std::chrono::steady_clock::now();
    const int code = wait_for(spawn(campaign_args(d / "out", false), d));
    Reference r;
    r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(code, 0) << slurp(d / "stderr.txt");
    r.runs = slurp(d / "out" / "runs.jsonl");
    r.report = report_without_execution(d / "out");
    return r;
  }();
  return ref;
}

/// What a kill left behind, for the tally of the points the kills hit.
std::string state_of(const fs::path& out) {
  const fs::path f = out / "runs.jsonl";
  if (!fs::exists(f)) return "no runs file";
  const std::size_t lines = line_count(f);
  if (lines == 0) return "empty runs file";
  if (lines == 1) return "header only";
  if (lines < 2u * kRuns + 1) return "some records";
  return fs::exists(out / "report.json") ? "records and report" : "records, no report";
}

/// Resumes `out` and checks it ends as the uninterrupted campaign.
void expect_resumes_to_reference(const fs::path& dir, const fs::path& out, const std::string& what) {
  const int code = wait_for(spawn(campaign_args(out, true), dir));
  ASSERT_EQ(code, 0) << what << ": resume failed\n" << slurp(dir / "stderr.txt");
  EXPECT_TRUE(slurp(out / "runs.jsonl") == reference().runs) << what << ": runs.jsonl differs from the uninterrupted campaign's";
  EXPECT_TRUE(report_without_execution(out) == reference().report) << what << ": report.json differs from the uninterrupted campaign's";
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string name = e.path().filename().string();
    EXPECT_FALSE(name.front() == '.' && e.path().extension() == ".pfmc-tmp") << what << ": " << e.path();
  }
}

}  // namespace

TEST(Interrupt, SigkillAtTwentyPointsThenResumeGivesTheUninterruptedBytes) {
  const double full_s = reference().wall_s;
  ASSERT_GT(full_s, 0.0);
  const fs::path root = scratch();
  // Three points chosen by state (at once, as soon as the runs file exists,
  // as soon as the last record is on disk: the report is being written), and
  // 17 drawn by a fixed seed over the whole campaign.
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> when(0.0, 1.1 * full_s);
  std::map<std::string, int> hit;
  for (int k = 0; k < 20; ++k) {
    const fs::path dir = root / std::to_string(k), out = dir / "out";
    fs::create_directories(dir);
    const pid_t pid = spawn(campaign_args(out, false), dir);
    if (k == 1) wait_until([&] { return fs::exists(out / "runs.jsonl"); });
    else if (k == 2) wait_until([&] { return line_count(out / "runs.jsonl") >= 2u * kRuns + 1; });
    else if (k > 2) std::this_thread::sleep_for(std::chrono::duration<double>(when(rng)));
    ::kill(pid, SIGKILL);
    wait_for(pid);
    const std::string state = state_of(out);
    ++hit[state];
    expect_resumes_to_reference(dir, out, "kill " + std::to_string(k) + " (" + state + ")");
  }
  std::string tally;
  for (const auto& [s, n] : hit) tally += s + ": " + std::to_string(n) + "; ";
  std::cout << "[ kills ] " << tally << "\n";
  EXPECT_GE(hit.size(), 3u) << "the kills hit too few distinct points: " << tally;
  EXPECT_GT(hit["some records"], 0) << tally;
}

TEST(Interrupt, SigintAndSigtermStopCleanlyAndResume) {
  const fs::path root = scratch();
  for (const int sig : {SIGINT, SIGTERM}) {
    const fs::path dir = root / std::to_string(sig), out = dir / "out";
    fs::create_directories(dir);
    const pid_t pid = spawn(campaign_args(out, false, "1"), dir);
    ASSERT_TRUE(wait_until([&] { return line_count(out / "runs.jsonl") >= 2; }));
    ::kill(pid, sig);
    const int code = wait_for(pid);
    const std::string err = slurp(dir / "stderr.txt");
    EXPECT_EQ(code, 128 + sig) << err;
    EXPECT_NE(err.find(sig == SIGINT ? "SIGINT: stopped" : "SIGTERM: stopped"), std::string::npos) << err;
    EXPECT_NE(err.find("--resume"), std::string::npos) << err;
    // What is on disk ends in a complete block: no torn line after a clean stop.
    const std::string runs = slurp(out / "runs.jsonl");
    ASSERT_FALSE(runs.empty());
    EXPECT_EQ(runs.back(), '\n');
    EXPECT_LT(line_count(out / "runs.jsonl"), 2u * kRuns + 1) << "the signal came too late to test a stop";
    expect_resumes_to_reference(dir, out, sig == SIGINT ? "SIGINT" : "SIGTERM");
  }
}

TEST(Interrupt, ASecondProcessOnAFolderInUseIsRefusedAndTheFirstFinishesIntact) {
  const fs::path dir = scratch(), out = dir / "out";
  const fs::path second = dir / "second";
  fs::create_directories(second);
  const pid_t first = spawn(campaign_args(out, false, "1"), dir);
  ASSERT_TRUE(wait_until([&] { return line_count(out / ".pfmc.lock") >= 1; }));
  // The same command with --resume, as re-running a job script would.
  const int code = wait_for(spawn(campaign_args(out, true), second));
  const std::string err = slurp(second / "stderr.txt");
  EXPECT_EQ(code, 2) << err;
  EXPECT_NE(err.find("in use by another pfmc process (PID " + std::to_string(first)), std::string::npos) << err;
  EXPECT_EQ(wait_for(first), 0) << slurp(dir / "stderr.txt");
  EXPECT_TRUE(slurp(out / "runs.jsonl") == reference().runs) << "runs.jsonl differs from the uninterrupted campaign's";
  EXPECT_TRUE(report_without_execution(out) == reference().report) << "report.json differs from the uninterrupted campaign's";
  // The lock died with the first process: the folder is free again.
  const fs::path third = dir / "third";
  fs::create_directories(third);
  EXPECT_EQ(wait_for(spawn(campaign_args(out, true), third)), 0) << slurp(third / "stderr.txt");
}

// A writer killed between creating its temporary and renaming it leaves
// .NAME.tmp behind. The next pfmc process to lock the folder clears such
// files, never renames one into place, and leaves the user's own files alone.
TEST(Interrupt, TemporariesLeftByAKilledWriterAreClearedByTheNextLockHolder) {
  const fs::path dir = scratch(), out = dir / "out";
  fs::create_directories(out);
  // The last two are names a campaign never writes itself.
  for (const char* name : {".runs.jsonl.pfmc-tmp", ".campaign.json.pfmc-tmp", ".report.json.pfmc-tmp", ".trajectory.csv.pfmc-tmp",
                           ".inputs.jsonl.pfmc-tmp"})
    std::ofstream(out / name) << "half a file from a killed writer";
  std::ofstream(out / "notes.tmp") << "the user's";
  std::ofstream(out / ".notes.tmp") << "the user's, hidden";
  std::ofstream(out / ".notes") << "the user's too";
  expect_resumes_to_reference(dir, out, "folder with stale temporaries");
  EXPECT_EQ(slurp(out / "notes.tmp"), "the user's");
  EXPECT_EQ(slurp(out / ".notes.tmp"), "the user's, hidden");
  EXPECT_EQ(slurp(out / ".notes"), "the user's too");
}
