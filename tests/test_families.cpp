// Terrain families (/dispersions/terrain/family, docs/campaign.md §2): each
// kind puts its peaks where the docs say, the draws are reproducible and come
// after every other terrain draw, accepted terrain keeps the release points
// and the aim points clear, and a family that cannot is refused when read.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include <boost/random/uniform_real_distribution.hpp>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/terrain.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/dispersion.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using pfmc::FamilyKind;
using pfmc::Vec2;

namespace {

/// The paper scenario with campaign_paper.json's dispersions, written out
/// here so that the pinned draws below do not move with that file.
json paper_campaign(std::uint64_t seed, int runs) {
  return {{"scenario", json::parse(pfmc_test::slurp(fs::path(PFMC_SOURCE_DIR) / "configs/paper.json"))},
          {"runs", runs},
          {"seed", seed},
          {"cases", json::parse(R"([
             {"name": "mild", "patch": {"wind": {"gusts": {"model": "paper", "level": "mild"}}}},
             {"name": "strong", "patch": {"wind": {"gusts": {"model": "paper", "level": "strong"}}}}])")},
          {"dispersions", json::parse(R"({
             "mean_wind": {"speed_mps": {"dist": "truncated_normal", "mean": 2.0, "std": 1.5, "min": 0.0, "max": 5.0},
                           "toward_deg": {"dist": "uniform", "min": 0.0, "max": 360.0}},
             "terrain": {"peak_height_scale": {"dist": "truncated_normal", "mean": 1.0, "std": 0.1, "min": 0.7, "max": 1.3},
                         "peak_position_m": {"dist": "normal", "mean": 0.0, "std": 50.0}},
             "release": {"position_m": {"dist": "normal", "mean": 0.0, "std": 30.0},
                         "altitude_m": {"dist": "normal", "mean": 0.0, "std": 20.0},
                         "heading_deg": {"dist": "normal", "mean": 0.0, "std": 10.0},
                         "airspeed_mps": {"dist": "normal", "mean": 0.0, "std": 0.3}},
             "vehicle": {"airspeed_scale": {"dist": "truncated_normal", "mean": 1.0, "std": 0.03, "min": 0.9, "max": 1.1},
                         "glide_ratio_scale": {"dist": "truncated_normal", "mean": 1.0, "std": 0.03, "min": 0.9, "max": 1.1}}})")}};
}

json with_family(json c, const json& family) {
  c["dispersions"]["terrain"]["family"] = family;
  return c;
}

pfmc::Campaign parse(const json& c) { return pfmc::parse_campaign(c, "inline", PFMC_SOURCE_DIR); }

json uniform(double lo, double hi) { return {{"dist", "uniform"}, {"min", lo}, {"max", hi}}; }

/// The release-to-target line of a scenario, computed here from its definition.
struct Line {
  Vec2 a, b, u, n;
  double len;
  explicit Line(const pfmc::Scenario& s) {
    a = Vec2::Zero();
    for (const pfmc::ReleaseState& r : s.release) a += r.p_m.head<2>();
    a /= static_cast<double>(s.release.size());
    b = s.target_m.head<2>();
    len = (b - a).norm();
    u = (b - a) / len;
    n = Vec2(-u.y(), u.x());
  }
  double along_m(const pfmc::Peak& p) const { return (Vec2(p.x_m, p.y_m) - a).dot(u); }
  double lateral_m(const pfmc::Peak& p) const { return (Vec2(p.x_m, p.y_m) - a).dot(n); }
};

/// A family object parsed alone, to call draw_family directly.
pfmc::TerrainFamily family_of(const json& family) {
  const pfmc::Campaign c = parse(with_family(paper_campaign(1, 1), family));
  return c.dispersions.family;
}

}  // namespace

TEST(TerrainFamily, OnPathPeakCentresLieOnTheReleaseToTargetLine) {
  const pfmc::Campaign c = parse(with_family(paper_campaign(21, 200), {{"kind", "on_path"},
                                                                       {"count", 3},
                                                                       {"height_m", uniform(1200, 1600)},
                                                                       {"scale_m", uniform(150, 250)}}));
  const Line line(c.base);
  double lo = 1.0, hi = 0.0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const pfmc::RunDraws dr = pfmc::draw_run(c.dispersions, c.base, c.seed, k);
    ASSERT_TRUE(dr.family);
    EXPECT_EQ(dr.family_kind, FamilyKind::on_path);
    ASSERT_EQ(dr.family_peaks.size(), 3u);
    for (const pfmc::Peak& p : dr.family_peaks) {
      EXPECT_LT(std::abs(line.lateral_m(p)), 1e-9) << "run " << k;
      const double f = line.along_m(p) / line.len;
      EXPECT_GE(f, 0.35);
      EXPECT_LT(f, 0.75);
      lo = std::min(lo, f);
      hi = std::max(hi, f);
      EXPECT_GE(p.height_m, 1200.0);
      EXPECT_LT(p.height_m, 1600.0);
      EXPECT_GE(p.xs_m, 150.0);
      EXPECT_LT(p.xs_m, 250.0);
      EXPECT_EQ(p.xs_m, p.ys_m);
      EXPECT_EQ(p.xs_m, p.cylinder_radius_m);
    }
  }
  // Near B a tall wide peak raises the terrain at an aim: those are redrawn,
  // but the accepted ones still spread over most of the default support.
  EXPECT_LT(lo, 0.37);
  EXPECT_GT(hi, 0.65);
}

