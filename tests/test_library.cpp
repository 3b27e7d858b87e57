// The scenario library (configs/) as behaviour: the paper's claim that the
// SVV method escapes a peak straight ahead where plain APF does not, as a
// paired comparison over dispersed runs with common random numbers; and the
// library's aim, 1000 runs of each scenario's mild and strong cases.
#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "analysis/stats.hpp"
#include "montecarlo/campaign.hpp"

namespace {

std::size_t case_index(const pfmc::Campaign& c, const std::string& name) {
  for (std::size_t i = 0; i < c.cases.size(); ++i)
    if (c.cases[i].name == name) return i;
  ADD_FAILURE() << "no case " << name;
  return 0;
}

bool struck(const nlohmann::json& rec) { return rec.at("status") == "terrain_strike"; }

}  // namespace

TEST(PeakAhead, SvvStrikesMeasurablyLessOftenThanApf_McNemar) {
  // configs/campaign_peak_ahead.json: one 1900 m peak on the line to the
  // target, mild gusts, the same dispersed runs for both methods, both flown
  // with the paper's fields (the *_paper_fields cases: the claim is the
  // paper's; with pfmc's look-aheads APF turns away in time as well). The
  // pairs where exactly one method struck decide: SVV-only strikes b, APF-only c.
  const pfmc::Campaign c = pfmc::load_campaign(std::string(PFMC_SOURCE_DIR) + "/configs/campaign_peak_ahead.json");
  const std::size_t svv = case_index(c, "svv_paper_fields"), apf = case_index(c, "apf_paper_fields");
  const int runs = 300;
  std::int64_t b = 0, cc = 0, svv_strikes = 0, apf_strikes = 0;
  for (int run = 0; run < runs; ++run) {
    const bool s = struck(pfmc::simulate_record(c, run, svv));
    const bool a = struck(pfmc::simulate_record(c, run, apf));
    svv_strikes += s;
    apf_strikes += a;
    b += s && !a;
    cc += a && !s;
  }
  const pfmc::TestResult t = pfmc::mcnemar_test(b, cc);
  std::cout << "peak ahead, " << runs << " runs: SVV " << svv_strikes << " strikes, APF " << apf_strikes
            << "; discordant " << b << " / " << cc << ", McNemar p = " << t.p_value << " (" << t.method << ")\n";
  EXPECT_LT(t.p_value, 1e-4);
  EXPECT_GT(cc, 5 * (b + 1));
  EXPECT_LE(svv_strikes, runs / 100);  // the library target: at most 1 % here (0.5 % over 1000 runs)
}

namespace {

struct Outcome {
  int runs = 0, strikes = 0, collisions = 0;
};

Outcome outcome(const pfmc::Campaign& c, const std::string& name, int runs) {
  Outcome o;
  const std::size_t k = case_index(c, name);
  for (int run = 0; run < runs; ++run) {
    const nlohmann::json rec = pfmc::simulate_record(c, run, k);
    ++o.runs;
    o.strikes += struck(rec);
    o.collisions += rec.at("collision_events").get<int>() > 0;
  }
  return o;
}

}  // namespace

namespace {

/// The library's aim (docs/campaign.md §6) over 1000 runs of a campaign's two
/// cases: at most 0.5 % of mild-gust runs and 2 % of strong-gust runs with a
/// terrain strike, and no collision.
void expect_library_aim(const std::string& campaign, const std::string& mild, const std::string& strong) {
  const pfmc::Campaign c = pfmc::load_campaign(std::string(PFMC_SOURCE_DIR) + "/configs/" + campaign);
  const Outcome a = outcome(c, mild, 1000), b = outcome(c, strong, 1000);
  std::cout << campaign << ": " << mild << " " << a.strikes << ", " << strong << " " << b.strikes
            << " strike runs of 1000; collision runs " << a.collisions << " / " << b.collisions << "\n";
  EXPECT_LE(a.strikes, 5) << mild;
  EXPECT_LE(b.strikes, 20) << strong;
  EXPECT_EQ(a.collisions, 0) << mild;
  EXPECT_EQ(b.collisions, 0) << strong;
}

}  // namespace

TEST(Library, PeakAheadMeetsTheAim) { expect_library_aim("campaign_peak_ahead.json", "svv", "svv_strong"); }
TEST(Library, PeaksOnPathMeetTheAim) { expect_library_aim("campaign_peaks_on_path.json", "mild", "strong"); }
TEST(Library, WallWithAGapMeetsTheAim) { expect_library_aim("campaign_wall_gap.json", "mild", "strong"); }
TEST(Library, RidgeMeetsTheAim) { expect_library_aim("campaign_ridge.json", "mild", "strong"); }
TEST(Library, TerrainFamilyMeetsTheAim) { expect_library_aim("campaign_terrain_family.json", "mild", "strong"); }
