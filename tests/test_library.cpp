// The scenario library (configs/) as behaviour: the paper's claim that the
// SVV method escapes a peak straight ahead where plain APF does not, as a
// paired comparison over dispersed runs with common random numbers.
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
  // target, mild gusts, the same dispersed runs for both methods. The pairs
  // where exactly one method struck decide: SVV-only strikes b, APF-only c.
  const pfmc::Campaign c = pfmc::load_campaign(std::string(PFMC_SOURCE_DIR) + "/configs/campaign_peak_ahead.json");
  const std::size_t svv = case_index(c, "svv"), apf = case_index(c, "apf");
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
