#include "montecarlo/record.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <Eigen/Core>
#include <boost/version.hpp>
#include <oneapi/tbb/version.h>

#include "montecarlo/version.hpp"

namespace pfmc {

using nlohmann::json;

namespace {
json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
}  // namespace

json record_json(const RunResult& r) {
  json j;
  j["status"] = status_name(r.status);
  json le = json::array(), ps = json::array(), td = json::array(), tt = json::array();
  for (std::size_t i = 0; i < r.parafoil_status.size(); ++i) {
    le.push_back(num(r.landing_error_m[i]));
    ps.push_back(status_name(r.parafoil_status[i]));
    const Vec3& p = r.touchdown_m[i];
    td.push_back(std::isfinite(p.x()) ? json::array({p.x(), p.y(), p.z()}) : json(nullptr));
    tt.push_back(num(r.touchdown_time_s[i]));
  }
  j["landing_error_m"] = le;
  j["parafoil_status"] = ps;
  j["touchdown_m"] = td;
  j["touchdown_time_s"] = tt;
  j["min_separation_m"] = num(r.min_separation_m);
  j["min_separation_pair"] = r.min_separation_pair[0] < 0 ? json(nullptr) : json::array({r.min_separation_pair[0], r.min_separation_pair[1]});
  j["min_separation_time_s"] = num(r.min_separation_time_s);
  j["collision_events"] = r.collision_events;
  j["near_miss_events"] = r.near_miss_events;
  j["min_terrain_clearance_m"] = num(r.min_terrain_clearance_m);
  j["formation_rms_error_m"] = num(r.formation_rms_error_m);
  j["final_formation_error_m"] = num(r.final_formation_error_m);
  j["formed_time_s"] = num(r.formed_time_s);
  j["max_bank_deg"] = num(r.max_bank_deg);
  j["flight_time_s"] = num(r.flight_time_s);
  j["steps"] = r.steps;
  j["avoidance_steps_per_peak"] = r.avoidance_steps_per_peak;
  return j;
}

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write " + tmp);
    f.write(text.data(), static_cast<std::streamsize>(text.size()));
    if (!f.flush()) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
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

}  // namespace pfmc
