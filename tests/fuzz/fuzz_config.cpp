// libFuzzer target: configuration loading and validation. Any text is parsed
// as JSON with the program's own limits and then validated as a scenario, as
// a campaign (the scenario inlined when it is one), as a sweep and as a runs
// file. The
// only acceptable outcomes are a value or pfmc::Error (a ConfigError is one);
// anything else (another exception, a crash, a sanitizer report, a hang) is a
// finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "montecarlo/campaign.hpp"
#include "montecarlo/config.hpp"
#include "montecarlo/error.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/sweep.hpp"

namespace {

/// A scratch folder holding the input as runs.jsonl and as a sweep file, with
/// links to configs/ beside them, so a sweep that names a shipped campaign
/// (as the seeds do) reaches it.
const std::string& scratch_dir() {
  static const std::string dir = [] {
    namespace fs = std::filesystem;
    const auto d = fs::temp_directory_path() / ("pfmc_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(d);
    for (const auto& e : fs::directory_iterator(PFMC_SOURCE_DIR "/configs")) {
      std::error_code ec;
      fs::create_symlink(e.path(), d / e.path().filename(), ec);
    }
    return d.string();
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json j = pfmc::parse_json_text(text, "fuzz.json");
    try {
      (void)pfmc::parse_scenario(j, "fuzz.json");
    } catch (const pfmc::Error&) {
    }
    try {
      (void)pfmc::parse_campaign(j, "fuzz.json", PFMC_SOURCE_DIR "/configs");  // the seeds name scenarios there
    } catch (const pfmc::Error&) {
    }
  } catch (const pfmc::Error&) {
  }
  // The same bytes as a sweep file (read from disk: a sweep names its campaign
  // by a path relative to itself, here configs/) and as a runs file, the
  // reader behind report, compare and resume.
  {
    std::ofstream(scratch_dir() + "/fuzz_sweep.json", std::ios::binary | std::ios::trunc) << text;
    std::ofstream(scratch_dir() + "/runs.jsonl", std::ios::binary | std::ios::trunc) << text;
  }
  try {
    (void)pfmc::load_sweep(scratch_dir() + "/fuzz_sweep.json");
  } catch (const pfmc::Error&) {
  }
  try {
    std::size_t n = 0;
    (void)pfmc::read_runs_file(scratch_dir(), [](const nlohmann::json&) {}, [&n](const nlohmann::json&) { ++n; });
  } catch (const pfmc::Error&) {
  }
  return 0;
}
