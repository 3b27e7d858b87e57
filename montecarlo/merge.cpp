#include "montecarlo/merge.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "montecarlo/config.hpp"
#include "montecarlo/error.hpp"
#include "montecarlo/folder_lock.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/sweep.hpp"

namespace pfmc {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& what) { throw Error(ErrorKind::bad_input, what); }

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string run_span(std::uint64_t first, std::uint64_t end) {
  return end - first == 1 ? "run " + std::to_string(first)
                          : "runs " + std::to_string(first) + " to " + std::to_string(end - 1);
}

struct ShardFile {
  MergedShard shard;
  json header;                  ///< without "shard"
  std::uint64_t runs = 0;       ///< T, from the shard object
  std::uintmax_t header_bytes = 0, complete_bytes = 0;
  std::string campaign_json, sweep_json;
  bool has_sweep = false;
};

ShardFile read_shard(const std::string& dir) {
  ShardFile s;
  s.shard.dir = dir;
  const RunsFileSummary sum = read_runs_file(dir, [](const json&) {}, [](const json&) {});
  const std::string file = (fs::path(dir) / "runs.jsonl").string();
  if (!sum.sharded())
    fail(file + ": /shard: expected the runs file of one shard (`pfmc campaign ... --shard I/N`), got a campaign that was "
                "not sharded; merge takes only shard folders");
  const json& sh = sum.header["shard"];
  s.shard.index = sh["index"].get<std::uint64_t>();
  s.shard.count = sh["count"].get<std::uint64_t>();
  s.shard.first_run = sum.first_run;
  s.shard.end_run = sum.end_run;
  s.runs = sh["runs"].get<std::uint64_t>();
  const std::string name = "shard " + std::to_string(s.shard.index) + "/" + std::to_string(s.shard.count);
  if (sum.torn_last_line || sum.first_run + sum.complete_runs != sum.end_run)
    fail(dir + ": " + name + " is incomplete: it holds " +
         (sum.complete_runs == 0 ? std::string("no run") : run_span(sum.first_run, sum.first_run + sum.complete_runs)) + " of its " +
         run_span(sum.first_run, sum.end_run) + "; finish it with its own command and --resume, then merge");
  s.header = sum.header;
  s.header.erase("shard");
  s.complete_bytes = sum.complete_bytes;
  {
    std::ifstream f(file, std::ios::binary);
    std::string line;
    std::getline(f, line);
    s.header_bytes = line.size() + 1;
  }
  const fs::path cj = fs::path(dir) / "campaign.json";
  if (!fs::exists(cj)) fail(cj.string() + ": not found (a shard folder holds the campaign it ran)");
  s.campaign_json = read_bytes(cj);
  const fs::path sj = fs::path(dir) / "sweep.json";
  s.has_sweep = fs::exists(sj);
  if (s.has_sweep) s.sweep_json = read_bytes(sj);
  return s;
}

/// Appends bytes [from, to) of `src` to the open descriptor `fd`.
void copy_range(const fs::path& src, std::uintmax_t from, std::uintmax_t to, int fd, const std::string& out) {
  std::ifstream f(src, std::ios::binary);
  f.seekg(static_cast<std::streamoff>(from));
  std::vector<char> buf(1 << 20);
  std::uintmax_t left = to - from;
  while (left > 0) {
    const std::size_t want = static_cast<std::size_t>(std::min<std::uintmax_t>(left, buf.size()));
    if (!f.read(buf.data(), static_cast<std::streamsize>(want))) fail(src.string() + ": changed while it was merged");
    std::size_t done = 0;
    while (done < want) {
      const ssize_t w = ::write(fd, buf.data() + done, want - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) throw Error(ErrorKind::runtime, "cannot write " + out + ": " + std::strerror(errno));
      done += static_cast<std::size_t>(w);
    }
    left -= want;
  }
}

/// The header keys that must agree across shards: all but the shard and the
/// build's provenance, of which only the model hash (the simulation code) counts.
json comparable(const json& header) {
  json h = header;
  h.erase("provenance");
  h["model_hash"] = header["provenance"]["model_hash"];
  return h;
}

