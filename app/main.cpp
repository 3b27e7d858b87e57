// The pfmc command-line program (README.md, Commands). Exit codes: 0 success, 1 a
// failure at run time (figures that fail to draw included), 2 bad input or
// usage, 3 a campaign over its failure budget. The verbs throw pfmc::Error;
// main maps its kind to the code in one place.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <sstream>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <algorithm>
#include <charconv>
#include <limits>
#include <optional>
#include <chrono>
#include <cmath>
#include <ctime>

#include "analysis/compare.hpp"
#include "analysis/tables.hpp"
#include "analysis/report.hpp"
#include "analysis/stats.hpp"
#include "analysis/sweep_report.hpp"
#include "app/process.hpp"
#include "montecarlo/error.hpp"
#include "montecarlo/folder_lock.hpp"
#include "montecarlo/merge.hpp"
#ifdef PFMC_HAVE_MPI
#include "montecarlo/mpi_runner.hpp"
#endif
#include "montecarlo/record_fields.hpp"
#include "montecarlo/sweep.hpp"
#include "core/lanes.hpp"
#include "core/simulate.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/config.hpp"
#include "montecarlo/record.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kExitOk = 0;
constexpr int kExitRuntime = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitFailureBudget = 3;
// An interrupted campaign or sweep ends by the signal that stopped it, once the
// runs in flight are written: a shell reports 128 + its number, 130 for
// SIGINT and 143 for SIGTERM (the fallback exit code if the signal returns).
constexpr int kExitSignalBase = 128;

/// The signal that asked the runner to stop (0: none). Set by the handler,
/// read between blocks of runs: an atomic int is safe to store from a handler.
std::atomic<int> g_stop_signal{0};

extern "C" void on_stop_signal(int sig) { g_stop_signal.store(sig); }

