// The run record in JSON (docs/model.md §10 key names) and the provenance object
// every JSON output carries.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "core/simulate.hpp"

namespace pfmc {

/// The run record with the keys of docs/model.md §10. NaN becomes null.
nlohmann::json record_json(const RunResult& r);

/// Writes `text` to `path` through a temporary name in the same folder and a
/// rename, so a reader never sees half a file. Throws std::runtime_error.
void write_file_atomic(const std::string& path, const std::string& text);

/// pfmc version and commit, compiler, Boost/TBB/Eigen versions. Holds no clock
/// fields, so files that must be byte-identical across runs can carry it.
nlohmann::json static_provenance();

}  // namespace pfmc
