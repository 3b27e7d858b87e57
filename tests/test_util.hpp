// Helpers shared by the end-to-end tests that drive the built binary.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace pfmc_test {

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// A fresh scratch directory per test, named after it.
inline std::filesystem::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path d = std::filesystem::temp_directory_path() /
                                  ("pfmc_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

struct Result {
  int code;
  std::string out, err;
};

/// Runs `pfmc ARGS` with its output captured in `dir`.
inline Result run_pfmc(const std::string& args, const std::filesystem::path& dir) {
  const std::filesystem::path o = dir / "stdout.txt", e = dir / "stderr.txt";
  const int status = std::system((std::string(PFMC_BINARY) + " " + args + " >" + o.string() + " 2>" + e.string()).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(o), slurp(e)};
}

/// report.json without provenance.execution (threads, clock, wall time), with
/// the output folder's own path (part of the replay commands) written DIR: what
/// must be the same bytes for two executions of one campaign.
inline std::string report_without_execution(const std::filesystem::path& dir) {
  nlohmann::json r = nlohmann::json::parse(slurp(dir / "report.json"));
  r["provenance"].erase("execution");
  std::string s = r.dump();
  for (std::size_t p; (p = s.find(dir.string())) != std::string::npos;) s.replace(p, dir.string().size(), "DIR");
  return s;
}

}  // namespace pfmc_test