/// SIGINT and SIGTERM finish the block of runs in flight, write it and stop;
/// the handler is reset on delivery, so a second signal ends the process at once.
void install_stop_handlers() {
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

/// The command line as typed, for the lock file and the resume hint.
std::string g_command_line;

/// Thrown when a signal stopped the runner: main says how to resume and exits 128 + signal.
struct Interrupted {
  int signal;
  std::string out;
};

/// The one mapping from an error to what is said and the exit code. A
/// ConfigError says each of its problems on a line of its own; an exception
/// that is not a pfmc::Error is a failure at run time.
int report_error(const std::exception& e) {
  if (const auto* c = dynamic_cast<const pfmc::ConfigError*>(&e))
    for (const auto& p : c->problems()) std::cerr << "error: " << p.message() << "\n";
  else
    std::cerr << "error: " << e.what() << "\n";
  const auto* pe = dynamic_cast<const pfmc::Error*>(&e);
  if (pe && !pe->note().empty()) std::cerr << pe->note() << "\n";
  if (!pe) return kExitRuntime;
  switch (pe->kind()) {
    case pfmc::ErrorKind::bad_input: return kExitBadInput;
    case pfmc::ErrorKind::runtime: return kExitRuntime;
  }
  return kExitRuntime;
}

void write_atomic(const fs::path& path, const std::string& content) { pfmc::write_file_atomic(path.string(), content); }

/// Streams trajectory.csv rows to DIR/.trajectory.csv.tmp as the run goes
/// (a long run's rows never live in memory) and renames it into place when
/// the run is done; a run that fails leaves no partial file behind.
class CsvTrajectory final : public pfmc::StepObserver {
 public:
  explicit CsvTrajectory(const fs::path& dir) : path_(dir / "trajectory.csv"), tmp_(pfmc::temp_path_for(dir / "trajectory.csv")) {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw pfmc::Error(pfmc::ErrorKind::runtime, "cannot write " + tmp_.string());
    out_ << "t_s,parafoil,x_m,y_m,z_m,terrain_m,heading_deg,gamma_deg,airspeed_mps,bank_deg,wind_x_mps,wind_y_mps,wind_z_mps,"
            "vt_x,vt_y,vp_x,vp_y,vg_x,vg_y,formation_error_m,phase\n";
  }
  CsvTrajectory(const CsvTrajectory&) = delete;
  CsvTrajectory& operator=(const CsvTrajectory&) = delete;
  ~CsvTrajectory() override {
    if (!committed_) {
      out_.close();
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }
  void on_step(const pfmc::StepSample& s) override {
    constexpr double deg = 180.0 / pfmc::kPi;
    const pfmc::VehicleState& v = *s.state;
    char buf[1024];  // a row is about 200 characters; 21 numbers of at most 40 fit
    const int len = std::snprintf(buf, sizeof buf,
                  "%.2f,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s\n",
                  s.t_s, s.parafoil, v.p_m.x(), v.p_m.y(), v.p_m.z(), s.terrain_m, v.heading_rad * deg,
                  v.gamma_rad * deg, v.airspeed_mps, s.bank_rad * deg, s.wind_mps.x(), s.wind_mps.y(), s.wind_z_mps, s.svv.v_t.x(),
                  s.svv.v_t.y(), s.svv.v_p.x(), s.svv.v_p.y(), s.svv.v_g.x(), s.svv.v_g.y(), s.formation_error_m,
                  pfmc::phase_name(s.phase));
    out_.write(buf, std::min<std::streamsize>(len, static_cast<std::streamsize>(sizeof buf - 1)));
  }
  /// The run is done: trajectory.csv appears whole.
  void commit() {
    out_.close();
    if (!out_) throw pfmc::Error(pfmc::ErrorKind::runtime, "write to " + tmp_.string() + " failed (disk full?)");
    fs::rename(tmp_, path_);
    committed_ = true;
  }

 private:
  fs::path path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Bad input: an Error of kind bad_input (exit 2).
[[noreturn]] void bad_input(const std::string& what) { throw pfmc::Error(pfmc::ErrorKind::bad_input, what); }

/// A whole number from the command line in [lo, hi]: digits only, so "-1"
/// is refused instead of wrapping to 2^64 - 1.
std::uint64_t parse_count(const std::string& option, const std::string& text, std::uint64_t lo, std::uint64_t hi) {
  std::uint64_t v = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || text[0] == '-' || text[0] == '+' || ec != std::errc() || ptr != end || v < lo || v > hi)
    bad_input(option + ": expected a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got \"" + text +
              "\"");
  return v;
}

constexpr std::uint64_t kMaxRuns = 10000000;  // the campaign file's own limit on /runs

/// --run-timeout-s: empty is off (0); else seconds in (0, 10^6].
double parse_run_timeout(const std::string& text) {
  if (text.empty()) return 0.0;
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end || !(v > 0.0 && v <= 1e6))
    bad_input("--run-timeout-s: expected seconds of wall-clock time per simulation, above 0 and at most 1e6, got \"" + text +
              "\"");
  return v;
}

/// What a JSON file is, by the rule `validate` uses: its `kind`, else a
/// campaign if it names a scenario, else a scenario.
std::string file_kind(const json& j) {
  if (!j.is_object()) return "";
  if (j.contains("kind")) return j["kind"].is_string() ? j["kind"].get<std::string>() : "";
  return j.contains("scenario") ? "campaign" : "scenario";
}

/// A file given to the wrong verb: one message, the /kind one, naming the verb that takes it.
void require_kind(const std::string& file, const std::string& verb, const std::string& want) {
  const std::string kind = file_kind(pfmc::read_json_file(file));
  if (kind == want) return;
  const char* takes = kind == "scenario" ? "simulate" : kind == "campaign" ? "campaign" : kind == "sweep" ? "sweep" : nullptr;
  bad_input(file + ": /kind: expected a " + want + " file (`pfmc " + verb + "` takes one), got " +
            (takes ? "a " + kind + " file: `pfmc " + takes + "` takes it" : "no known kind (scenario, campaign or sweep)"));
}

/// schema.json beside a folder's records or summary: what plots.py reads.
void write_schema(const fs::path& dir) { write_atomic(dir / "schema.json", pfmc::record_schema().dump(2) + "\n"); }

int cmd_schema(const std::string& out) {
  const std::string text = pfmc::record_schema().dump(2) + "\n";
  if (out.empty()) std::cout << text;
  else write_atomic(out, text);
  return kExitOk;
}

int cmd_validate(const std::string& file) {
  try {
    const json j = pfmc::read_json_file(file);
    if (j.is_object() && j.value("kind", "") == "sweep") {
      const pfmc::Sweep sw = pfmc::load_sweep(file);
      std::cout << "ok: " << file << " is a valid sweep (" << sw.campaign.cases.size() << " settings, " << sw.campaign.runs
                << " runs)" << (sw.campaign.cases.size() > pfmc::kMaxSweepSettings + 1 ? "; more than 256 settings: `pfmc sweep` needs --force" : "")
                << "\n";
      return kExitOk;
    }
    // A campaign names a scenario; a scenario names parafoils.
    const bool is_campaign = j.is_object() && (j.value("kind", "") == "campaign" || (!j.contains("kind") && j.contains("scenario")));
    if (is_campaign) {
      const pfmc::Campaign c = pfmc::parse_campaign(j, file, fs::path(file).parent_path().string());
      std::cout << "ok: " << file << " is a valid campaign (" << c.runs << " runs, " << c.cases.size() << " cases, "
                << c.base.n_parafoils << " parafoils)\n";
      return kExitOk;
    }
    const pfmc::Scenario sc = pfmc::parse_scenario(j, file);
    std::cout << "ok: " << file << " is a valid scenario (" << sc.n_parafoils << " parafoils, "
              << sc.terrain.peaks.size() << " peaks)\n";
    return kExitOk;
  } catch (pfmc::ConfigError& e) {
    e.set_note(file + ": " + std::to_string(e.problems().size()) + " problem(s)");
    throw;
  }
}

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

void make_figures(const std::string& mode, const std::string& dir);

/// Carries the execution block of DIR/report.json over into `rep` (a report
/// rebuilt without simulating has no execution of its own). A report.json
/// that cannot be read is about to be replaced: it is passed over.
void keep_old_execution(const std::string& dir, json& rep) {
  const fs::path f = fs::path(dir) / "report.json";
  if (!fs::exists(f)) return;
  try {
    const json old = pfmc::read_json_file(f.string());
    const json::json_pointer p("/provenance/execution");
    if (old.is_object() && old.contains(p) && old.at(p).is_object()) rep["provenance"]["execution"] = old.at(p);
  } catch (const std::exception&) {
  }
}

/// A signal that came after the last block of runs: stop before the report and figures
/// (a resume finds nothing to simulate and writes them).
void stop_if_signalled(const std::string& out) {
  if (g_stop_signal.load() != 0) throw Interrupted{g_stop_signal.load(), out};
}

/// Runs a campaign's runner and fills in what the report says about this execution.
pfmc::RunnerResult run_runner(const pfmc::Campaign& c, const std::string& out, const pfmc::RunnerOptions& opt,
                              pfmc::ExecutionInfo& ex) {
  ex.start_time_utc = utc_now();
  pfmc::RunnerOptions o = opt;
  o.stop_requested = &g_stop_signal;
#ifdef PFMC_HAVE_MPI
  pfmc::RunnerResult res;
  if (pfmc::mpi::size() > 1) {
    res = pfmc::mpi::run_campaign(c, out, o);
  } else {
    res = pfmc::run_campaign(c, out, o);
  }
  ex.ranks = pfmc::mpi::size();
#else
  const pfmc::RunnerResult res = pfmc::run_campaign(c, out, o);
#endif
  if (res.interrupted) throw Interrupted{g_stop_signal.load(), out};
  ex.threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::thread::hardware_concurrency());
  ex.wall_time_s = res.wall_time_s;
  ex.runs_simulated = (res.runs_done - res.runs_resumed) * c.cases.size();
  ex.step_loop_isa = pfmc::lanes::isa_name(pfmc::lanes::kernels(pfmc::step_isa()).isa);
  ex.run_timeout_s = opt.run_timeout_s;
  return res;
}

void check_threads(int threads) {
  if (threads < 0) bad_input("--threads: expected 0 (all cores) or a positive count, got " + std::to_string(threads));
}

void refuse_existing_runs(const std::string& out, bool resume) {
  if (!resume && fs::exists(fs::path(out) / "runs.jsonl"))
    bad_input(out + "/runs.jsonl already exists: pass --resume to continue it, or choose another --out");
}

/// --shard I/N: shard I (from 0) of N; empty: not sharded.
pfmc::Shard parse_shard(const std::string& text) {
  pfmc::Shard s;
  if (text.empty()) return s;
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) bad_input("--shard: expected I/N (shard I of N, counted from 0), got \"" + text + "\"");
  s.count = parse_count("--shard (N of I/N)", text.substr(slash + 1), 1, kMaxRuns);
  s.index = parse_count("--shard (I of I/N, counted from 0)", text.substr(0, slash), 0, s.count - 1);
  return s;
}

