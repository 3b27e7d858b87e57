// The run record in JSON (its fields: montecarlo/record_fields.hpp) and the provenance object
// every JSON output carries.
#pragma once

#include <cstdint>
#include <functional>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/simulate.hpp"

namespace pfmc {

/// The result part of a run record: every field of the table
/// (montecarlo/record_fields.hpp) that comes from the RunResult. NaN becomes null.
nlohmann::json record_json(const RunResult& r);

/// Where a summary.json comes from.
struct SummarySource {
  std::string verb;          ///< "simulate" or "replay"
  std::string file;          ///< the scenario file, or the campaign's DIR/campaign.json
  nlohmann::json scenario;   ///< the scenario JSON flown (with --gusts, or the case's patch, applied)
  std::string config_hash;   ///< simulate: of `scenario`; replay: the campaign's, as in its runs.jsonl header
  std::uint64_t seed = 0;    ///< seed of the gust streams: --seed, or the campaign seed
};

/// summary.json of one run, the same shape for `simulate` and `replay`
/// (docs/report-schema.md §6): the run record as runs.jsonl holds it, plus
/// "source" (verb, file, scenario, scenario_hash) and "provenance" (the
/// static fields, config_hash, campaign_seed).
nlohmann::json run_summary(const nlohmann::json& record, const SummarySource& source);

/// The temporary a whole-file write of `target` goes through: DIR/.NAME.pfmc-tmp.
/// The suffix is pfmc's own, so that the FolderLock can clear the ones a
/// killed writer left without touching anybody else's files.
std::filesystem::path temp_path_for(const std::filesystem::path& target);
inline constexpr const char* kTempSuffix = ".pfmc-tmp";

/// Writes `text` to `path` through temp_path_for(path), synced, renamed into place
/// and the folder synced: a reader, or the folder after a crash, has either
/// the old file or the whole new one. The caller holds the folder's
/// FolderLock. Throws Error (kind runtime) naming the file and the cause.
void write_file_atomic(const std::string& path, const std::string& text);

/// What read_runs_file found besides the records themselves.
struct RunsFileSummary {
  nlohmann::json header;            ///< the checked header line
  std::vector<std::string> cases;   ///< the header's case names, in record order
  std::uint64_t records = 0;        ///< complete record lines
  std::uint64_t complete_runs = 0;  ///< runs with a record for every case
  /// Bytes from the start of the file through the last complete run: what a
  /// resume keeps.
  std::uintmax_t complete_bytes = 0;
  bool torn_last_line = false;      ///< a last line without its newline (a running or killed campaign), ignored
  /// The runs the file may hold, [first_run, end_run): a shard's (header
  /// "shard"), else from 0 on without end.
  std::uint64_t first_run = 0;
  std::uint64_t end_run = std::numeric_limits<std::uint64_t>::max();
  bool sharded() const { return header.contains("shard"); }
};

/// Reads DIR/runs.jsonl, the one reader behind report, compare, export and
/// --resume, with one policy (docs/report-schema.md §2): `on_header` gets the
/// checked header line, then `on_record` each record in file order. A last
/// line without its newline is a record still being written: ignored and
/// flagged. Everything else is bad input (Error, kind bad_input) naming the
/// file, the line and the key: an empty file, a header without one of its
/// keys or with a key of the wrong type, a line that is not JSON, a record
/// of a case the header does not list, a record out of order (a duplicate or
/// a gap: records come in run order from the shard's first run, the
/// header's cases in turn; a run beyond the shard's), a record
/// without one of the table's fields or with one of the wrong type.
/// Throws Error (bad_input) when `header` (of DIR/runs.jsonl) is a shard's:
/// statistics over one shard's runs would pass for the campaign's.
void refuse_shard(const nlohmann::json& header, const std::string& dir);

RunsFileSummary read_runs_file(const std::string& dir, const std::function<void(const nlohmann::json&)>& on_header,
                               const std::function<void(const nlohmann::json&)>& on_record);

/// pfmc version and commit, compiler, Boost/TBB/Eigen versions. Holds no clock
/// fields, so files that must be byte-identical across runs can carry it.
nlohmann::json static_provenance();

}  // namespace pfmc
