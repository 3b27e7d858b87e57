// Campaigns: a base scenario, named cases that patch it, dispersions, a run
// count and a seed (docs/campaign.md §3). The runner simulates every (run, case) pair,
// in parallel with oneTBB or serially, and streams one JSON line per pair to
// runs.jsonl in run order, so a killed campaign resumes where it stopped.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scenario.hpp"
#include "core/simulate.hpp"
#include "montecarlo/dispersion.hpp"

namespace pfmc {

struct CampaignCase {
  std::string name;
  nlohmann::json patch;   ///< JSON merge patch (RFC 7386) over the base scenario
  Scenario scenario;      ///< the patched, validated scenario
  /// JSON merge patch over the campaign's dispersions (empty object: none),
  /// so that e.g. two mean-wind levels are paired cases of one campaign.
  nlohmann::json dispersions_patch = nlohmann::json::object();
  Dispersions dispersions;  ///< the campaign's dispersions with that patch: what this case's runs draw from
};

/// Stop a campaign once an estimate is precise enough (Chow & Robbins 1965):
/// at looks every `look_every` runs from `min_runs` on, stop at the first
/// where the 95 % interval of `statistic` has a half-width of at most
/// `half_width` in every case listed (all cases when empty). The interval is
/// the report's own; the fixed-width rule keeps its coverage as the width
/// shrinks, which tests/test_coverage.cpp checks.
struct StopRule {
  bool enabled = false;
  std::string statistic;        ///< an event name (its probability) or cep50_m / cep90_m
  double half_width = 0.0;      ///< probability, or m for a CEP
  std::uint64_t min_runs = 100, look_every = 100;
  std::vector<std::string> cases;
};

struct Campaign {
  std::string name = "campaign";
  std::string file;                 ///< where it was read from (labels messages)
  nlohmann::json base_scenario;     ///< the scenario JSON, inline
  Scenario base;                    ///< parsed base: sizes and the terrain-rejection geometry
  std::vector<CampaignCase> cases;
  Dispersions dispersions;
  nlohmann::json dispersions_json;  ///< as written, for the dispersion hash
  std::uint64_t runs = 0;
  std::uint64_t seed = 0;
  double max_failure_rate = 0.05;
  /// Metrics or events a comparison of this campaign's cases tests with
  /// family-wise control; the others are exploratory. Empty: all are tested.
  std::vector<std::string> primary_endpoints;
  StopRule stop;  ///< `stop_when`; it changes how many runs there are, never a record
  /// The whole campaign as one self-contained JSON document (scenario
  /// inlined): written beside the runs so that `replay` needs nothing else.
  nlohmann::json resolved;
};

/// A case's dispersions: the campaign's /dispersions with the case's patch
/// merged in. Like a JSON merge patch (null deletes, objects merge), except
/// that a distribution (an object with "dist") replaces the campaign's whole,
/// so {"dist": "uniform", …} over a normal leaves no stale "mean".
nlohmann::json merge_dispersions(const nlohmann::json& base, const nlohmann::json& patch);

/// Reads and validates a campaign file (a scenario path is relative to the
/// campaign file). Throws ConfigError listing every problem.
Campaign load_campaign(const std::string& path);
Campaign parse_campaign(const nlohmann::json& j, const std::string& file, const std::string& base_dir);

/// Hash of everything that decides the sampled inputs (seed, dispersions,
/// base scenario): equal hashes mean paired runs.
std::string dispersion_hash(const Campaign& c);

/// The instruction set every run of this process steps its vector stages on
/// (core/lanes.hpp); set once by the command line (PFMC_SIMD) before any run.
/// Records do not depend on it; it is there to check that they do not.
void set_step_isa(lanes::Isa isa);
lanes::Isa step_isa();

/// One simulated (run, case) pair as its runs.jsonl record.
/// `wall_clock_limit_s` > 0 arms the watchdog of simulate().
nlohmann::json simulate_record(const Campaign& c, std::uint64_t run, std::size_t case_index,
                               StepObserver* observer = nullptr, double wall_clock_limit_s = 0.0);

/// A run record as runs.jsonl holds it: the result fields (record_json), then
/// the run fields of the table (run, case, gusts, inputs).
nlohmann::json run_record(const RunResult& r, std::uint64_t run, const std::string& case_name, const GustParams& gusts,
                          const RunInputs& in, const RunDraws& draws);

/// The draws of a run without dispersions (every scale factor 1, no terrain
/// redraw): what `pfmc simulate` records as its inputs.
RunDraws nominal_draws(const Scenario& sc);

/// The scenario JSON case `case_index` flies: the base scenario with the case's patch.
nlohmann::json case_scenario_json(const Campaign& c, std::size_t case_index);

/// The sampled inputs of one (run, case) pair, as in runs.jsonl's "inputs".
nlohmann::json sampled_inputs(const Campaign& c, std::uint64_t run, std::size_t case_index);

/// Shard `index` of `count` of a campaign's T runs (0 ≤ index < count ≤ T):
/// the contiguous run indices [⌊index·T/count⌋, ⌊(index+1)·T/count⌋), each
/// with the seeds it has in the whole campaign. count 0: not sharded.
struct Shard {
  std::uint64_t index = 0;
  std::uint64_t count = 0;
};

/// [first, end) of the runs of `shard` out of `total` ({0, total} when not sharded).
std::pair<std::uint64_t, std::uint64_t> shard_runs(const Shard& shard, std::uint64_t total);

/// The runs header's "shard" object: index, count, runs (T), first_run, end_run.
nlohmann::json shard_json(const Shard& shard, std::uint64_t total);

struct RunnerOptions {
  int threads = 0;          ///< 0: all cores; 1: the serial reference path
  bool resume = false;
  bool progress = false;    ///< progress lines on stderr
  std::uint64_t runs = 0;   ///< 0: the campaign's run count
  /// Non-zero asks the runner to stop: it finishes the block in flight,
  /// writes it and returns with `interrupted` set (a signal handler sets it).
  const std::atomic<int>* stop_requested = nullptr;
  /// > 0: a (run, case) still flying after this much wall-clock time stops
  /// as status `watchdog` (simulate()). Off by default: it is the one
  /// setting that makes records depend on the machine.
  double run_timeout_s = 0.0;
  /// Run only this shard's runs (of `runs`, or the campaign's), into a runs
  /// file whose header carries a "shard" object; `pfmc merge` joins the shards.
  Shard shard;
};

struct RunnerResult {
  std::uint64_t runs_done = 0;      ///< runs present at the end (all cases; of the shard when sharded)
  std::uint64_t runs_resumed = 0;   ///< runs found in the file at start (likewise)
  std::uint64_t failures = 0;       ///< records whose status is not `landed`
  std::uint64_t records = 0;
  double wall_time_s = 0.0;
  bool interrupted = false;         ///< stopped by stop_requested before the last run
};

/// out_dir/runs.jsonl opened for a runner: the header written (through a
/// temporary name, synced) when the file is absent or empty, or, with
/// resume, checked against the campaign and cut after its last complete run;
/// campaign.json written. Records are appended in whole runs and synced.
class RunsFile {
 public:
  RunsFile(const Campaign& c, const std::string& out_dir, const RunnerOptions& opt);
  RunsFile(const RunsFile&) = delete;
  RunsFile& operator=(const RunsFile&) = delete;
  ~RunsFile();
  std::uint64_t first() const { return first_; }      ///< the first run of the file (of its shard)
  std::uint64_t end() const { return end_; }          ///< one past the last run to simulate
  std::uint64_t next() const { return next_; }        ///< the first run not yet in the file
  std::uint64_t resumed() const { return resumed_; }  ///< runs found at the start
  /// Appends the records of `runs` whole runs from next(), with one write loop and an fdatasync.
  void append(const std::string& records, std::uint64_t runs);

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t first_ = 0, end_ = 0, next_ = 0, resumed_ = 0;
};

/// The records of runs [begin, end), every case of each, as runs.jsonl lines
/// in run order then case order: in parallel with oneTBB, or in a plain loop
/// when opt.threads is 1. The same bytes either way.
std::string simulate_block(const Campaign& c, std::uint64_t begin, std::uint64_t end, const RunnerOptions& opt);

/// Runs the campaign into out_dir/runs.jsonl (header line, then one record
/// per run and case, in run order). The header reaches the disk (written
/// through a temporary name and synced) before the first run starts, and
/// every block of records is written and synced before the next begins, so
/// a folder killed at any moment resumes. With resume, checks the header
/// against this campaign, drops an incomplete last run and runs only what is
/// missing; the final bytes equal an uninterrupted run's. A resume of a
/// folder whose runs.jsonl is empty starts it afresh. Throws
/// Error (montecarlo/error.hpp) of kind bad_input for a resume that does not
/// match (or an existing file without resume), of kind runtime on I/O problems.
RunnerResult run_campaign(const Campaign& c, const std::string& out_dir, const RunnerOptions& opt);

/// Writes out_dir/inputs.jsonl: the sampled inputs of every run and case, no simulation.
void dry_run_campaign(const Campaign& c, const std::string& out_dir, std::uint64_t runs);

/// The header line of runs.jsonl. It holds no clock or thread fields and the
/// file's configured run count (not a --runs override), so the file is
/// byte-identical for any thread count and any split into resumed parts.
nlohmann::json runs_header(const Campaign& c);

}  // namespace pfmc