/// A shard's folder gets no report (its runs are not the campaign's): shard.json
/// records what it ran, for the merged report's execution, and one line says what to do next.
int finish_shard(const std::string& name, const std::string& out, const pfmc::RunnerOptions& opt, std::uint64_t all_runs,
                 std::size_t cases, const pfmc::RunnerResult& res, const pfmc::ExecutionInfo& ex) {
  const json sh = pfmc::shard_json(opt.shard, all_runs);
  json e = pfmc::execution_json(ex);
  // A resumed shard adds this execution to the ones before, so the merged report counts every simulation once.
  const fs::path file = fs::path(out) / "shard.json";
  if (res.runs_resumed > 0 && fs::exists(file)) {
    try {
      const json old = pfmc::read_json_file(file.string()).value("execution", json::object());
      e["runs_simulated"] = ex.runs_simulated + old.value("runs_simulated", std::uint64_t{0});
      e["wall_time_s"] = ex.wall_time_s + old.value("wall_time_s", 0.0);
      const std::string start = old.value("start_time_utc", std::string());
      if (!start.empty() && start < ex.start_time_utc) e["start_time_utc"] = start;
    } catch (const std::exception&) {
      // an unreadable shard.json only loses the earlier execution figures
    }
  }
  write_atomic(file, json{{"shard", sh}, {"execution", e}}.dump(2) + "\n");
  std::printf("%s: shard %llu/%llu, runs %llu to %llu x %zu cases (%llu resumed), %.1f s -> %s/runs.jsonl; join the shards "
              "with `pfmc merge`\n",
              name.c_str(), static_cast<unsigned long long>(opt.shard.index), static_cast<unsigned long long>(opt.shard.count),
              static_cast<unsigned long long>(sh["first_run"].get<std::uint64_t>()),
              static_cast<unsigned long long>(sh["end_run"].get<std::uint64_t>() - 1), cases,
              static_cast<unsigned long long>(res.runs_resumed), res.wall_time_s, out.c_str());
  return kExitOk;
}

struct CampaignArgs {
  std::string file, out, runs_text, run_timeout_text, shard_text;
  int threads = 0;
  bool resume = false, dry_run = false, progress = false, figures = true;
};

int finish_campaign(const pfmc::Campaign& c, const std::string& out, const json& rep, const pfmc::RunnerResult& res,
                    bool figures);

int cmd_campaign(const CampaignArgs& a) {
  check_threads(a.threads);
  const std::uint64_t runs_arg = a.runs_text.empty() ? 0 : parse_count("--runs", a.runs_text, 1, kMaxRuns);
  const double run_timeout_s = parse_run_timeout(a.run_timeout_text);
  const pfmc::Shard shard = parse_shard(a.shard_text);
  require_kind(a.file, "campaign", "campaign");
  const pfmc::Campaign c = pfmc::load_campaign(a.file);
  const std::string out = a.out.empty() ? "reports/" + c.name : a.out;
  const std::uint64_t runs = runs_arg ? runs_arg : c.runs;
  if (shard.count > 0) {
    if (a.dry_run) bad_input("--shard: a dry run draws every run's inputs; run it without --shard");
    if (c.stop.enabled)
      bad_input(a.file + ": /stop_when: a campaign that may stop early looks at its runs in order, which shards cannot; "
                         "run it without --shard, or remove stop_when");
    if (shard.count > runs)
      bad_input("--shard: expected at most " + std::to_string(runs) + " shards (one run each), got " + std::to_string(shard.count));
    if (a.out.empty()) bad_input("--shard: expected --out too: every shard needs a folder of its own");
  }
  const pfmc::FolderLock lock(out, g_command_line);
  if (a.dry_run) {
    // inputs.jsonl beside another campaign's runs would describe runs it does not hold.
    const fs::path runs_file = fs::path(out) / "runs.jsonl";
    if (fs::exists(runs_file) && fs::file_size(runs_file) > 0) {
      const json header = pfmc::read_runs_file(out, [](const json&) {}, [](const json&) {}).header;
      if (header["config_hash"] != pfmc::runs_header(c)["config_hash"])
        bad_input(runs_file.string() + ": holds the runs of another configuration; a dry run of this one needs another --out");
    }
    pfmc::dry_run_campaign(c, out, runs);
    std::printf("%s: sampled inputs of %llu runs x %zu cases -> %s/inputs.jsonl\n", c.name.c_str(),
                static_cast<unsigned long long>(runs), c.cases.size(), out.c_str());
    return kExitOk;
  }
  refuse_existing_runs(out, a.resume);
  pfmc::RunnerOptions opt;
  opt.threads = a.threads;
  opt.resume = a.resume;
  opt.runs = runs;
  opt.progress = a.progress || ::isatty(2);
  opt.run_timeout_s = run_timeout_s;
  opt.shard = shard;
  pfmc::ExecutionInfo ex;
  pfmc::RunnerResult res;
  json rep;
  if (shard.count > 0) {
    res = run_runner(c, out, opt, ex);
    return finish_shard(c.name, out, opt, runs, c.cases.size(), res, ex);
  }
  if (!c.stop.enabled) {
    res = run_runner(c, out, opt, ex);
    rep = pfmc::build_report(out, ex);
  } else {
    // Looks at fixed run counts: what is decided depends only on the records, so the runs
    // (and the stop) are the same for any thread count and any resume.
    json looks = json::array();
    std::uint64_t look = std::min(c.stop.min_runs, runs);
    double wall = 0.0;
    std::uint64_t simulated = 0, resumed = 0;
    bool first = true, met = false;
    std::string start;
    for (;;) {
      opt.runs = look;
      opt.resume = a.resume || !first;
      const pfmc::RunnerResult r = run_runner(c, out, opt, ex);
      if (first) resumed = r.runs_resumed, start = ex.start_time_utc;
      first = false;
      wall += r.wall_time_s;
      simulated += ex.runs_simulated;
      res = r;
      rep = pfmc::build_report(out, ex, look);  // this look's runs only, however many a resumed file holds
      const json half = pfmc::stop_half_widths(rep, c.stop);
      met = pfmc::stop_met(half, c.stop);
      looks.push_back({{"runs", look}, {"half_width", half}, {"met", met}});
      if (met || look >= runs) break;
      look = std::min(look + c.stop.look_every, runs);
    }
    res.runs_resumed = resumed;
    res.wall_time_s = wall;
    ex.start_time_utc = start;
    ex.wall_time_s = wall;
    ex.runs_simulated = simulated;
    const json stopping = {{"rule", c.resolved["stop_when"]},
                           {"looks", looks},
                           {"runs", look},
                           {"configured_runs", runs},
                           {"stopped_early", met && look < runs},
                           {"target_met", met}};
    write_atomic(fs::path(out) / "stopping.json", stopping.dump(2) + "\n");
    rep = pfmc::build_report(out, ex, look);
  }
  // A resume that found nothing to do: the last execution that ran still describes the runs.
  if (ex.runs_simulated == 0) keep_old_execution(out, rep);
  return finish_campaign(c, out, rep, res, a.figures);
}