TEST(TerrainFamily, BesidePeaksSitAtTheDrawnOffsetOnEitherSide) {
  const pfmc::Campaign c = parse(with_family(
      paper_campaign(22, 300), {{"kind", "beside"}, {"count", 2}, {"lateral_m", uniform(300, 500)}, {"height_m", 1400}}));
  const Line line(c.base);
  int left = 0, right = 0;
  for (std::uint64_t k = 0; k < 300; ++k) {
    const pfmc::RunDraws dr = pfmc::draw_run(c.dispersions, c.base, c.seed, k);
    ASSERT_EQ(dr.family_peaks.size(), 2u);
    for (const pfmc::Peak& p : dr.family_peaks) {
      const double l = line.lateral_m(p), f = line.along_m(p) / line.len;
      EXPECT_GE(std::abs(l), 300.0 - 1e-9) << "run " << k;
      EXPECT_LT(std::abs(l), 500.0 + 1e-9) << "run " << k;
      EXPECT_GE(f, 0.35);
      EXPECT_LT(f, 0.75);
      (l > 0 ? left : right) += 1;
    }
  }
  // 600 peaks, each side drawn 50/50 (before rejection): 4σ is 0.08 of them.
  EXPECT_GT(left, 0.42 * 600) << left << " left, " << right << " right";
  EXPECT_GT(right, 0.42 * 600) << left << " left, " << right << " right";
}

TEST(TerrainFamily, AcrossPeaksFormARowPerpendicularToThePathAtTheDrawnSpacing) {
  const pfmc::Campaign c = parse(with_family(paper_campaign(23, 200), {{"kind", "across"},
                                                                       {"count", 4},
                                                                       {"spacing_m", 120},
                                                                       {"along", uniform(0.4, 0.6)},
                                                                       {"lateral_m", uniform(0, 150)},
                                                                       {"height_m", 1500}}));
  const Line line(c.base);
  std::set<double> centres;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const pfmc::RunDraws dr = pfmc::draw_run(c.dispersions, c.base, c.seed, k);
    ASSERT_EQ(dr.family_peaks.size(), 4u);
    const auto& p = dr.family_peaks;
    const double f = line.along_m(p[0]) / line.len;
    EXPECT_GE(f, 0.4);
    EXPECT_LT(f, 0.6);
    double centre = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_NEAR(line.along_m(p[i]), line.along_m(p[0]), 1e-9) << "run " << k << " peak " << i;
      if (i > 0) {
        EXPECT_NEAR(line.lateral_m(p[i]) - line.lateral_m(p[i - 1]), 120.0, 1e-9) << "run " << k;
      }
      centre += line.lateral_m(p[i]) / 4.0;
    }
    EXPECT_LE(std::abs(centre), 150.0 + 1e-9);
    centres.insert(centre);
  }
  EXPECT_EQ(centres.size(), 200u);
}

