// Formations far larger than the paper's six: the separation stage and the
// separation events look only at pairs that can interact this step
// (PairSearch::near, a sort and sweep). That must be exact: the same record,
// to the bit, as looking at every pair, including where parafoils come close
// enough for near misses and collisions, whose entry counts depend on
// remembering each pair's state from step to step.
#include <cmath>
#include <iostream>
#include <string>
#include <utility>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bench/column_formation.hpp"
#include "core/simulate.hpp"
#include "core/step.hpp"
#include "montecarlo/config.hpp"
#include "montecarlo/record.hpp"

namespace {

pfmc::Scenario paper(const char* level) { return pfmc::bench::paper_with_gusts(PFMC_SOURCE_DIR, level); }

std::string record_of(const pfmc::Scenario& sc, std::uint64_t seed, pfmc::PairSearch search) {
  return pfmc::record_json(pfmc::simulate(sc, pfmc::nominal_inputs(sc, seed), nullptr, pfmc::lanes::widest_isa(), search))
      .dump();
}

TEST(LargeFormation, NearPairSearchGivesTheEveryPairRecord_Eq22_Eq23_Sec10) {
  // Tight (25 m, inside the separation priorities' 40 m and near the 20 m
  // near-miss distance) and loose formations, 13 to 100 parafoils, in strong
  // independent gusts: some runs have near misses and collisions.
  int with_near_misses = 0, with_collisions = 0;
  for (const auto& [n, spacing_m] : {std::pair{13, 25.0}, {30, 22.0}, {48, 60.0}, {100, 40.0}}) {
    pfmc::Scenario sc = pfmc::bench::column_formation(paper("strong"), n, 4, spacing_m);
    sc.gusts.field = pfmc::GustField::independent;
    sc.time_limit_s = n == 100 ? 300.0 : 1500.0;  // the 100-parafoil check flies the first five minutes
    for (std::uint64_t seed = 1; seed <= (n == 100 ? 1u : 3u); ++seed) {
      const std::string near = record_of(sc, seed, pfmc::PairSearch::near);
      EXPECT_EQ(near, record_of(sc, seed, pfmc::PairSearch::all)) << n << " parafoils, seed " << seed;
      const nlohmann::json rec = nlohmann::json::parse(near);
      with_near_misses += rec["near_miss_events"].get<int>() > 0;
      with_collisions += rec["collision_events"].get<int>() > 0;
      EXPECT_NE(rec["status"], "numerical_failure") << n;
    }
  }
  // The flags' bookkeeping was exercised, not only the empty case.
  EXPECT_GT(with_near_misses, 0);
  std::cout << "runs with near misses: " << with_near_misses << ", with collisions: " << with_collisions << "\n";
}

TEST(LargeFormation, AHundredParafoilsFormUpAndSeparate_Sec6) {
  // No gusts, the paper's 60 m spacing in 25 rows of 4: the repulsion and the
  // consensus terms keep everyone outside the near-miss distance (31.7 m
  // closest, measured) and the RMS slot error bounded (46.7 m over the first
  // five minutes, measured), with every parafoil stepped every step.
  pfmc::Scenario sc = pfmc::bench::column_formation(paper("none"), 100, 4, 60.0);
  sc.time_limit_s = 300.0;
  const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1));
  EXPECT_EQ(r.collision_events, 0);
  EXPECT_GT(r.min_separation_m, sc.near_miss_distance_m);
  EXPECT_EQ(r.near_miss_events, 0);
  EXPECT_LT(r.formation_rms_error_m, 60.0);
  EXPECT_EQ(r.steps, 3000);
  std::cout << "100 parafoils: min separation " << r.min_separation_m << " m, RMS slot error " << r.formation_rms_error_m << " m\n";
}

}  // namespace

TEST(LargeFormation, AKeptPairListPushesExactlyAsAFreshSearchAtEveryStep_Eq22_Eq23) {
  // The separation stage keeps its pair list (made with a skin) for as long as
  // the relative motion allows. Step by step, its pushes and nearest distances
  // must be those of looking at every pair, to the bit; and the list must
  // really be kept for most steps, or this checks nothing.
  for (const auto& [n, spacing_m] : {std::pair{30, 22.0}, {48, 60.0}}) {
    pfmc::Scenario sc = pfmc::bench::column_formation(paper("strong"), n, 4, spacing_m);
    sc.gusts.field = pfmc::GustField::independent;
    const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 2);
    const pfmc::Model kept = pfmc::compile_model(sc, in, pfmc::lanes::widest_isa(), pfmc::PairSearch::near);
    const pfmc::Model every = pfmc::compile_model(sc, in, pfmc::lanes::widest_isa(), pfmc::PairSearch::all);
    pfmc::State a = pfmc::initial_state(kept), b = pfmc::initial_state(every);
    int steps = 0, mismatches = 0;
    while (pfmc::begin_step(kept, a) && pfmc::begin_step(every, b)) {
      for (auto* stage : {&pfmc::sense, &pfmc::guide, &pfmc::separate}) {
        stage(kept, a);
        stage(every, b);
      }
      for (int i = 0; i < n; ++i)
        mismatches += !(a.rep_m[i] == b.rep_m[i]) || a.nearest_sq_m2[i] != b.nearest_sq_m2[i];
      for (auto* stage : {&pfmc::control, &pfmc::actuate, &pfmc::integrate, &pfmc::events}) {
        stage(kept, a);
        stage(every, b);
      }
      ++steps;
    }
    EXPECT_EQ(mismatches, 0) << n << " parafoils";
    EXPECT_GT(steps, 2000);
    EXPECT_LT(a.pair_lists_made, steps / 3) << n << " parafoils: the list is kept for most steps";
    EXPECT_GT(a.pair_lists_made, 10) << n << " parafoils: and made again when the formation moves";
    std::cout << n << " parafoils: " << a.pair_lists_made << " pair lists in " << steps << " steps\n";
  }
}