/// The end of a campaign, run or merged: report, figures, the one line, the failure budget.
int finish_campaign(const pfmc::Campaign& c, const std::string& out, const json& rep, const pfmc::RunnerResult& res,
                    bool figures) {
  stop_if_signalled(out);
  if (rep.contains("torn_last_line"))
    std::fprintf(stderr, "note: %s/runs.jsonl ends in an incomplete line; the report leaves it out\n", out.c_str());
  pfmc::write_report(out, rep);
  write_schema(out);
  if (figures) {
    make_figures("campaign", out);
    pfmc::write_report(out, rep);  // report.md now links the figures
  }
  const auto [failures, total] = pfmc::failure_count(rep);
  const double rate = total ? static_cast<double>(failures) / static_cast<double>(total) : 0.0;
  std::printf("%s: %llu runs x %zu cases (%llu resumed), %lld failures (%.2f %%), %.1f s -> %s/report.md\n", c.name.c_str(),
              static_cast<unsigned long long>(res.runs_done), c.cases.size(), static_cast<unsigned long long>(res.runs_resumed),
              static_cast<long long>(failures), 100.0 * rate, res.wall_time_s, out.c_str());
  if (rate > c.max_failure_rate) {
    std::fprintf(stderr, "failure rate %.4f exceeds max_failure_rate %.4f\n", rate, c.max_failure_rate);
    return kExitFailureBudget;
  }
  return kExitOk;
}

/// Writes a run folder: trajectory.csv, summary.json (one shape for simulate
/// and replay, pfmc::run_summary) and schema.json.
void write_run_folder(const fs::path& out, CsvTrajectory& traj, const json& summary) {
  traj.commit();
  write_atomic(out / "summary.json", summary.dump(2) + "\n");
  write_schema(out);
}

int cmd_replay(const std::string& dir, const std::string& run_text, const std::string& case_name, const std::string& out_arg) {
  const fs::path cfile = fs::path(dir) / "campaign.json";
  if (!fs::exists(cfile)) bad_input(cfile.string() + ": not found (is " + dir + " a campaign output directory?)");
  const pfmc::Campaign c = pfmc::parse_campaign(pfmc::read_json_file(cfile.string()), cfile.string(), dir);
  // Any run the campaign defines: its configured count, or more if --runs extended it.
  std::uint64_t runs = c.runs;
  if (fs::exists(fs::path(dir) / "runs.jsonl")) {
    const pfmc::RunsFileSummary f = pfmc::read_runs_file(dir, [](const json&) {}, [](const json&) {});
    runs = std::max(runs, f.first_run + f.complete_runs);  // a shard's runs start at its first
  }
  const std::uint64_t run = parse_count("--run", run_text, 0, runs - 1);
  std::size_t k = 0;
  if (!case_name.empty()) {
    while (k < c.cases.size() && c.cases[k].name != case_name) ++k;
    if (k == c.cases.size()) {
      std::string names;
      for (const auto& cc : c.cases) names += " " + cc.name;
      bad_input("--case: expected one of" + names + ", got \"" + case_name + "\"");
    }
  }
  const std::string out = out_arg.empty() ? (fs::path(dir) / ("replay_" + c.cases[k].name + "_" + std::to_string(run))).string() : out_arg;
  const pfmc::FolderLock lock(out, g_command_line);
  CsvTrajectory traj(out);
  const json rec = pfmc::simulate_record(c, run, k, &traj);
  pfmc::SummarySource src{"replay", cfile.string(), pfmc::case_scenario_json(c, k),
                          pfmc::runs_header(c)["config_hash"].get<std::string>(), c.seed};
  write_run_folder(out, traj, pfmc::run_summary(rec, src));
  std::printf("replayed run %llu of case %s: %s -> %s\n", static_cast<unsigned long long>(run), c.cases[k].name.c_str(),
              rec["status"].get<std::string>().c_str(), out.c_str());
  return kExitOk;
}

int cmd_simulate(const std::string& file, const std::string& gusts, std::uint64_t seed, const std::string& out_dir) {
  require_kind(file, "simulate", "scenario");
  json cfg = pfmc::read_json_file(file);
  pfmc::Scenario sc = pfmc::parse_scenario(cfg, file);
  if (!gusts.empty()) {
    if (!pfmc::is_gust_level(gusts)) bad_input("--gusts: expected one of none, mild, strong, got \"" + gusts + "\"");
    if (sc.gusts.model == pfmc::GustModelKind::none && gusts != "none") sc.gusts.model = pfmc::GustModelKind::paper;
    pfmc::apply_gust_level(sc.gusts, gusts);
    cfg["wind"]["gusts"]["level"] = gusts;
    if (!cfg["wind"]["gusts"].contains("model")) cfg["wind"]["gusts"]["model"] = "paper";
  }
  const pfmc::FolderLock lock(out_dir, g_command_line);

  const pfmc::RunInputs inputs = pfmc::nominal_inputs(sc, seed);
  CsvTrajectory traj(out_dir);
  const pfmc::RunResult r = pfmc::simulate(sc, inputs, &traj, pfmc::step_isa());
  // Run 0 of the case "nominal": the scenario's own inputs, no dispersion.
  const json rec = pfmc::run_record(r, 0, "nominal", sc.gusts, inputs, pfmc::nominal_draws(sc));
  const pfmc::SummarySource src{"simulate", file, cfg, pfmc::config_hash(cfg), seed};
  write_run_folder(out_dir, traj, pfmc::run_summary(rec, src));
  const double mean_error = pfmc::metric_value(*pfmc::find_record_field("landing_error_mean_m"), rec);
  std::printf("%s: %s, flight %.1f s, min separation %.2f m, collisions %d, landing error mean %.1f m -> %s\n",
              sc.name.c_str(), pfmc::status_name(r.status), r.flight_time_s, r.min_separation_m, r.collision_events,
              std::isnan(mean_error) ? 0.0 : mean_error, out_dir.c_str());
  return kExitOk;
}

/// Runs analysis/plots.py (Debian's python3 with matplotlib) on a directory,
/// without a shell. Figures are optional: no interpreter with matplotlib is
/// said clearly and skipped; a script that fails is an Error (exit 1) naming
/// the command and how it ended.
void make_figures(const std::string& mode, const std::string& target) {
  const fs::path script = fs::path(PFMC_SOURCE_DIR) / "analysis" / "plots.py";
  std::string python;
  for (const char* cand : {"/usr/bin/python3", "python3"})
    if (pfmc::app::run_process({cand, "-c", "import matplotlib"}, true).ok()) {
      python = cand;
      break;
    }
  if (python.empty()) {
    std::fprintf(stderr, "figures skipped: no python3 with matplotlib (install python3-matplotlib; scripts/setup.sh does)\n");
    return;
  }
  if (!fs::exists(script)) {
    std::fprintf(stderr, "figures skipped: %s not found\n", script.string().c_str());
    return;
  }
  const std::vector<std::string> argv = {python, script.string(), mode, target};
  const pfmc::app::ProcessStatus st = pfmc::app::run_process(argv, false);
  if (!st.ok())
    throw pfmc::Error(pfmc::ErrorKind::runtime, "figures: `" + pfmc::app::command_line(argv) + "` " + st.describe());
}