TEST(TerrainFamily, WallGapLeavesAGapOfTheDrawnWidthBetweenTwoWalls) {
  // Through the runs: the gap derived from the peaks equals the gap drawn,
  // replayed from a copy of the engine in the documented order.
  const pfmc::TerrainFamily fam = family_of({{"kind", "wall_gap"},
                                             {"count", 2},
                                             {"spacing_m", 200},
                                             {"gap_m", uniform(100, 300)},
                                             {"lateral_m", 40},
                                             {"scale_m", uniform(150, 220)}});
  const pfmc::Campaign c = parse(paper_campaign(1, 1));
  const Line line(c.base);
  double lo = 1e9, hi = 0.0;
  int left_centred = 0;
  for (std::uint64_t k = 0; k < 300; ++k) {
    pfmc::Engine e = pfmc::make_engine(24, k, pfmc::StreamTag::terrain, 0);
    pfmc::Engine replay = e;
    const pfmc::FamilyDraw fd = pfmc::draw_family(fam, line.a, line.b, e);
    ASSERT_EQ(fd.kind, FamilyKind::wall_gap);
    ASSERT_EQ(fd.peaks.size(), 4u);
    // Instance draws: count and lateral are fixed (no draw); along, side, spacing (fixed), gap.
    boost::random::uniform_real_distribution<double> u01(0.0, 1.0);
    const double along = fam.along.sample(replay);
    const double side = u01(replay) < 0.5 ? 1.0 : -1.0;
    const double gap = fam.gap_m.sample(replay);
    const auto& p = fd.peaks;  // 0, 1: the left wall, innermost first; 2, 3: the right wall
    const double s_left = p[0].xs_m, s_right = p[2].xs_m;
    const double derived = line.lateral_m(p[0]) - line.lateral_m(p[2]) - (s_left + s_right);
    EXPECT_NEAR(derived, gap, 1e-9) << "run " << k;
    EXPECT_NEAR(0.5 * ((line.lateral_m(p[0]) - s_left) + (line.lateral_m(p[2]) + s_right)), side * 40.0, 1e-9);
    left_centred += side > 0;
    EXPECT_NEAR(line.lateral_m(p[1]) - line.lateral_m(p[0]), 200.0, 1e-9);
    EXPECT_NEAR(line.lateral_m(p[2]) - line.lateral_m(p[3]), 200.0, 1e-9);
    for (const pfmc::Peak& q : p) EXPECT_NEAR(line.along_m(q), along * line.len, 1e-9);
    lo = std::min(lo, derived);
    hi = std::max(hi, derived);
  }
  EXPECT_LT(lo, 110.0);
  EXPECT_GT(hi, 290.0);
  EXPECT_GT(left_centred, 100);
  EXPECT_LT(left_centred, 200);
}

TEST(TerrainFamily, RidgeRunsAtTheDrawnAngleToThePath) {
  const pfmc::Campaign c = parse(paper_campaign(1, 1));
  const Line line(c.base);
  for (double angle : {0.0, 35.0, 90.0, -60.0, 135.0}) {
    const pfmc::TerrainFamily fam = family_of({{"kind", "ridge"},
                                               {"count", 5},
                                               {"spacing_m", 150},
                                               {"angle_deg", angle},
                                               {"lateral_m", uniform(0, 200)}});
    for (std::uint64_t k = 0; k < 50; ++k) {
      pfmc::Engine e = pfmc::make_engine(25, k, pfmc::StreamTag::terrain, 0);
      const pfmc::FamilyDraw fd = pfmc::draw_family(fam, line.a, line.b, e);
      ASSERT_EQ(fd.peaks.size(), 5u);
      Vec2 mean = Vec2::Zero();
      for (std::size_t i = 0; i < 5; ++i) {
        const Vec2 p(fd.peaks[i].x_m, fd.peaks[i].y_m);
        mean += p / 5.0;
        if (i == 0) continue;
        const Vec2 d = p - Vec2(fd.peaks[i - 1].x_m, fd.peaks[i - 1].y_m);
        EXPECT_NEAR(d.norm(), 150.0, 1e-9);
        const double got = std::atan2(d.dot(line.n), d.dot(line.u)) * 180.0 / M_PI;
        EXPECT_NEAR(std::remainder(got - angle, 360.0), 0.0, 1e-9) << "angle " << angle << " run " << k;
      }
      // The chain is centred at the drawn along-fraction and lateral offset.
      const double f = (mean - line.a).dot(line.u) / line.len, l = (mean - line.a).dot(line.n);
      EXPECT_GE(f, 0.35 - 1e-12);
      EXPECT_LT(f, 0.75 + 1e-12);
      EXPECT_LT(std::abs(l), 200.0 + 1e-9);
    }
  }
}

