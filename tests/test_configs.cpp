// Every file in configs/ loads and runs: scenarios validate and fly one drop,
// campaigns validate and dry-run, sweeps validate; each says what it is for.
// The scenario library (docs/campaign.md) also keeps its peaks in the way and
// its release points and target clear.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/terrain.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/config.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kConfigs = fs::path(PFMC_SOURCE_DIR) / "configs";

std::vector<fs::path> config_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kConfigs))
    if (e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::string kind_of(const json& j) {
  if (j.contains("kind")) return j["kind"];
  return j.contains("scenario") ? "campaign" : "scenario";
}

std::size_t lines(const std::string& s) { return static_cast<std::size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Configs, EveryFileValidatesRunsAndSaysWhatItIsFor) {
  const fs::path d = pfmc_test::scratch();
  std::map<std::string, int> kinds;
  for (const fs::path& f : config_files()) {
    SCOPED_TRACE(f.filename().string());
    const json j = json::parse(pfmc_test::slurp(f));
    ASSERT_TRUE(j.contains("description") && j["description"].is_string()) << "no description";
    EXPECT_GE(j["description"].get<std::string>().size(), 40u);
    const std::string kind = kind_of(j);
    ++kinds[kind];
    const pfmc_test::Result v = pfmc_test::run_pfmc("validate " + f.string(), d);
    ASSERT_EQ(v.code, 0) << v.err;
    EXPECT_NE(v.out.find("is a valid " + kind), std::string::npos) << v.out;
    const fs::path out = d / f.stem();
    if (kind == "scenario") {
      const pfmc_test::Result r = pfmc_test::run_pfmc("simulate " + f.string() + " --gusts mild --seed 1 --out " + out.string(), d);
      ASSERT_EQ(r.code, 0) << r.err;
      const json s = json::parse(pfmc_test::slurp(out / "summary.json"));
      EXPECT_EQ(s["parafoil_status"].size(), j["parafoils"].size());
    } else if (kind == "campaign") {
      const pfmc::Campaign c = pfmc::load_campaign(f.string());
      const pfmc_test::Result r =
          pfmc_test::run_pfmc("campaign " + f.string() + " --dry-run --runs 20 --threads 2 --out " + out.string(), d);
      ASSERT_EQ(r.code, 0) << r.err;
      const std::string inputs = pfmc_test::slurp(out / "inputs.jsonl");
      EXPECT_EQ(lines(inputs), 1 + 20 * c.cases.size());
      std::istringstream in(inputs);
      std::string line;
      std::getline(in, line);
      while (std::getline(in, line)) {
        const json rec = json::parse(line);
        EXPECT_LT(rec["inputs"]["terrain"]["redraws"].get<int>(), 50) << "run " << rec["run"];
        EXPECT_EQ(rec["inputs"]["terrain"].contains("family"), c.dispersions.family.enabled);
      }
    }
  }
  EXPECT_GE(kinds["scenario"], 6);
  EXPECT_GE(kinds["campaign"], 6);
  EXPECT_GE(kinds["sweep"], 1);
}

TEST(Configs, TheScenarioLibraryPutsItsPeaksInTheWayAndKeepsTheEndsClear) {
  // Each library scenario's peaks stand higher than a glide at the planning
  // glide ratio from the release centroid passes over them, lie at least
  // 250 m from every aim point, leave the aims flat and the releases 100 m up.
  const std::map<std::string, std::size_t> library = {
      {"peaks_on_path.json", 3}, {"peak_ahead.json", 1}, {"wall_gap.json", 2}, {"ridge.json", 5}};
  for (const auto& [file, n_peaks] : library) {
    SCOPED_TRACE(file);
    const pfmc::Scenario s = pfmc::load_scenario((kConfigs / file).string());
    ASSERT_EQ(s.terrain.peaks.size(), n_peaks);
    EXPECT_EQ(s.n_parafoils, 6);
    pfmc::Vec2 a = pfmc::Vec2::Zero();
    for (const pfmc::ReleaseState& r : s.release) a += r.p_m.head<2>() / 6.0;
    const pfmc::Vec2 b = s.target_m.head<2>();
    const pfmc::Vec2 u = (b - a).normalized();
    for (const pfmc::Peak& p : s.terrain.peaks) {
      const pfmc::Vec2 c(p.x_m, p.y_m);
      const double z_pass = s.release[0].p_m.z() - (c - a).dot(u) / s.energy.planning_glide_ratio;
      EXPECT_GT(pfmc::terrain_height_m(s.terrain, c.x(), c.y()), z_pass) << "a peak the glide clears at " << c.transpose();
      for (int i = 0; i < s.n_parafoils; ++i) {
        const pfmc::Vec2 aim = b + s.formation.landing_offsets_m[i];
        EXPECT_GE((c - aim).norm(), 250.0);
        EXPECT_LE(pfmc::terrain_height_m(s.terrain, aim.x(), aim.y()), 1.0);
      }
    }
    for (const pfmc::ReleaseState& r : s.release)
      EXPECT_LE(pfmc::terrain_height_m(s.terrain, r.p_m.x(), r.p_m.y()), r.p_m.z() - 100.0);
  }
  // wall_gap: two 1900 m peaks 340 m apart, straddling the line, across it.
  const pfmc::Scenario w = pfmc::load_scenario((kConfigs / "wall_gap.json").string());
  const pfmc::Vec2 p0(w.terrain.peaks[0].x_m, w.terrain.peaks[0].y_m), p1(w.terrain.peaks[1].x_m, w.terrain.peaks[1].y_m);
  EXPECT_NEAR((p0 - p1).norm(), 340.0, 0.5);
  EXPECT_EQ(w.terrain.peaks[0].height_m, 1900.0);
  EXPECT_EQ(w.terrain.peaks[0].xs_m, 180.0);
}