int cmd_report(const std::string& dir, bool figures) {
  const bool campaign_dir = fs::exists(fs::path(dir) / "runs.jsonl"), run_dir = fs::exists(fs::path(dir) / "trajectory.csv"),
             compare_dir = fs::exists(fs::path(dir) / "comparison.json");
  if (!fs::is_directory(dir)) bad_input(dir + ": expected an output folder, got " + (fs::exists(dir) ? "a file" : "nothing"));
  if (!campaign_dir && !run_dir && !compare_dir)
    bad_input(dir + ": expected an output folder of pfmc (runs.jsonl, trajectory.csv or comparison.json), found none of them");
  const pfmc::FolderLock lock(dir, g_command_line);
  if (campaign_dir) {
    pfmc::ExecutionInfo ex;  // a report rebuilt later has no execution of its own
    json rep = pfmc::build_report(dir, ex);
    if (rep.contains("torn_last_line"))
      std::fprintf(stderr, "note: %s/runs.jsonl ends in an incomplete line (a killed campaign); the report leaves it out\n",
                   dir.c_str());
    keep_old_execution(dir, rep);
    pfmc::write_report(dir, rep);
    write_schema(dir);
    if (figures) make_figures("campaign", dir);
    pfmc::write_report(dir, rep);
  }
  if (run_dir || compare_dir) write_schema(dir);  // a folder written before schema.json existed
  if (figures && run_dir) make_figures("run", dir);
  if (figures && compare_dir) make_figures("compare", (fs::path(dir) / "comparison.json").string());
  std::printf("report: %s\n", dir.c_str());
  return kExitOk;
}

int cmd_compare(const std::vector<std::string>& dirs, const std::string& out_arg, double alpha, const std::string& only_case,
                const std::vector<std::string>& primary, bool figures) {
  if (!(alpha > 0.0 && alpha < 1.0)) {
    std::ostringstream a;
    a << alpha;
    bad_input("--alpha: expected a number in (0, 1), got " + a.str());
  }
  std::vector<pfmc::Setting> settings;
  for (const std::string& d : dirs) {
    std::vector<pfmc::Setting> s = pfmc::load_settings(d, only_case);
    for (pfmc::Setting& x : s) {
      if (dirs.size() > 1) {
        fs::path p = fs::path(d).lexically_normal();
        if (p.filename().empty()) p = p.parent_path();  // "dir/" names dir
        x.label = p.string();
        x.label += ':';
        x.label += x.case_name;
      }
      settings.push_back(std::move(x));
    }
  }
  if (settings.size() < 2)
    bad_input("compare needs at least two settings (cases or directories), got " + std::to_string(settings.size()));
  pfmc::CompareOptions opt;
  opt.alpha = alpha;
  opt.primary = primary;
  const json cmp = pfmc::compare_settings(settings, opt);
  const std::string out = out_arg.empty() ? "reports/compare" : out_arg;
  const pfmc::FolderLock lock(out, g_command_line);
  write_atomic(fs::path(out) / "comparison.json", cmp.dump(2) + "\n");
  write_atomic(fs::path(out) / "comparison.md", pfmc::comparison_markdown(cmp));
  write_schema(out);
  if (figures) make_figures("compare", (fs::path(out) / "comparison.json").string());
  for (const json& c : cmp["comparisons"])
    std::printf("%s vs %s: %s\n", c["other"].get<std::string>().c_str(), c["baseline"].get<std::string>().c_str(),
                c["paired"].get<bool>() ? "paired" : "unpaired");
  std::printf("-> %s/comparison.md\n", out.c_str());
  return kExitOk;
}

int cmd_export(const std::string& dir, const std::string& out_arg) {
  const std::string out = out_arg.empty() ? (fs::path(dir) / "tables").string() : out_arg;
  // The input is read first: a mistyped folder gets an error, not a new tables/ folder.
  pfmc::refuse_shard(pfmc::read_runs_file(dir, [](const json&) {}, [](const json&) {}).header, dir);
  const pfmc::FolderLock lock(out, g_command_line);
  const pfmc::ExportResult r = pfmc::export_tables(dir, out);
  std::printf("%s: %zu rows x %zu columns\n%s: %zu rows x %zu columns\n", r.runs_csv.c_str(), r.runs_rows, r.runs_columns,
              r.parafoils_csv.c_str(), r.parafoil_rows, r.parafoil_columns);
  return kExitOk;
}

/// A sweep's settings against its baseline, with the objective's endpoints as the primary family.
struct SweepOutcome {
  json report, comparison, ranking, verdict;
};

SweepOutcome rank_sweep(const std::string& out, const std::vector<pfmc::Objective>& objective, const pfmc::ExecutionInfo& ex) {
  SweepOutcome o;
  o.report = pfmc::build_report(out, ex);
  pfmc::write_report(out, o.report);
  write_schema(out);
  const std::vector<pfmc::Setting> settings = pfmc::load_settings(out, "");
  pfmc::CompareOptions copt;
  copt.primary = pfmc::objective_endpoints(objective);
  o.comparison = pfmc::compare_settings(settings, copt);
  write_atomic(fs::path(out) / "comparison.json", o.comparison.dump(2) + "\n");
  write_atomic(fs::path(out) / "comparison.md", pfmc::comparison_markdown(o.comparison));
  o.ranking = pfmc::sweep_ranking(objective, o.report, settings);
  o.verdict = pfmc::sweep_verdict(objective, o.ranking, o.comparison);
  return o;
}

int finish_sweep(const pfmc::Sweep& sw, const std::string& file, const std::string& out, const pfmc::ExecutionInfo& ex,
                 std::uint64_t runs_done, std::uint64_t confirm_runs, const pfmc::RunnerOptions& opt, bool figures);