TEST(TerrainFamily, KindsAreDrawnInProportionToTheirWeights) {
  const pfmc::TerrainFamily fam =
      family_of({{"kinds", {"on_path", "beside", "across", "wall_gap", "ridge"}}, {"weights", {1, 3, 0, 2, 2}}});
  const pfmc::Campaign c = parse(paper_campaign(1, 1));
  const Line line(c.base);
  int seen[5] = {0, 0, 0, 0, 0};
  const int n = 8000;
  pfmc::Engine e = pfmc::make_engine(26, 0, pfmc::StreamTag::terrain, 0);
  for (int k = 0; k < n; ++k) ++seen[static_cast<int>(pfmc::draw_family(fam, line.a, line.b, e).kind)];
  const double p[5] = {1.0 / 8, 3.0 / 8, 0.0, 2.0 / 8, 2.0 / 8};
  for (int i = 0; i < 5; ++i) {
    const double sd = std::sqrt(p[i] * (1 - p[i]) / n);
    EXPECT_NEAR(seen[i] / double(n), p[i], 4 * sd + 1e-12) << "kind " << i;
  }
  EXPECT_EQ(seen[2], 0) << "a kind of weight 0 was drawn";
}

TEST(TerrainFamily, EveryKindConsumesTheSameDraws) {
  // Documented: the draws of an instance do not depend on the kind drawn.
  const pfmc::TerrainFamily fam = family_of({{"kinds", {"on_path", "beside", "across", "wall_gap", "ridge"}},
                                             {"count", uniform(1, 6)},
                                             {"along", uniform(0.3, 0.7)},
                                             {"lateral_m", uniform(0, 400)},
                                             {"spacing_m", uniform(100, 300)},
                                             {"gap_m", uniform(50, 250)},
                                             {"angle_deg", uniform(-90, 90)},
                                             {"height_m", uniform(800, 1600)},
                                             {"scale_m", uniform(150, 250)}});
  const pfmc::Campaign c = parse(paper_campaign(1, 1));
  const Line line(c.base);
  for (std::uint64_t k = 0; k < 40; ++k) {
    const pfmc::Engine start = pfmc::make_engine(27, k, pfmc::StreamTag::terrain, 0);
    std::set<std::uint64_t> next;
    std::set<std::size_t> sizes;
    for (int kind = 0; kind < 5; ++kind) {
      pfmc::Engine e = start;
      const pfmc::FamilyDraw fd = pfmc::draw_family(fam, line.a, line.b, e, kind);
      EXPECT_EQ(static_cast<int>(fd.kind), kind);
      sizes.insert(fd.peaks.size());
      next.insert(e());
    }
    EXPECT_EQ(next.size(), 1u) << "run " << k << ": the kinds left the stream in different places";
    EXPECT_EQ(sizes.size(), 2u) << "wall_gap has two walls of count peaks, the others count peaks";
  }
}

