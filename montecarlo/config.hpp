// Reading and checking scenario files: JSON in, a validated pfmc::Scenario out.
// Every problem is reported with the file, the JSON pointer of the key, what
// was expected and what was found; unknown keys are errors, so a typo never
// falls back to a default silently.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/scenario.hpp"
#include "montecarlo/error.hpp"

namespace pfmc {

struct ConfigProblem {
  std::string file;
  std::string pointer;   ///< JSON pointer, e.g. /svv/omega_mps ("" for the whole document)
  std::string expected;
  std::string got;
  std::string message() const;  ///< "file: /pointer: expected …, got …"
};

/// Thrown by the loaders with every problem found (not just the first): bad input.
class ConfigError : public Error {
 public:
  explicit ConfigError(std::vector<ConfigProblem> problems);
  const std::vector<ConfigProblem>& problems() const { return problems_; }

 private:
  std::vector<ConfigProblem> problems_;
};

/// A scenario may take at most this many steps (time_limit_s / dt_s). A drop
/// from any altitude a cargo aircraft releases at lands well within the
/// default 1500 s (15,000 steps of 0.1 s); the cap bounds one run's work to
/// about a second of simulation per parafoil.
inline constexpr double kMaxSteps = 1e6;

/// Inputs nested deeper than this are refused before they are parsed: no
/// configuration comes near it, and the JSON library recurses per level.
inline constexpr int kMaxJsonDepth = 64;

/// No configuration file is larger than this (the largest shipped is 10 KB):
/// read_json_file stops reading beyond it.
inline constexpr std::size_t kMaxJsonBytes = std::size_t{64} << 20;

/// Parses JSON text from outside the program. Throws ConfigError labelled
/// `label` for a syntax error, a number out of range of a double, or nesting
/// deeper than kMaxJsonDepth; never a JSON library exception.
nlohmann::json parse_json_text(const std::string& text, const std::string& label = "");

/// Reads a JSON file. Throws ConfigError naming the file on I/O or syntax errors.
nlohmann::json read_json_file(const std::string& path);

/// Builds and validates a scenario from JSON. `file` only labels messages.
/// Throws ConfigError listing every problem.
Scenario parse_scenario(const nlohmann::json& j, const std::string& file);

/// read_json_file + parse_scenario.
Scenario load_scenario(const std::string& path);

/// Gust presets (docs/model.md §9): `none`, `mild`, `strong`. Sets the level of the
/// scenario's gust model; explicit intensities in the file are overridden.
void apply_gust_level(GustParams& g, const std::string& level);

/// The kinds of gust level accepted by --gusts and /wind/gusts/level.
bool is_gust_level(const std::string& level);

/// 64-bit FNV-1a of the canonical (sorted-key, compact) dump, as 16 hex digits.
std::string config_hash(const nlohmann::json& j);

}  // namespace pfmc