int cmd_sweep(const std::string& file, int threads, const std::string& out_arg, bool resume, bool figures,
              std::uint64_t confirm_runs, bool force, double run_timeout_s, const pfmc::Shard& shard) {
  check_threads(threads);
  require_kind(file, "sweep", "sweep");
  const pfmc::Sweep sw = pfmc::load_sweep(file);
  if (shard.count > 0) {
    if (confirm_runs > 0) bad_input("--shard: --confirm runs after the merge: `pfmc sweep SWEEP --out MERGED --resume --confirm N`");
    if (shard.count > sw.campaign.runs)
      bad_input("--shard: expected at most " + std::to_string(sw.campaign.runs) + " shards (one run each), got " +
                std::to_string(shard.count));
    if (out_arg.empty()) bad_input("--shard: expected --out too: every shard needs a folder of its own");
  }
  if (sw.campaign.cases.size() > pfmc::kMaxSweepSettings + 1 && !force)
    bad_input(file + ": /grid: expected at most " + std::to_string(pfmc::kMaxSweepSettings) + " settings without --force, got " +
              std::to_string(sw.campaign.cases.size() - 1) + " (each setting flies every run; pass --force to run them all)");
  const std::string out = out_arg.empty() ? "reports/" + sw.name : out_arg;
  const pfmc::FolderLock lock(out, g_command_line);
  refuse_existing_runs(out, resume);
  const fs::path confirm_dir = fs::path(out) / "confirm";
  std::optional<pfmc::FolderLock> confirm_lock;  // a folder of its own, which `pfmc report` may be pointed at
  if (confirm_runs > 0) confirm_lock.emplace(confirm_dir.string(), g_command_line);
  if (confirm_runs > 0) refuse_existing_runs(confirm_dir.string(), resume);
  pfmc::RunnerOptions opt;
  opt.threads = threads;
  opt.resume = resume;
  opt.progress = ::isatty(2);
  opt.run_timeout_s = run_timeout_s;
  opt.shard = shard;
  pfmc::ExecutionInfo ex;
  // Before the runs, beside campaign.json: a folder killed at any moment says it is a sweep's.
  write_atomic(fs::path(out) / "sweep.json", sw.resolved.dump(2) + "\n");
  const pfmc::RunnerResult res = run_runner(sw.campaign, out, opt, ex);
  if (shard.count > 0) return finish_shard(sw.name, out, opt, sw.campaign.runs, sw.campaign.cases.size(), res, ex);
  return finish_sweep(sw, file, out, ex, res.runs_done, confirm_runs, opt, figures);
}

/// The end of a sweep, run or merged: report, comparison, ranking, the confirmation runs, figures.
int finish_sweep(const pfmc::Sweep& sw, const std::string& file, const std::string& out, const pfmc::ExecutionInfo& ex,
                 std::uint64_t runs_done, std::uint64_t confirm_runs, const pfmc::RunnerOptions& opt, bool figures) {
  const fs::path confirm_dir = fs::path(out) / "confirm";
  const SweepOutcome main_result = rank_sweep(out, sw.objective, ex);
  json confirmation = nullptr;
  if (confirm_runs > 0) {
    // The leading settings (those that beat the baseline, else the top of the ranking), at most
    // three, fly fresh runs with the baseline: a winner picked from many noisy estimates is
    // optimistic, and only new runs say whether its lead holds.
    std::vector<std::string> leading;
    for (const json& b : main_result.verdict["beats_baseline"])
      if (leading.size() < 3) leading.push_back(b.get<std::string>());
    if (leading.empty())
      for (const json& r : main_result.ranking)
        if (leading.size() < 3 && r["setting"] != sw.campaign.cases[0].name) leading.push_back(r["setting"].get<std::string>());
    json c = sw.campaign.resolved;
    const std::uint64_t seed = sw.campaign.seed + 1;
    c["seed"] = seed;
    c["runs"] = confirm_runs;
    c["name"] = sw.name + "_confirm";
    json cases = json::array();
    for (const json& k : sw.campaign.resolved["cases"])
      if (k["name"] == sw.campaign.cases[0].name || std::find(leading.begin(), leading.end(), k["name"].get<std::string>()) != leading.end())
        cases.push_back(k);
    c["cases"] = cases;
    const pfmc::Campaign camp = pfmc::parse_campaign(c, file + " (confirmation)", fs::path(file).parent_path().string());
    pfmc::ExecutionInfo cex;
    run_runner(camp, confirm_dir.string(), opt, cex);
    const SweepOutcome conf = rank_sweep(confirm_dir.string(), sw.objective, cex);
    json names = json::array();
    for (const json& k : cases) names.push_back(k["name"]);
    const std::string stmt = conf.verdict["best"].is_null()
                                 ? "Not confirmed: on the fresh runs no leading setting beat the baseline."
                                 : "Confirmed on fresh runs: " + conf.verdict["best"].get<std::string>() + " beats the baseline.";
    confirmation = {{"dir", "confirm"}, {"seed", seed}, {"runs", confirm_runs}, {"settings", names},
                    {"best", conf.verdict["best"]}, {"beats_baseline", conf.verdict["beats_baseline"]},
                    {"statement", stmt}, {"ranking", conf.ranking}};
    write_atomic(confirm_dir / "ranking.json", pfmc::ranking_json(conf.ranking, conf.verdict).dump(2) + "\n");
  }
  write_atomic(fs::path(out) / "ranking.json",
               pfmc::ranking_json(main_result.ranking, main_result.verdict, confirmation).dump(2) + "\n");
  write_atomic(fs::path(out) / "sweep.md",
               pfmc::sweep_markdown(sw.name, sw.campaign.cases.size(), runs_done, sw.objective, main_result.ranking,
                                    main_result.verdict, main_result.comparison, confirmation));
  stop_if_signalled(out);
  if (figures) {
    make_figures("campaign", out);
    make_figures("compare", (fs::path(out) / "comparison.json").string());
    pfmc::write_report(out, main_result.report);  // report.md now links the figures
  }
  std::printf("%s: %zu settings x %llu runs. %s\n", sw.name.c_str(), sw.campaign.cases.size(),
              static_cast<unsigned long long>(runs_done), main_result.verdict["statement"].get<std::string>().c_str());
  if (!confirmation.is_null()) std::printf("%s\n", confirmation["statement"].get<std::string>().c_str());
  std::printf("-> %s/sweep.md\n", out.c_str());
  return kExitOk;
}
/// The merged report's execution: the shards' together (their shard.json), so that
/// runs_simulated and the throughput count every shard's runs; wall_time_s is their sum.
pfmc::ExecutionInfo merged_execution(const pfmc::MergeResult& m) {
  pfmc::ExecutionInfo ex;
  for (const pfmc::MergedShard& s : m.shards) {
    try {
      const json j = pfmc::read_json_file((fs::path(s.dir) / "shard.json").string());
      const json e = j.value("execution", json::object());
      ex.threads = std::max(ex.threads, e.value("threads", 0));
      ex.wall_time_s += e.value("wall_time_s", 0.0);
      ex.runs_simulated += e.value("runs_simulated", std::uint64_t{0});
      const std::string start = e.value("start_time_utc", std::string());
      if (!start.empty() && (ex.start_time_utc.empty() || start < ex.start_time_utc)) ex.start_time_utc = start;
      if (ex.step_loop_isa.empty()) ex.step_loop_isa = e.value("step_loop_isa", std::string());
      ex.run_timeout_s = std::max(ex.run_timeout_s, e.value("run_timeout_s", 0.0));
      ex.ranks = std::max(ex.ranks, e.value("mpi_ranks", 1));
    } catch (const std::exception&) {
      // shard.json is for the execution figures only; the records have been checked
    }
  }
  return ex;
}