TEST(TerrainFamily, SameRunSamePeaksOtherRunsOtherPeaks) {
  const json cj = with_family(paper_campaign(28, 100), {{"kinds", {"on_path", "across", "ridge"}},
                                                        {"count", uniform(1, 4)},
                                                        {"lateral_m", uniform(0, 200)},
                                                        {"angle_deg", uniform(30, 150)},
                                                        {"height_m", uniform(900, 1500)}});
  const pfmc::Campaign c = parse(cj), again = parse(cj);
  std::set<double> first_x;
  for (std::uint64_t k = 0; k < 100; ++k) {
    const pfmc::RunDraws a = pfmc::draw_run(c.dispersions, c.base, c.seed, k);
    const pfmc::RunDraws b = pfmc::draw_run(again.dispersions, again.base, again.seed, k);
    ASSERT_EQ(a.family_peaks.size(), b.family_peaks.size());
    ASSERT_GE(a.family_peaks.size(), 1u);
    EXPECT_EQ(a.family_kind, b.family_kind);
    EXPECT_EQ(a.terrain_redraws, b.terrain_redraws);
    for (std::size_t i = 0; i < a.family_peaks.size(); ++i) {
      EXPECT_EQ(a.family_peaks[i].x_m, b.family_peaks[i].x_m);
      EXPECT_EQ(a.family_peaks[i].y_m, b.family_peaks[i].y_m);
      EXPECT_EQ(a.family_peaks[i].height_m, b.family_peaks[i].height_m);
      EXPECT_EQ(a.family_peaks[i].xs_m, b.family_peaks[i].xs_m);
    }
    first_x.insert(a.family_peaks[0].x_m);
    // Common random numbers: both cases record the same terrain.
    EXPECT_EQ(pfmc::sampled_inputs(c, k, 0), pfmc::sampled_inputs(c, k, 1)) << "run " << k;
  }
  EXPECT_EQ(first_x.size(), 100u) << "two runs drew the same first family peak";
  // Another campaign seed, other peaks.
  json other = cj;
  other["seed"] = 29;
  const pfmc::Campaign d = parse(other);
  int same = 0;
  for (std::uint64_t k = 0; k < 100; ++k)
    same += first_x.count(pfmc::draw_run(d.dispersions, d.base, d.seed, k).family_peaks[0].x_m) > 0;
  EXPECT_EQ(same, 0);
}

TEST(TerrainFamily, CampaignsWithoutAFamilyDrawWhatTheyDrewBefore) {
  // The inputs of 200 runs of a campaign with jitter and random peaks (corridor
  // and region) as the code before terrain families drew them (commit 4204e21,
  // pfmc campaign --dry-run, Boost 1.74): config_hash of the array of their
  // "inputs". The family draws come after these, so these may never move.
  json cj = paper_campaign(7, 300);
  cj["dispersions"]["terrain"]["random_peaks"] = {{"count", {{"dist", "choice"}, {"values", {0, 1, 2}}}},
                                                  {"height_m", uniform(200, 500)},
                                                  {"scale_m", 150},
                                                  {"region_x_m", {-3000, 3000}},
                                                  {"region_y_m", {-3000, 3000}},
                                                  {"corridor_probability", 0.5}};
  const pfmc::Campaign c = parse(cj);
  json all = json::array();
  int redrawn = 0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const json in = pfmc::sampled_inputs(c, k, 0);
    EXPECT_FALSE(in["terrain"].contains("family")) << "run " << k;
    redrawn += in["terrain"]["redraws"].get<int>() > 0;
    all.push_back(in);
  }
  EXPECT_EQ(pfmc::config_hash(all), "c4e169e7e815f8cc");
  EXPECT_GT(redrawn, 20) << "the pinned runs should include redrawn terrain";

  // With a family added, a run whose first sample is accepted in both keeps
  // every earlier draw: the jitter and the random peaks.
  const pfmc::Campaign f = parse(with_family(cj, {{"kind", "beside"}, {"lateral_m", uniform(300, 600)}, {"height_m", 1000}}));
  int compared = 0;
  for (std::uint64_t k = 0; k < 200; ++k) {
    const pfmc::RunDraws a = pfmc::draw_run(c.dispersions, c.base, c.seed, k);
    const pfmc::RunDraws b = pfmc::draw_run(f.dispersions, f.base, f.seed, k);
    if (a.terrain_redraws != 0 || b.terrain_redraws != 0) continue;
    ++compared;
    EXPECT_EQ(a.peak_height_scale, b.peak_height_scale) << "run " << k;
    EXPECT_EQ(a.peak_dx_m, b.peak_dx_m) << "run " << k;
    EXPECT_EQ(a.peak_dy_m, b.peak_dy_m) << "run " << k;
    ASSERT_EQ(a.extra_peaks.size(), b.extra_peaks.size()) << "run " << k;
    for (std::size_t i = 0; i < a.extra_peaks.size(); ++i) EXPECT_EQ(a.extra_peaks[i].x_m, b.extra_peaks[i].x_m);
    EXPECT_EQ(b.family_peaks.size(), 1u);
  }
  EXPECT_GT(compared, 100);
}

