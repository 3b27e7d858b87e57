#include "montecarlo/record.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <Eigen/Core>
#include <boost/version.hpp>
#include <oneapi/tbb/version.h>

#include "montecarlo/config.hpp"
#include "montecarlo/error.hpp"
#include "montecarlo/record_fields.hpp"
#include "montecarlo/version.hpp"

namespace pfmc {

using nlohmann::json;

json record_json(const RunResult& r) {
  json j;
  for (const RecordField& f : record_fields())
    if (f.origin == FieldOrigin::result) j[std::string(f.name)] = f.write(r);
  return j;
}

json run_summary(const json& record, const SummarySource& src) {
  json s = record;
  s["source"] = {{"verb", src.verb},
                 {"file", src.file},
                 {"scenario", src.scenario},
                 {"scenario_hash", config_hash(src.scenario)}};
  json prov = static_provenance();
  prov["config_hash"] = src.config_hash;
  prov["campaign_seed"] = src.seed;
  s["provenance"] = prov;
  return s;
}

std::filesystem::path temp_path_for(const std::filesystem::path& target) {
  return target.parent_path() / ("." + target.filename().string() + kTempSuffix);
}

void write_file_atomic(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // One fixed temporary per file: every writer of a folder holds its
  // FolderLock, which also clears the temporaries a killed writer left behind.
  const fs::path tmp = temp_path_for(target);
  const auto fail = [&](const std::string& why) {
    std::error_code ec;
    fs::remove(tmp, ec);  // a failed write leaves nothing behind
    throw Error(ErrorKind::runtime, "cannot write " + path + ": " + why);
  };
  if (fs::is_directory(target)) fail("it is a directory");
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0644);
  if (fd < 0) fail(std::strerror(errno));
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    written += static_cast<std::size_t>(n);
  }
  // Synced before the rename, so that after a crash the name holds either the old file or the whole new one.
  const bool ok = written == text.size() && ::fsync(fd) == 0;
  const int err = errno;
  ::close(fd);
  if (!ok) fail(std::strerror(err));
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) fail(ec.message());
  const int dfd = ::open(target.parent_path().empty() ? "." : target.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);  // the rename itself
    ::close(dfd);
  }
}

json static_provenance() {
  json p;
  p["pfmc_version"] = kPfmcVersion;
  p["git_commit"] = kPfmcGitCommit;
  p["model_hash"] = kPfmcModelHash;
#if defined(__clang__)
  p["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  p["compiler"] = std::string("g++ ") + __VERSION__;
#else
  p["compiler"] = "unknown";
#endif
  p["boost_version"] = std::to_string(BOOST_VERSION / 100000) + "." + std::to_string(BOOST_VERSION / 100 % 1000) + "." +
                       std::to_string(BOOST_VERSION % 100);
  p["tbb_version"] = std::to_string(TBB_VERSION_MAJOR) + "." + std::to_string(TBB_VERSION_MINOR);
  p["eigen_version"] = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                       std::to_string(EIGEN_MINOR_VERSION);
  return p;
}

namespace {

/// A runs file's line and key in an error: "FILE:LINE: /key: expected …, got …".
[[noreturn]] void runs_error(const std::string& file, std::size_t line, const std::string& what) {
  throw Error(ErrorKind::bad_input, file + ":" + std::to_string(line) + ": " + what);
}

std::string got(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

void check_header(const json& h, const std::string& file) {
  if (!h.is_object()) runs_error(file, 1, "expected a runs header object, got " + got(h));
  if (!h.contains("kind") || h["kind"] != "pfmc_runs_header")
    runs_error(file, 1, "/kind: expected \"pfmc_runs_header\" (is this a runs file?), got " +
                            (h.contains("kind") ? got(h["kind"]) : std::string("nothing")));
  const auto need = [&](const char* key, const char* what, bool (*ok)(const json&)) {
    if (!h.contains(key)) runs_error(file, 1, std::string("/") + key + ": expected " + what + ", got nothing");
    if (!ok(h[key])) runs_error(file, 1, std::string("/") + key + ": expected " + what + ", got " + got(h[key]));
  };
  need("campaign", "a string", [](const json& v) { return v.is_string(); });
  need("seed", "a non-negative integer", [](const json& v) { return v.is_number_unsigned(); });
  need("configured_runs", "a non-negative integer", [](const json& v) { return v.is_number_unsigned(); });
  need("config_hash", "a string", [](const json& v) { return v.is_string(); });
  need("dispersion_hash", "a string", [](const json& v) { return v.is_string(); });
  need("provenance", "an object with a model_hash string",
       [](const json& v) { return v.is_object() && v.contains("model_hash") && v["model_hash"].is_string(); });
  need("cases", "a non-empty array of distinct case names", [](const json& v) {
    if (!v.is_array() || v.empty()) return false;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_string()) return false;
      for (std::size_t k = 0; k < i; ++k)
        if (v[k] == v[i]) return false;
    }
    return true;
  });
  if (h.contains("shard"))
    need("shard", "an object of non-negative integers index < count and first_run <= end_run <= runs", [](const json& v) {
      if (!v.is_object()) return false;
      for (const char* k : {"index", "count", "runs", "first_run", "end_run"})
        if (!v.contains(k) || !v[k].is_number_unsigned()) return false;
      const auto u = [&](const char* k) { return v[k].get<std::uint64_t>(); };
      return u("index") < u("count") && u("first_run") <= u("end_run") && u("end_run") <= u("runs");
    });
  if (h.contains("primary_endpoints")) need("primary_endpoints", "an array of names", [](const json& v) {
      if (!v.is_array()) return false;
      for (const json& e : v)
        if (!e.is_string()) return false;
      return true;
    });
}

bool number_or_null(const json& v) { return v.is_number() || v.is_null(); }

/// Every field of the table a record must carry, with the JSON type its summary reads.
void check_record(const json& r, const std::string& file, std::size_t line) {
  for (const RecordField& f : record_fields()) {
    if (f.origin == FieldOrigin::derived) continue;
    const std::string key(f.name);
    if (!r.contains(key)) runs_error(file, line, "/" + key + ": expected the record field " + key + ", got nothing");
    const json& v = r[key];
    std::string want;
    if (key == "run") {
      if (!v.is_number_unsigned()) want = "a non-negative integer";
    } else if (key == "case") {
      if (!v.is_string()) want = "a case name";
    } else if (key == "gusts" || key == "inputs") {
      if (!v.is_object()) want = "an object";
    } else {
      switch (f.summarised) {
        case Summarised::category:
          if (!v.is_string()) want = "a name";
          break;
        case Summarised::per_run:
          if (!number_or_null(v)) want = "a number or null";
          break;
        case Summarised::event_count:
          if (!v.is_number_integer()) want = "an integer count";
          break;
        case Summarised::per_parafoil:
          if (!v.is_array() || !std::all_of(v.begin(), v.end(), number_or_null)) want = "an array of numbers (null where undefined)";
          break;
        case Summarised::none: break;
      }
    }
    if (!want.empty()) runs_error(file, line, "/" + key + ": expected " + want + ", got " + got(v));
  }
}

}  // namespace

