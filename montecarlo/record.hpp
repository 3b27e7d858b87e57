// The run record in JSON (its fields: montecarlo/record_fields.hpp) and the provenance object
// every JSON output carries.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/simulate.hpp"

namespace pfmc {

/// The result part of a run record: every field of the table
/// (montecarlo/record_fields.hpp) that comes from the RunResult. NaN becomes null.
nlohmann::json record_json(const RunResult& r);

/// Writes `text` to `path` through a temporary name in the same folder and a
/// rename, so a reader never sees half a file. Throws Error (kind runtime).
void write_file_atomic(const std::string& path, const std::string& text);

/// pfmc version and commit, compiler, Boost/TBB/Eigen versions. Holds no clock
/// fields, so files that must be byte-identical across runs can carry it.
nlohmann::json static_provenance();

}  // namespace pfmc