TEST(TerrainFamily, EveryAcceptedTerrainKeepsTheTargetAndTheReleasePointsClear) {
  // Tall, wide peaks of every kind, some placed near both ends of the line:
  // many samples break a rule and are redrawn; none that is kept does.
  const pfmc::Campaign c = parse(with_family(paper_campaign(30, 500), {{"kinds", {"on_path", "beside", "across", "wall_gap", "ridge"}},
                                                                       {"count", uniform(1, 4)},
                                                                       {"along", uniform(0.0, 1.0)},
                                                                       {"lateral_m", uniform(0, 400)},
                                                                       {"spacing_m", uniform(150, 400)},
                                                                       {"gap_m", uniform(50, 300)},
                                                                       {"angle_deg", uniform(0, 180)},
                                                                       {"height_m", uniform(1000, 1950)},
                                                                       {"scale_m", uniform(150, 300)}}));
  const pfmc::Dispersions& d = c.dispersions;
  int redrawn = 0, in_the_way = 0;
  std::set<FamilyKind> kinds;
  for (std::uint64_t k = 0; k < 500; ++k) {
    const pfmc::RunDraws dr = pfmc::draw_run(d, c.base, c.seed, k);
    redrawn += dr.terrain_redraws > 0;
    kinds.insert(dr.family_kind);
    for (std::size_t cs = 0; cs < c.cases.size(); ++cs) {
      const pfmc::Scenario& sc = c.cases[cs].scenario;
      const pfmc::TerrainParams t = pfmc::apply_draws(dr, sc, c.seed, k).terrain;
      ASSERT_EQ(t.peaks.size(), 3 + dr.family_peaks.size());
      for (int i = 0; i < sc.n_parafoils; ++i) {
        const Vec2 aim = sc.target_m.head<2>() + sc.formation.landing_offsets_m[i];
        EXPECT_LE(pfmc::terrain_height_m(t, aim.x(), aim.y()) - t.base_m, d.max_height_at_aim_m) << "run " << k;
        for (const pfmc::Peak& p : t.peaks) EXPECT_GE((Vec2(p.x_m, p.y_m) - aim).norm(), d.aim_clearance_m) << "run " << k;
        const pfmc::Vec3 r = c.base.release[i].p_m;
        EXPECT_LE(pfmc::terrain_height_m(t, r.x(), r.y()), r.z() - d.release_clearance_m) << "run " << k << " parafoil " << i;
      }
    }
    // Are the peaks in the way? The terrain somewhere on the line above 1000 m.
    const Line line(c.base);
    double top = 0.0;
    const pfmc::TerrainParams t = pfmc::apply_draws(dr, c.base, c.seed, k).terrain;
    for (int s = 0; s <= 100; ++s) {
      const Vec2 q = line.a + (s / 100.0) * (line.b - line.a);
      top = std::max(top, pfmc::terrain_height_m(t, q.x(), q.y()));
    }
    in_the_way += top > 1000.0;
  }
  EXPECT_EQ(kinds.size(), 5u);
  EXPECT_GT(redrawn, 100) << "the test did not exercise rejection";
  EXPECT_GT(in_the_way, 150) << "too few terrains put high ground on the line";
}

