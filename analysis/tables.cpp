#include "analysis/tables.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "montecarlo/error.hpp"
#include "montecarlo/record.hpp"
#include "montecarlo/record_fields.hpp"

namespace fs = std::filesystem;

namespace pfmc {

using nlohmann::json;

void flatten_scalars(const json& j, const std::string& prefix, std::map<std::string, json>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() == "redraws" || it.key() == "first_peak") continue;  // bookkeeping, not inputs
      flatten_scalars(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
    }
  } else if (j.is_array()) {
    const auto ends = [&prefix](const char* s) {
      const std::string t(s);
      return prefix.size() >= t.size() && prefix.compare(prefix.size() - t.size(), t.size(), t) == 0;
    };
    const bool axes = ends("p_m") && j.size() == 3;
    const bool peaks = ends("peaks");
    for (std::size_t k = 0; k < j.size(); ++k) {
      std::string key;
      if (axes) key = prefix.substr(0, prefix.size() - 3) + (k == 0 ? "x_m" : k == 1 ? "y_m" : "z_m");
      else if (peaks) key = prefix.substr(0, prefix.size() - 5) + "peak" + std::to_string(k);
      else key = prefix + ".p" + std::to_string(k);
      flatten_scalars(j[k], key, out);
    }
  } else {
    out[prefix] = j;
  }
}

namespace {

std::string cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_number()) {
    const double x = v.get<double>();
    if (!std::isfinite(x)) return "";
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", x);
    return b;
  }
  const std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// Rows as name → value; columns: the fixed ones first, then the rest sorted.
std::string csv(const std::vector<std::map<std::string, json>>& rows, const std::vector<std::string>& first, std::size_t& columns) {
  std::vector<std::string> cols(first);
  std::set<std::string> seen(first.begin(), first.end()), rest;
  for (const auto& r : rows)
    for (const auto& [k, v] : r)
      if (!seen.count(k)) rest.insert(k);
  cols.insert(cols.end(), rest.begin(), rest.end());
  columns = cols.size();
  std::ostringstream o;
  for (std::size_t c = 0; c < cols.size(); ++c) o << (c ? "," : "") << cell(json(cols[c]));
  o << "\n";
  for (const auto& r : rows) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const auto it = r.find(cols[c]);
      o << (c ? "," : "") << (it == r.end() ? std::string() : cell(it->second));
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace

ExportResult export_tables(const std::string& dir, const std::string& out_dir) {
  std::vector<std::map<std::string, json>> runs, parafoils;
  read_runs_file(dir, [&](const json& h) { refuse_shard(h, dir); }, [&](const json& r) {
    std::map<std::string, json> row;
    for (auto it = r.begin(); it != r.end(); ++it) {
      if (it.key() == "inputs") {
        std::map<std::string, json> in;
        flatten_scalars(it.value(), "inputs", in);
        row.insert(in.begin(), in.end());
      } else if (it.key() == "gusts") {
        flatten_scalars(it.value(), "gusts", row);
      } else if (!it.value().is_structured()) {  // per-parafoil arrays go to parafoils.csv
        row[it.key()] = it.value();
      }
    }
    for (const RecordField* m : summarised_metrics())
      if (m->origin == FieldOrigin::derived) row[std::string(m->name)] = record_number(metric_value(*m, r));
    for (const RecordEvent& e : record_events()) row["event." + std::string(e.name)] = e.occurred(r) ? 1 : 0;
    // One row per parafoil: the per-parafoil result arrays and that parafoil's inputs.
    const std::size_t np = r.contains("parafoil_status") && r["parafoil_status"].is_array() ? r["parafoil_status"].size() : 0;
    for (std::size_t i = 0; i < np; ++i) {
      std::map<std::string, json> p = {{"run", r["run"]}, {"case", r["case"]}, {"parafoil", i}};
      for (auto it = r.begin(); it != r.end(); ++it) {
        if (!it.value().is_array() || it.value().size() != np || it.key() == "avoidance_steps_per_peak") continue;
        const json& v = it.value()[i];
        if (v.is_array() && v.size() == 3) {
          const std::string base = it.key().substr(0, it.key().size() - 2);  // touchdown_m → touchdown
          p[base + "_x_m"] = v[0];
          p[base + "_y_m"] = v[1];
          p[base + "_z_m"] = v[2];
        } else if (!v.is_structured()) {
          p[it.key()] = v;
        }
      }
      if (r.contains("inputs"))
        for (const char* group : {"release", "vehicle"})
          if (r["inputs"].contains(group) && r["inputs"][group].is_array() && i < r["inputs"][group].size())
            flatten_scalars(r["inputs"][group][i], group, p);
      parafoils.push_back(std::move(p));
    }
    runs.push_back(std::move(row));
  });
  fs::create_directories(out_dir);
  ExportResult res;
  res.runs_csv = (fs::path(out_dir) / "runs.csv").string();
  res.parafoils_csv = (fs::path(out_dir) / "parafoils.csv").string();
  write_file_atomic(res.runs_csv, csv(runs, {"run", "case", "status"}, res.runs_columns));
  write_file_atomic(res.parafoils_csv, csv(parafoils, {"run", "case", "parafoil"}, res.parafoil_columns));
  res.runs_rows = runs.size();
  res.parafoil_rows = parafoils.size();
  return res;
}

}  // namespace pfmc