int cmd_merge(const std::vector<std::string>& dirs, const std::string& out, bool figures) {
  std::optional<pfmc::FolderLock> lock;
  const pfmc::MergeResult m = pfmc::merge_shards(dirs, out, g_command_line, [&] { lock.emplace(out, g_command_line); });
  const std::size_t nc = m.header["cases"].size();
  std::printf("merge: %zu shards of %s, %llu runs x %zu cases, each run once%s:\n", m.shards.size(),
              m.header["campaign"].get<std::string>().c_str(), static_cast<unsigned long long>(m.runs), nc,
              m.rerun ? " (runs.jsonl was merged already: finishing)" : "");
  for (const pfmc::MergedShard& s : m.shards)
    std::printf("  shard %llu/%llu  runs %llu to %llu  %s\n", static_cast<unsigned long long>(s.index),
                static_cast<unsigned long long>(s.count), static_cast<unsigned long long>(s.first_run),
                static_cast<unsigned long long>(s.end_run - 1), s.dir.c_str());
  std::printf("  config hash %s, seed %s, model %s\n", m.header["config_hash"].get<std::string>().c_str(),
              m.header["seed"].dump().c_str(), m.header["provenance"]["model_hash"].get<std::string>().c_str());
  const pfmc::ExecutionInfo ex = merged_execution(m);
  if (m.sweep) {
    const std::string sweep_file = (fs::path(out) / "sweep.json").string();
    const pfmc::Sweep sw = pfmc::read_resolved_sweep(sweep_file, (fs::path(out) / "campaign.json").string());
    return finish_sweep(sw, sweep_file, out, ex, m.runs, 0, pfmc::RunnerOptions{}, figures);
  }
  const std::string cfile = (fs::path(out) / "campaign.json").string();
  const pfmc::Campaign c = pfmc::parse_campaign(pfmc::read_json_file(cfile), cfile, out);
  pfmc::RunnerResult res;
  res.runs_done = m.runs;
  res.wall_time_s = ex.wall_time_s;
  return finish_campaign(c, out, pfmc::build_report(out, ex), res, figures);
}