TEST(TerrainFamily, TheRecordNamesTheKindAndTheFamilysPeaks) {
  json cj = with_family(paper_campaign(31, 30), {{"kinds", {"across", "wall_gap"}}, {"count", 2}, {"height_m", 1300}});
  cj["dispersions"]["terrain"]["random_peaks"] = {{"count", {{"dist", "choice"}, {"values", {0, 1}}}},
                                                  {"height_m", 300},
                                                  {"region_x_m", {-3000, -2000}},
                                                  {"region_y_m", {-3000, -2000}}};
  const pfmc::Campaign c = parse(cj);
  std::set<std::string> kinds;
  for (std::uint64_t k = 0; k < 30; ++k) {
    const pfmc::RunDraws dr = pfmc::draw_run(c.dispersions, c.base, c.seed, k);
    const json in = pfmc::sampled_inputs(c, k, 1);
    const json& fam = in["terrain"]["family"];
    ASSERT_TRUE(fam.is_object()) << in["terrain"].dump();
    kinds.insert(fam["kind"].get<std::string>());
    EXPECT_EQ(fam["kind"], pfmc::name_of(pfmc::kFamilyKinds, dr.family_kind));
    EXPECT_EQ(fam["first_peak"], 3 + dr.extra_peaks.size());
    EXPECT_EQ(fam["n_peaks"], dr.family_peaks.size());
    EXPECT_EQ(fam["n_peaks"], fam["kind"] == "wall_gap" ? 4 : 2);
    EXPECT_EQ(in["terrain"]["n_peaks"], 3 + dr.extra_peaks.size() + dr.family_peaks.size());
    for (std::size_t i = 0; i < dr.family_peaks.size(); ++i) {
      const json& p = in["terrain"]["peaks"][fam["first_peak"].get<std::size_t>() + i];
      EXPECT_EQ(p["x_m"].get<double>(), dr.family_peaks[i].x_m);
      EXPECT_EQ(p["height_m"].get<double>(), 1300.0);
    }
  }
  EXPECT_EQ(kinds, (std::set<std::string>{"across", "wall_gap"}));
}