/// Whether `file` holds exactly `header_line` and then each shard's records, in order.
bool holds_merge(const fs::path& file, const std::string& header_line, const std::vector<const ShardFile*>& order) {
  std::uintmax_t want = header_line.size();
  for (const ShardFile* s : order) want += s->complete_bytes - s->header_bytes;
  if (fs::file_size(file) != want) return false;
  std::ifstream f(file, std::ios::binary);
  std::string got(header_line.size(), '\0');
  if (!f.read(got.data(), static_cast<std::streamsize>(got.size())) || got != header_line) return false;
  std::vector<char> a(1 << 20), b(1 << 20);
  for (const ShardFile* s : order) {
    std::ifstream in(fs::path(s->shard.dir) / "runs.jsonl", std::ios::binary);
    in.seekg(static_cast<std::streamoff>(s->header_bytes));
    for (std::uintmax_t left = s->complete_bytes - s->header_bytes; left > 0;) {
      const auto n = static_cast<std::streamsize>(std::min<std::uintmax_t>(left, a.size()));
      if (!in.read(a.data(), n) || !f.read(b.data(), n) || std::memcmp(a.data(), b.data(), static_cast<std::size_t>(n)) != 0)
        return false;
      left -= static_cast<std::uintmax_t>(n);
    }
  }
  return true;
}

}  // namespace

