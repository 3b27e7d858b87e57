// Seeded random streams (docs/campaign.md §3): mt19937_64 seeded through
// boost::random::seed_seq from the six 32-bit words (seed lo, seed hi, run lo,
// run hi, tag, sub-index). docs/campaign.md §3 has no paper equation numbers; the tests
// carry the section, "Sec9".
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <unordered_set>
#include <vector>

#include "core/random.hpp"

namespace {

using pfmc::StreamTag;

std::vector<std::uint64_t> draws(std::uint64_t seed, std::uint64_t run, StreamTag tag, std::uint32_t sub, int n) {
  pfmc::Engine e = pfmc::make_engine(seed, run, tag, sub);
  std::vector<std::uint64_t> out(n);
  for (auto& x : out) x = e();
  return out;
}

// Number of values the two sequences have in common (as sets). Two unrelated 64-bit streams of 1000
// draws share a value with probability about 1000²/2⁶⁴ ≈ 5·10⁻¹⁴, so any common value means aliasing
// (e.g. one stream being the other shifted by a few draws).
int common(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  const std::unordered_set<std::uint64_t> s(a.begin(), a.end());
  return static_cast<int>(std::count_if(b.begin(), b.end(), [&](std::uint64_t x) { return s.count(x) > 0; }));
}

}  // namespace

TEST(Random, SameKeyGivesSameStream_Sec9) {
  EXPECT_EQ(draws(123, 4, StreamTag::terrain, 2, 1000), draws(123, 4, StreamTag::terrain, 2, 1000));
}

TEST(Random, EachKeyPartGivesADifferentStream_Sec9) {
  const auto base = draws(123, 4, StreamTag::terrain, 2, 1000);
  EXPECT_EQ(common(base, draws(124, 4, StreamTag::terrain, 2, 1000)), 0);          // seed
  EXPECT_EQ(common(base, draws(123, 5, StreamTag::terrain, 2, 1000)), 0);          // run index
  EXPECT_EQ(common(base, draws(123, 4, StreamTag::gusts, 2, 1000)), 0);            // tag
  EXPECT_EQ(common(base, draws(123, 4, StreamTag::terrain, 3, 1000)), 0);          // sub-index
  // The high 32-bit words count too (64-bit values are split into two words, not truncated).
  EXPECT_EQ(common(base, draws(123 + (std::uint64_t{1} << 32), 4, StreamTag::terrain, 2, 1000)), 0);
  EXPECT_EQ(common(base, draws(123, 4 + (std::uint64_t{1} << 32), StreamTag::terrain, 2, 1000)), 0);
  // Swapping seed and run does not alias either.
  EXPECT_EQ(common(base, draws(4, 123, StreamTag::terrain, 2, 1000)), 0);
}

TEST(Random, NeighbouringSeedsDoNotAliasRuns_Sec9) {
  // With `seed + k` seeding, (s, run 1) and (s + 1, run 0) would be the same stream. Check all four
  // streams of seeds s, s+1 and runs 0, 1 pairwise: no draw in common among the first 1000.
  for (std::uint64_t s : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{41}, std::uint64_t{0xffffffffu}}) {
    const auto s0 = draws(s, 0, StreamTag::gusts, 0, 1000);
    const auto s1 = draws(s, 1, StreamTag::gusts, 0, 1000);
    const auto t0 = draws(s + 1, 0, StreamTag::gusts, 0, 1000);
    const auto t1 = draws(s + 1, 1, StreamTag::gusts, 0, 1000);
    EXPECT_EQ(common(s1, t0), 0) << "seed " << s;  // the seed + k alias
    EXPECT_EQ(common(s0, t1), 0) << "seed " << s;
    EXPECT_EQ(common(s0, t0), 0) << "seed " << s;
    EXPECT_EQ(common(s1, t1), 0) << "seed " << s;
    EXPECT_EQ(common(s0, s1), 0) << "seed " << s;
    EXPECT_EQ(common(t0, t1), 0) << "seed " << s;
  }
}

TEST(Random, GoldenFirstDrawsPinBoost174_Sec9) {
  // These pin Boost 1.74's mt19937_64 seeded through boost::random::seed_seq with the words
  // (42, 0, 7, 0, 5, 0) = (seed lo, seed hi, run lo, run hi, tag gusts = 5, sub 0). The numbers were
  // taken from a run of this build, and independently reproduced by a from-scratch Python
  // implementation of the seed_seq::generate algorithm (624 words) feeding the MT19937-64
  // recurrence and tempering. A Boost upgrade that changes either breaks reproducibility across
  // builds, which docs/campaign.md §3 warns about; this test makes the change visible.
  pfmc::Engine e = pfmc::make_engine(42, 7, StreamTag::gusts, 0);
  EXPECT_EQ(e(), 15011324673892984990ull);
  EXPECT_EQ(e(), 10277124219664570388ull);
  EXPECT_EQ(e(), 16846573293228723418ull);
}
