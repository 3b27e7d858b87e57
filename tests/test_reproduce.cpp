// The committed paper report is a golden record: the current code must
// reproduce its runs bit for bit. Optimisations of the step loop (stage
// loops, SIMD lanes, instruction sets picked at run time) are meant to change
// no result; this is where a change that does shows up. The records are in
// tests/data/paper_golden.jsonl (runs 0–49 of both cases and every run that
// did not land, taken from reports/paper/runs.jsonl, which is too large to
// commit). A deliberate change of the model reruns scripts/main-job.sh and
// scripts/update-golden.sh and commits both in the same commit.
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/lanes.hpp"
#include "core/simulate.hpp"
#include "montecarlo/campaign.hpp"

namespace {

using nlohmann::json;

// The instruction set asked for, as the command line takes it.
const bool kIsaSet = [] {
  pfmc::lanes::Isa isa;
  if (const char* want = std::getenv("PFMC_SIMD"); want && pfmc::lanes::parse_isa(want, isa) && pfmc::lanes::kernels_for(isa))
    pfmc::set_step_isa(isa);
  return true;
}();

struct Golden {
  pfmc::Campaign campaign;
  std::vector<json> records;
};

const Golden& golden() {
  static const Golden g = [] {
    Golden out{pfmc::load_campaign(std::string(PFMC_SOURCE_DIR) + "/reports/paper/campaign.json"), {}};
    std::ifstream f(std::string(PFMC_SOURCE_DIR) + "/tests/data/paper_golden.jsonl");
    std::string line;
    while (std::getline(f, line)) out.records.push_back(json::parse(line));
    return out;
  }();
  return g;
}

std::size_t case_index(const pfmc::Campaign& c, const std::string& name) {
  for (std::size_t i = 0; i < c.cases.size(); ++i)
    if (c.cases[i].name == name) return i;
  ADD_FAILURE() << "no case " << name;
  return 0;
}

void expect_reproduced(const json& rec) {
  const Golden& g = golden();
  const std::uint64_t run = rec.at("run");
  const json now = pfmc::simulate_record(g.campaign, run, case_index(g.campaign, rec.at("case")));
  // dump() prints every double to the shortest string that reads back to the
  // same bits, so equal text means equal bits.
  EXPECT_EQ(now.dump(), rec.dump()) << "run " << run << " case " << rec.at("case");
}

}  // namespace

TEST(PaperReport, FirstFiftyRunsOfEachCaseReproduceBitForBit) {
  int checked = 0;
  for (const json& rec : golden().records) {
    if (rec.at("run").get<std::uint64_t>() >= 50) continue;
    expect_reproduced(rec);
    ++checked;
  }
  EXPECT_EQ(checked, 100);
}

TEST(PaperReport, EveryRunThatDidNotLandReproducesBitForBit) {
  // Strikes, timeouts and failures take the branches a clean landing never does.
  int checked = 0;
  for (const json& rec : golden().records) {
    if (rec.at("status") == "landed") continue;
    expect_reproduced(rec);
    ++checked;
  }
  // 18 in the committed report since the pattern measures its glide over the
  // ground (37 before): enough strikes to take those branches in both cases.
  EXPECT_GE(checked, 15);
}

TEST(PaperReport, RunsOnTheInstructionSetAskedFor) {
  // The ctest variants set PFMC_SIMD (as the command line reads it); without
  // it the widest set runs. A set this processor lacks is said so, not hidden.
  const pfmc::lanes::Isa ran = pfmc::lanes::kernels(pfmc::step_isa()).isa;
  const char* want = std::getenv("PFMC_SIMD");
  if (want == nullptr) {
    EXPECT_EQ(ran, pfmc::lanes::widest_isa());
    return;
  }
  pfmc::lanes::Isa asked{};
  ASSERT_TRUE(pfmc::lanes::parse_isa(want, asked)) << want;
  if (pfmc::lanes::kernels_for(asked) == nullptr) {
    std::cout << "NOTE: this processor cannot run " << want << "; the golden runs ran on "
              << pfmc::lanes::isa_name(ran) << "\n";
    EXPECT_EQ(ran, pfmc::lanes::widest_isa());
    return;
  }
  EXPECT_EQ(ran, asked);
}

TEST(PerPeakRule, ReproducesTheRecordsOfTheModelBeforeSummedObstacles) {
  // The per-peak obstacle rule with no look-ahead is the model every record
  // before summed-terrain obstacles came from: its golden records (taken
  // then) must still come out bit for bit, field by field (records have
  // gained fields since, which this leaves out).
  const pfmc::Campaign c =
      pfmc::load_campaign(std::string(PFMC_SOURCE_DIR) + "/tests/data/paper_per_peak_campaign.json");
  std::ifstream f(std::string(PFMC_SOURCE_DIR) + "/tests/data/paper_golden_per_peak.jsonl");
  std::string line;
  int checked = 0, strikes = 0;
  while (std::getline(f, line)) {
    const json rec = json::parse(line);
    const std::string cs = rec.at("case");
    std::size_t k = 0;
    while (k < c.cases.size() && c.cases[k].name != cs) ++k;
    ASSERT_LT(k, c.cases.size()) << cs;
    const json now = pfmc::simulate_record(c, rec.at("run").get<std::uint64_t>(), k);
    for (const auto& [key, value] : rec.items())
      EXPECT_EQ(now.at(key).dump(), value.dump()) << key << " of run " << rec.at("run") << " case " << cs;
    ++checked;
    strikes += rec.at("status") == "terrain_strike";
  }
  EXPECT_GE(checked, 120);
  EXPECT_GE(strikes, 20);
}