MergeResult merge_shards(const std::vector<std::string>& dirs, const std::string& out_dir, const std::string& command,
                         const std::function<void()>& lock_out) {
  if (dirs.empty()) fail("merge: expected the folders of the shards, got none");
  const fs::path out_file = fs::path(out_dir) / "runs.jsonl";
  std::error_code ec;
  for (std::size_t k = 0; k < dirs.size(); ++k) {
    if (!fs::is_directory(dirs[k])) fail(dirs[k] + ": not found (expected the output folder of a shard)");
    if (fs::equivalent(dirs[k], out_dir, ec)) fail(dirs[k] + ": is the --out of the merge as well as a shard; merge into a new --out");
    for (std::size_t j = 0; j < k; ++j)
      if (fs::equivalent(dirs[k], dirs[j], ec)) fail(dirs[k] + ": given twice (as " + dirs[j] + " too)");
  }
  // One shard at a time, each locked while it is read (a shard still running
  // holds its lock): a merge of thousands of shards holds one descriptor, not thousands.
  std::vector<ShardFile> shards;
  shards.reserve(dirs.size());
  for (const std::string& d : dirs) {
    const FolderLock lock(d, command);
    ShardFile s = read_shard(d);
    if (!shards.empty()) {
      const ShardFile& ref = shards.front();
      const json diff = json::diff(comparable(ref.header), comparable(s.header));
      if (!diff.empty()) {
        const std::string key = diff[0]["path"].get<std::string>();
        const json::json_pointer p(key);
        const auto show = [&](const json& h) { return h.contains(p) ? h.at(p).dump() : std::string("nothing"); };
        fail(s.shard.dir + ": is not a shard of the campaign in " + ref.shard.dir + ": runs header " +
             (key == "/model_hash" ? "/provenance/model_hash" : key) + " is " + show(comparable(s.header)) + " here and " +
             show(comparable(ref.header)) + " there" +
             (key == "/model_hash" ? " (shards simulated by two versions of the simulation code)" : " (a foreign shard)"));
      }
      if (s.runs != ref.runs)
        fail(s.shard.dir + ": /shard/runs: " + std::to_string(s.runs) + " runs here and " + std::to_string(ref.runs) + " in " +
             ref.shard.dir + " (every shard must be started with the same --runs)");
      if (s.campaign_json != ref.campaign_json)
        fail(s.shard.dir + "/campaign.json: differs from " + ref.shard.dir + "/campaign.json (a foreign shard)");
      if (s.has_sweep != ref.has_sweep || s.sweep_json != ref.sweep_json)
        fail(s.shard.dir + "/sweep.json: " + std::string(s.has_sweep ? "differs from" : "missing, unlike") + " " + ref.shard.dir +
             "/sweep.json (shards of one sweep all hold the same sweep.json)");
      s.campaign_json.clear();
      s.sweep_json.clear();
    }
    shards.push_back(std::move(s));
  }
  const ShardFile& ref = shards.front();
  std::vector<const ShardFile*> order;
  for (const ShardFile& s : shards) order.push_back(&s);
  std::stable_sort(order.begin(), order.end(),
                   [](const ShardFile* a, const ShardFile* b) { return a->shard.first_run < b->shard.first_run; });
  std::uint64_t covered = 0;
  const ShardFile* prev = nullptr;
  for (const ShardFile* s : order) {
    if (s->shard.first_run < covered)
      fail(s->shard.dir + " and " + prev->shard.dir + " both hold " + run_span(s->shard.first_run, std::min(covered, s->shard.end_run)) +
           " (a shard given twice, or shards of two different splits)");
    if (s->shard.first_run > covered)
      fail(run_span(covered, s->shard.first_run) + " of the " + std::to_string(ref.runs) +
           " are in none of the folders given (a shard is missing)");
    covered = s->shard.end_run;
    prev = s;
  }
  if (covered < ref.runs)
    fail(run_span(covered, ref.runs) + " of the " + std::to_string(ref.runs) + " are in none of the folders given (a shard is missing)");
  // What the end of the merge reads must load before anything is written.
  const fs::path ref_dir(ref.shard.dir);
  if (ref.has_sweep) (void)read_resolved_sweep((ref_dir / "sweep.json").string(), (ref_dir / "campaign.json").string());
  else (void)parse_campaign(read_json_file((ref_dir / "campaign.json").string()), (ref_dir / "campaign.json").string(), ref.shard.dir);

  // The header of the first runs: the single-process header when every shard ran on one build.
  json header = order.front()->header;
  const std::string header_line = header.dump() + "\n";
  lock_out();
  MergeResult r;
  if (fs::exists(out_file)) {
    // A merge run again after it stopped past this point finishes it; anything else is another study.
    if (!holds_merge(out_file, header_line, order))
      fail(out_file.string() + " already exists and is not the merge of these shards: merge into a new --out");
    r.rerun = true;
  } else {
    for (const fs::directory_entry& e : fs::directory_iterator(out_dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name != ".pfmc.lock")
        fail(out_dir + ": holds files already (" + name + "): merge into a new or empty --out");
    }
    const fs::path tmp = temp_path_for(out_file);
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) throw Error(ErrorKind::runtime, "cannot write " + tmp.string() + ": " + std::strerror(errno));
    try {
      if (::write(fd, header_line.data(), header_line.size()) != static_cast<ssize_t>(header_line.size()))
        throw Error(ErrorKind::runtime, "cannot write " + tmp.string() + ": " + std::strerror(errno));
      for (const ShardFile* s : order) {
        const FolderLock lock(s->shard.dir, command);
        copy_range(fs::path(s->shard.dir) / "runs.jsonl", s->header_bytes, s->complete_bytes, fd, tmp.string());
      }
      if (::fsync(fd) != 0) throw Error(ErrorKind::runtime, "sync of " + tmp.string() + " failed: " + std::strerror(errno));
    } catch (...) {
      ::close(fd);
      fs::remove(tmp, ec);
      throw;
    }
    ::close(fd);
    fs::rename(tmp, out_file);
  }
  write_file_atomic((fs::path(out_dir) / "campaign.json").string(), ref.campaign_json);  // syncs the folder too
  if (ref.has_sweep) write_file_atomic((fs::path(out_dir) / "sweep.json").string(), ref.sweep_json);

  r.header = header;
  r.runs = ref.runs;
  r.sweep = ref.has_sweep;
  for (const ShardFile* s : order) r.shards.push_back(s->shard);
  return r;
}

}  // namespace pfmc