void refuse_shard(const json& header, const std::string& dir) {
  if (!header.contains("shard")) return;
  const json& sh = header["shard"];
  throw Error(ErrorKind::bad_input,
              (std::filesystem::path(dir) / "runs.jsonl").string() + ": /shard: holds shard " + sh["index"].dump() + "/" +
                  sh["count"].dump() + " of campaign " + header["campaign"].dump() + " (runs " + sh["first_run"].dump() + " to " +
                  std::to_string(sh["end_run"].get<std::uint64_t>() - 1) +
                  " only); join the shards first with `pfmc merge DIR... --out DIR` and use the merged folder");
}

RunsFileSummary read_runs_file(const std::string& dir, const std::function<void(const json&)>& on_header,
                               const std::function<void(const json&)>& on_record) {
  const std::filesystem::path path = std::filesystem::path(dir) / "runs.jsonl";
  const std::string file = path.string();
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(ErrorKind::bad_input, file + ": cannot be read (is " + dir + " a campaign output directory?)");
  RunsFileSummary s;
  std::string line;
  if (!std::getline(f, line))
    throw Error(ErrorKind::bad_input, file + ": empty (a campaign stopped before its header was written: run it again with --resume)");
  if (f.eof()) runs_error(file, 1, "the header line is incomplete (no newline)");
  try {
    s.header = parse_json_text(line);
  } catch (const Error&) {
    runs_error(file, 1, "expected a runs header, got a line that is not JSON");
  }
  check_header(s.header, file);
  for (const json& c : s.header["cases"]) s.cases.push_back(c.get<std::string>());
  if (s.sharded()) {
    s.first_run = s.header["shard"]["first_run"].get<std::uint64_t>();
    s.end_run = s.header["shard"]["end_run"].get<std::uint64_t>();
  }
  on_header(s.header);
  const std::size_t nc = s.cases.size();
  std::uintmax_t pos = line.size() + 1;
  s.complete_bytes = pos;
  std::size_t lineno = 1;
  while (std::getline(f, line)) {
    ++lineno;
    if (f.eof()) {  // no newline: a record still being written, or torn by a kill
      s.torn_last_line = true;
      break;
    }
    json r;
    try {
      r = parse_json_text(line);
    } catch (const Error&) {
      runs_error(file, lineno, "expected a run record, got a line that is not JSON");
    }
    if (!r.is_object()) runs_error(file, lineno, "expected a run record object, got " + got(r));
    check_record(r, file, lineno);
    const std::uint64_t run = r["run"].get<std::uint64_t>();
    const std::string& name = r["case"].get_ref<const std::string&>();
    const auto k = std::find(s.cases.begin(), s.cases.end(), name);
    if (k == s.cases.end()) runs_error(file, lineno, "/case: \"" + name + "\" is not one of the header's cases");
    const std::uint64_t want_run = s.first_run + s.records / nc;
    if (run >= s.end_run)
      runs_error(file, lineno, "/run: " + std::to_string(run) + " is beyond this shard's runs " + std::to_string(s.first_run) +
                                   " to " + std::to_string(s.end_run - 1) + " (header /shard)");
    const std::size_t want_case = static_cast<std::size_t>(s.records % nc), has_case = static_cast<std::size_t>(k - s.cases.begin());
    if (run != want_run || has_case != want_case) {
      const bool behind = run < want_run || (run == want_run && has_case < want_case);
      runs_error(file, lineno,
                 "/run: expected run " + std::to_string(want_run) + " case " + s.cases[want_case] + ", got run " +
                     std::to_string(run) + " case " + name +
                     (behind ? " (a duplicate or a record out of order)" : " (a gap: records are missing before it)"));
    }
    on_record(r);
    pos += line.size() + 1;
    ++s.records;
    if (s.records % nc == 0) s.complete_bytes = pos;
  }
  s.complete_runs = s.records / nc;
  return s;
}

}  // namespace pfmc