/// The verb closest to a mistyped one (edit distance at most 3), or "".
std::string nearest_word(const std::string& w, const std::vector<std::string>& words) {
  std::string best;
  std::size_t best_d = 4;
  for (const std::string& c : words) {
    std::vector<std::size_t> row(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= w.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (w[i - 1] == c[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    if (row[c.size()] < best_d) best_d = row[c.size()], best = c;
  }
  return best;
}

/// The command that was run, with --resume added if it was not there.
std::string resume_command() {
  return g_command_line.find(" --resume") == std::string::npos ? g_command_line + " --resume" : g_command_line;
}
}  // namespace

/// PFMC_SIMD=generic|avx2|avx512 asks for a narrower instruction set of the
/// step loop's vector stages than the widest this processor runs (for
/// checking that records do not depend on it); one it cannot run is ignored.
/// False, with the message, for a value that names no set.
bool apply_simd_request() {
  if (const char* want = std::getenv("PFMC_SIMD"); want && *want) {
    pfmc::lanes::Isa isa;
    if (!pfmc::lanes::parse_isa(want, isa)) {
      std::cerr << "error: PFMC_SIMD: expected generic, avx2 or avx512, got \"" << want << "\"\n";
      return false;
    }
    if (pfmc::lanes::kernels_for(isa)) pfmc::set_step_isa(isa);
  }
  return true;
}

int run_main(int argc, char** argv) {
  CLI::App app{"pfmc: Monte Carlo wind-robustness studies of multi-parafoil formations", "pfmc"};
  app.require_subcommand(1);
  {
    const json prov = pfmc::static_provenance();
    app.set_version_flag("--version", "pfmc " + prov["pfmc_version"].get<std::string>() + " (commit " +
                                          prov["git_commit"].get<std::string>() + ", model " +
                                          prov["model_hash"].get<std::string>() + ", step loop " +
                                          pfmc::lanes::isa_name(pfmc::lanes::kernels(pfmc::step_isa()).isa) + ", " +
#ifdef PFMC_HAVE_MPI
                                          "MPI runner: " + pfmc::mpi::library_version() +
#else
                                          "no MPI runner" +
#endif
                                          ")");
  }

  std::string validate_file;
  auto* validate = app.add_subcommand("validate", "check a scenario, campaign or sweep file; exit 0 or 2");
  validate->add_option("file", validate_file, "scenario JSON")->required();

  std::string sim_file, sim_gusts, sim_out = "reports/simulate";
  std::string sim_seed = "1";
  auto* sim = app.add_subcommand("simulate", "simulate one run, write trajectory.csv and summary.json");
  sim->add_option("scenario", sim_file, "scenario JSON")->required();
  sim->add_option("--gusts", sim_gusts, "gust level: none, mild or strong (default: the file's)");
  sim->add_option("--seed", sim_seed, "seed of the gust streams");
  sim->add_option("--out", sim_out, "output directory");

  CampaignArgs camp;
  auto* campaign = app.add_subcommand("campaign", "run a Monte Carlo campaign: runs.jsonl, report.json, report.md");
  campaign->add_option("campaign", camp.file, "campaign JSON")->required();
  campaign->add_option("--threads", camp.threads, "worker threads (0: all cores, 1: the serial reference path)");
  campaign->add_option("--runs", camp.runs_text, "number of runs, 1 to 10^7 (default: the file's)");
  campaign->add_option("--out", camp.out, "output directory (default: reports/<campaign name>)");
  campaign->add_flag("--resume", camp.resume, "continue a killed campaign in --out");
  campaign->add_flag("--dry-run", camp.dry_run, "write the sampled inputs to inputs.jsonl, simulate nothing");
  campaign->add_flag("--progress", camp.progress, "progress on stderr even when it is not a terminal");
  const char* watchdog_help =
      "stop a simulation still flying after S seconds of wall-clock time, as status watchdog (off by default: "
      "records then depend on the machine)";
  campaign->add_option("--run-timeout-s", camp.run_timeout_text, watchdog_help);
  const char* shard_help =
      "run only shard I of N (I from 0): the contiguous runs [I*T/N, (I+1)*T/N) of the T runs, with their seeds in the "
      "whole campaign; join the shards with `pfmc merge`";
  campaign->add_option("--shard", camp.shard_text, shard_help);
  bool no_figures = false;
  campaign->add_flag("--no-figures", no_figures, "skip the matplotlib figures");

  std::string rep_dir;
  auto* report = app.add_subcommand("report", "rebuild report.md and the figures of a campaign, compare or run directory");
  report->add_option("dir", rep_dir, "output directory")->required();
  report->add_flag("--no-figures", no_figures, "skip the matplotlib figures");

  std::vector<std::string> cmp_dirs, cmp_primary;
  std::string cmp_out, cmp_case;
  double cmp_alpha = 0.05;
  auto* compare = app.add_subcommand("compare", "compare settings: every case of every DIR against the first");
  compare->add_option("dirs", cmp_dirs, "campaign output directories")->required();
  compare->add_option("--out", cmp_out, "output directory (default: reports/compare)");
  compare->add_option("--alpha", cmp_alpha, "significance level (default 0.05)");
  compare->add_option("--case", cmp_case, "only this case of each directory");
  compare->add_option("--primary", cmp_primary,
                      "primary endpoints (metric or event names, comma-separated): the family of the multiplicity "
                      "control; the rest are exploratory (default: the campaign's primary_endpoints, else all)")
      ->delimiter(',');
  compare->add_flag("--no-figures", no_figures, "skip the matplotlib figures");

  std::string sw_file, sw_out;
  int sw_threads = 0;
  std::string sw_confirm;
  bool sw_resume = false, sw_force = false;
  auto* sweep = app.add_subcommand("sweep", "run a grid of gain settings on the same dispersed runs, compare and rank them");
  sweep->add_option("sweep", sw_file, "sweep JSON")->required();
  sweep->add_option("--threads", sw_threads, "worker threads (0: all cores)");
  sweep->add_option("--out", sw_out, "output directory (default: reports/<sweep name>)");
  sweep->add_flag("--resume", sw_resume, "continue a killed sweep in --out");
  sweep->add_flag("--force", sw_force, "run a grid of more settings than pfmc::kMaxSweepSettings");
  std::string sw_run_timeout, sw_shard;
  sweep->add_option("--run-timeout-s", sw_run_timeout, watchdog_help);
  sweep->add_option("--shard", sw_shard, shard_help);

  std::vector<std::string> mg_dirs;
  std::string mg_out;
  auto* merge = app.add_subcommand("merge", "join the shard folders of a campaign or sweep into the folder one process writes");
  merge->add_option("dirs", mg_dirs, "the shards' output folders, in any order")->required();
  merge->add_option("--out", mg_out, "output folder of the merged campaign (new)")->required();
  merge->add_flag("--no-figures", no_figures, "skip the matplotlib figures");
  sweep->add_option("--confirm", sw_confirm,
                    "re-run the leading settings (at most three) and the baseline on N fresh runs (campaign seed + 1) "
                    "into OUT/confirm and report whether the lead holds");
  sweep->add_flag("--no-figures", no_figures, "skip the matplotlib figures");

  std::string rp_dir, rp_case, rp_out;
  std::string rp_run;
  auto* replay = app.add_subcommand("replay", "re-simulate one campaign run bit-exactly, with its trajectory");
  replay->add_option("dir", rp_dir, "campaign output directory")->required();
  replay->add_option("--run", rp_run, "run index")->required();
  replay->add_option("--case", rp_case, "case name (default: the first)");
  replay->add_option("--out", rp_out, "output directory (default: DIR/replay_<case>_<run>)");

  std::string ex_dir, ex_out;
  auto* exporter = app.add_subcommand("export", "write a campaign's runs as flat CSV tables (runs.csv, parafoils.csv) for pandas");
  exporter->add_option("dir", ex_dir, "campaign (or sweep) output directory")->required();
  exporter->add_option("--out", ex_out, "output directory (default: DIR/tables)");

  std::string schema_out;
  auto* schema = app.add_subcommand("schema", "print the record schema (schema.json: fields, units, summaries, events)");
  schema->add_option("--out", schema_out, "write it to this file instead of stdout");

  g_command_line = pfmc::app::command_line(std::vector<std::string>(argv, argv + argc));
  if (argc >= 2 && argv[1][0] != '-') {
    const std::string verb = argv[1];
    if (verb == "help") {
      std::cout << app.help();
      return kExitOk;
    }
    std::vector<std::string> verbs;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) verbs.push_back(sub->get_name());
    if (std::find(verbs.begin(), verbs.end(), verb) == verbs.end()) {
      std::cerr << "error: unknown command '" << verb << "'";
      const std::string near = nearest_word(verb, verbs);
      if (!near.empty()) std::cerr << "; did you mean '" << near << "'?";
      std::cerr << "\ncommands:";
      for (const std::string& v : verbs) std::cerr << " " << v;
      std::cerr << "\n";
      return kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  // Only the verbs that run campaigns stop on a signal between blocks; the others end at once, as by default.
  if (*campaign || *sweep) install_stop_handlers();
  try {
    if (*schema) return cmd_schema(schema_out);
    if (*validate) return cmd_validate(validate_file);
    if (*sim)
      return cmd_simulate(sim_file, sim_gusts, parse_count("--seed", sim_seed, 0, std::numeric_limits<std::uint64_t>::max()),
                          sim_out);
    camp.figures = !no_figures;
    if (*campaign) return cmd_campaign(camp);
    if (*report) return cmd_report(rep_dir, !no_figures);
    if (*compare) return cmd_compare(cmp_dirs, cmp_out, cmp_alpha, cmp_case, cmp_primary, !no_figures);
    if (*sweep)
      return cmd_sweep(sw_file, sw_threads, sw_out, sw_resume, !no_figures,
                       sw_confirm.empty() ? 0 : parse_count("--confirm", sw_confirm, 1, kMaxRuns), sw_force,
                       parse_run_timeout(sw_run_timeout), parse_shard(sw_shard));
    if (*merge) return cmd_merge(mg_dirs, mg_out, !no_figures);
    if (*replay) return cmd_replay(rp_dir, rp_run, rp_case, rp_out);
    if (*exporter) return cmd_export(ex_dir, ex_out);
  } catch (const Interrupted& i) {
    std::cerr << "\n" << (i.signal == SIGTERM ? "SIGTERM" : i.signal == SIGINT ? "SIGINT" : "signal " + std::to_string(i.signal))
              << ": stopped; every finished run is in " << i.out << "/runs.jsonl. To finish it:\n  " << resume_command() << "\n";
    // End by the signal itself, so that the shell or script that started pfmc sees it was interrupted.
    std::signal(i.signal, SIG_DFL);
    std::raise(i.signal);
    return kExitSignalBase + i.signal;
  } catch (const std::exception& e) {
    return report_error(e);
  }
  return kExitBadInput;
}

int main(int argc, char** argv) {
  if (!apply_simd_request()) return kExitBadInput;  // every rank: the serving ones simulate too
#ifdef PFMC_HAVE_MPI
  // Under mpirun, every rank but 0 serves rank 0's runner; rank 0 is the program.
  if (pfmc::mpi::launched_by_mpirun() && pfmc::mpi::init(argc, argv) != 0) return pfmc::mpi::serve();
  const int code = run_main(argc, argv);
  // A session cut short by an error leaves ranks waiting on rank 0: end them all.
  if (pfmc::mpi::session_open()) pfmc::mpi::abort(code);
  pfmc::mpi::finish();
  return code;
#else
  return run_main(argc, argv);
#endif
}