namespace {

std::string load_error(const json& c) {
  try {
    parse(c);
  } catch (const pfmc::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(TerrainFamilyFile, AFamilyOnTheTargetIsRefusedWithThePointer) {
  // Geometry known up front: every on_path centre within 250 m of the leader's aim.
  std::string err = load_error(with_family(paper_campaign(1, 10), {{"kind", "on_path"}, {"along", uniform(0.9, 1.0)}}));
  EXPECT_NE(err.find("inline: /dispersions/terrain/family: expected a family that leaves the aim points clear"), std::string::npos)
      << err;
  EXPECT_NE(err.find("within aim_clearance_m (250 m)"), std::string::npos) << err;
  // Found by the trial: a wall across the line 250–330 m short of the target
  // leaves no aim point below 5 m of terrain.
  err = load_error(with_family(paper_campaign(1, 10),
                               {{"kind", "across"}, {"count", 5}, {"spacing_m", 150}, {"along", uniform(0.8, 0.85)}}));
  EXPECT_NE(err.find("inline: /dispersions/terrain/family: expected a family that leaves the release points and the target clear"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("got 0 of 200 trial terrains were acceptable (0 with peaks within aim_clearance_m of an aim, 200 above "
                     "max_height_at_aim_m at an aim"),
            std::string::npos)
      << err;
  // A ridge straight across the path through the release points (along-fractions 0.11–0.13).
  err = load_error(with_family(paper_campaign(1, 10), {{"kind", "ridge"}, {"count", 9}, {"angle_deg", 90}, {"along", 0.12},
                                                      {"spacing_m", 150}, {"height_m", 2500}}));
  EXPECT_NE(err.find("/dispersions/terrain/family:"), std::string::npos) << err;
  EXPECT_NE(err.find("within release_clearance_m of a release point"), std::string::npos) << err;
  // Of several kinds, the one that cannot be placed is named.
  err = load_error(with_family(paper_campaign(1, 10), {{"kinds", {"beside", "on_path"}}, {"along", uniform(0.97, 1.0)},
                                                      {"lateral_m", uniform(800, 1000)}}));
  EXPECT_NE(err.find("inline: /dispersions/terrain/family/kinds/1: expected"), std::string::npos) << err;
  EXPECT_EQ(err.find("/kinds/0"), std::string::npos) << err;
  // A family that fits passes.
  EXPECT_EQ(load_error(with_family(paper_campaign(1, 10), {{"kind", "on_path"}})), "");
  // Through the command line: exit 2, the file and the pointer.
  const fs::path dir = pfmc_test::scratch();
  const fs::path f = dir / "target.json";
  std::ofstream(f) << with_family(paper_campaign(1, 10), {{"kind", "on_path"}, {"along", uniform(0.95, 1.0)}}).dump(2);
  const pfmc_test::Result r = pfmc_test::run_pfmc("validate " + f.string(), dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(f.string() + ": /dispersions/terrain/family: expected"), std::string::npos) << r.err;
}

TEST(TerrainFamilyFile, BadFieldsNameTheKeyAndWhatWasExpected) {
  struct Bad {
    json family;
    const char* pointer;
    const char* expected;
  };
  const std::vector<Bad> bad = {
      {{{"kind", "spiral"}}, "/dispersions/terrain/family/kind", "one of \"on_path\" \"beside\" \"across\" \"wall_gap\" \"ridge\""},
      {json::object(), "/dispersions/terrain/family/kind", "either \"kind\""},
      {{{"kind", "ridge"}, {"kinds", json::array({"ridge"})}}, "/dispersions/terrain/family/kind", "not both"},
      {{{"kinds", {"ridge", "across"}}, {"weights", json::array({1})}}, "/dispersions/terrain/family/weights", "an array of 2 weights"},
      {{{"kinds", {"ridge", "across"}}, {"weights", {0, 0}}}, "/dispersions/terrain/family/weights", "at least one positive"},
      {{{"kinds", {"ridge", 3}}}, "/dispersions/terrain/family/kinds/1", "one of"},
      {{{"kind", "ridge"}, {"weights", json::array({1})}}, "/dispersions/terrain/family/weights", "only with \"kinds\""},
      {{{"kind", "across"}, {"count", 0}}, "/dispersions/terrain/family/count", "a number >= 1 and <= 10"},
      {{{"kind", "across"}, {"along", uniform(0.5, 1.5)}}, "/dispersions/terrain/family/along/max", "<= 1"},
      {{{"kind", "beside"}, {"lateral_m", {{"dist", "normal"}, {"mean", 300}, {"std", 50}}}},
       "/dispersions/terrain/family/lateral_m/dist", "use truncated_normal"},
      {{{"kind", "across"}, {"spacing_m", 0}}, "/dispersions/terrain/family/spacing_m", "> 0"},
      {{{"kind", "wall_gap"}, {"gap_m", -10}}, "/dispersions/terrain/family/gap_m", ">= 0"},
      {{{"kind", "ridge"}, {"angle_deg", 400}}, "/dispersions/terrain/family/angle_deg", "<= 360"},
      {{{"kind", "ridge"}, {"height_m", -5}}, "/dispersions/terrain/family/height_m", "> 0"},
      {{{"kind", "ridge"}, {"scale_m", "wide"}}, "/dispersions/terrain/family/scale_m", "an object"},
      {{{"kind", "ridge"}, {"colour", "red"}}, "/dispersions/terrain/family/colour", "no unknown keys"},
      {json::array(), "/dispersions/terrain/family", "an object"},
  };
  for (const Bad& b : bad) {
    const std::string err = load_error(with_family(paper_campaign(1, 10), b.family));
    const std::string want = std::string("inline: ") + b.pointer + ": expected ";
    EXPECT_NE(err.find(want), std::string::npos) << b.family.dump() << ":\n" << err;
    EXPECT_NE(err.find(b.expected), std::string::npos) << b.family.dump() << ":\n" << err;
  }
}
