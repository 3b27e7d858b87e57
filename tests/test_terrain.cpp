// Terrain of Eq. 9 and the obstacles it makes for the SVV (docs/model.md §4).
// Every expected number is worked out by hand in the comment next to it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/terrain.hpp"

namespace {

using pfmc::ObstacleModel;
using pfmc::Obstacle;
using pfmc::Peak;
using pfmc::TerrainParams;
using pfmc::Vec2;

Peak make_peak(double x, double y, double h, double xs, double ys, double cyl = 0.0) {
  Peak p;
  p.x_m = x;
  p.y_m = y;
  p.height_m = h;
  p.xs_m = xs;
  p.ys_m = ys;
  p.cylinder_radius_m = cyl;
  return p;
}

// One isotropic peak of the paper's scenario: 600 m high, scale 180 m, at (1000, 700).
TerrainParams one_peak(double base_m = 0.0) {
  TerrainParams t;
  t.base_m = base_m;
  t.clearance_margin_m = 50.0;
  t.foot_fraction = 0.05;
  t.peaks = {make_peak(1000.0, 700.0, 600.0, 180.0, 180.0, 250.0)};
  return t;
}

}  // namespace

// ---------------------------------------------------------------- Eq. 9 height

TEST(Terrain, HeightAtPeakCentreIsBasePlusPeak_Eq9) {
  const TerrainParams t = one_peak(100.0);
  // exp(0) = 1: h = h0 + h_1 = 100 + 600 = 700.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 1000.0, 700.0), 700.0, 1e-9);
}

TEST(Terrain, HeightOneScaleLengthAwayIsHOverE_Eq9) {
  const TerrainParams t = one_peak(100.0);
  // (x - x0)/xs = 180/180 = 1 → h = 100 + 600·e^-1 = 100 + 220.7276647028654 = 320.7276647028654.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 1180.0, 700.0), 320.7276647028654, 1e-9);
  // Same along y (and on the other side): 320.7276647028654.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 1000.0, 520.0), 320.7276647028654, 1e-9);
  // Diagonal (180/√2, 180/√2): u² + v² = 1/2 + 1/2 = 1 → the same height again.
  const double a = 180.0 / std::sqrt(2.0);
  EXPECT_NEAR(pfmc::terrain_height_m(t, 1000.0 + a, 700.0 - a), 320.7276647028654, 1e-9);
}

TEST(Terrain, AnisotropicPeakUsesSeparateScales_Eq9) {
  TerrainParams t;
  t.base_m = 0.0;
  t.peaks = {make_peak(0.0, 0.0, 500.0, 100.0, 300.0)};
  // (100, 0): u = 1, v = 0 → 500·e^-1 = 183.9397205857212.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 100.0, 0.0), 183.9397205857212, 1e-9);
  // (0, 300): u = 0, v = 1 → 500·e^-1 = 183.9397205857212 (300 m along y is one ys).
  EXPECT_NEAR(pfmc::terrain_height_m(t, 0.0, 300.0), 183.9397205857212, 1e-9);
  // (0, 100): v = 1/3, v² = 1/9 → 500·e^(-1/9) = 447.4196584071849; not 500/e as an isotropic 100 m peak would give.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 0.0, 100.0), 447.4196584071849, 1e-9);
  // (50, 150): u² + v² = 0.25 + 0.25 = 0.5 → 500·e^-0.5 = 303.2653298563167.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 50.0, 150.0), 303.2653298563167, 1e-9);
  // (100, 300): u² + v² = 2 → 500·e^-2 = 67.66764161830635.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 100.0, 300.0), 67.66764161830635, 1e-9);
}

TEST(Terrain, PeaksAddUp_Eq9) {
  TerrainParams t;
  t.base_m = 20.0;
  t.peaks = {make_peak(0.0, 0.0, 300.0, 100.0, 100.0), make_peak(200.0, 0.0, 100.0, 100.0, 100.0)};
  // At (100, 0) each peak is one scale away: 20 + 300/e + 100/e = 20 + 400·0.36787944117144233
  // = 20 + 147.15177646857693 = 167.15177646857693.
  EXPECT_NEAR(pfmc::terrain_height_m(t, 100.0, 0.0), 167.15177646857693, 1e-9);
}

TEST(Terrain, WidestObstacleIsTheFootContourOrTheCylinder_Eq9) {
  pfmc::TerrainParams t;  // κ = 0.05
  t.peaks = {make_peak(0.0, 0.0, 300.0, 100.0, 100.0)};
  // The foot contour s·sqrt(ln(1/κ)) = 100·sqrt(ln 20) = 100·1.7308183826022854; it is also
  // what obstacle_radius_m gives at the foot.
  EXPECT_NEAR(pfmc::widest_obstacle_radius_m(t, t.peaks[0]), 173.08183826022854, 1e-9);
  EXPECT_NEAR(pfmc::widest_obstacle_radius_m(t, t.peaks[0]), pfmc::obstacle_radius_m(t, t.peaks[0], 60.0), 1e-9);
  t.obstacle_model = pfmc::ObstacleModel::cylinder;
  t.peaks[0].cylinder_radius_m = 120.0;
  EXPECT_NEAR(pfmc::widest_obstacle_radius_m(t, t.peaks[0]), 120.0, 1e-12);
}

// ------------------------------------------------------- obstacle radius r(z), §4

TEST(Terrain, ObstacleRadiusIsContourAtZMinusClearance_Eq9) {
  const TerrainParams t = one_peak(0.0);
  const Peak& pk = t.peaks[0];
  // z = 350, c = 50 → contour level 300 above h0; ζ = max(300, 0.05·600 = 30) = 300;
  // r = 180·sqrt(ln(600/300)) = 180·sqrt(0.6931471805599453) = 180·0.8325546111576977 = 149.8598300083856.
  const double r = pfmc::obstacle_radius_m(t, pk, 350.0);
  EXPECT_NEAR(r, 149.8598300083856, 1e-9);
  // Cross-check with Eq. 9: the terrain at distance r from the centre is exactly the contour level 300.
  EXPECT_NEAR(pfmc::terrain_height_m(t, pk.x_m + r, pk.y_m), 300.0, 1e-9);
  // The base height shifts everything: h0 = 200, z = 550 gives the same level 300 and radius.
  const TerrainParams t2 = one_peak(200.0);
  EXPECT_NEAR(pfmc::obstacle_radius_m(t2, t2.peaks[0], 550.0), 149.8598300083856, 1e-9);
}

TEST(Terrain, ObstacleRadiusStopsGrowingAtFoot_Eq9) {
  const TerrainParams t = one_peak(0.0);
  const Peak& pk = t.peaks[0];
  // Foot ζ = κ·h = 0.05·600 = 30; r_foot = 180·sqrt(ln 20) = 180·1.7308183826022854 = 311.5473088684114.
  // z = 60: level 10 < 30 → floored at ζ = 30.
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 60.0), 311.5473088684114, 1e-9);
  // z = 80: level exactly 30 → same radius (the floor is continuous).
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 80.0), 311.5473088684114, 1e-9);
  // z = 0 (below h0 + c): level −50, still the foot contour, not a NaN or an ever wider circle.
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 0.0), 311.5473088684114, 1e-9);
  // z = 110: level 60 > 30 → r = 180·sqrt(ln 10) = 180·1.5174271293851465 = 273.13688328932637 < r_foot.
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 110.0), 273.13688328932637, 1e-9);
}

TEST(Terrain, ObstacleInactiveAboveTopPlusClearance_Eq9) {
  const TerrainParams t = one_peak(0.0);
  const Peak& pk = t.peaks[0];
  // Top 600 + c 50 = 650: at z = 650 the level equals h_i → not an obstacle (negative).
  EXPECT_LT(pfmc::obstacle_radius_m(t, pk, 650.0), 0.0);
  EXPECT_LT(pfmc::obstacle_radius_m(t, pk, 2000.0), 0.0);
  // Just below: z = 649 → level 599, r = 180·sqrt(ln(600/599)) = 180·sqrt(0.0016680571) = 7.351533857813839
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 649.0), 7.351533857813839, 1e-9);
}

TEST(Terrain, CylinderModelHasFixedRadius_Eq9) {
  TerrainParams t = one_peak(0.0);
  t.obstacle_model = ObstacleModel::cylinder;
  const Peak& pk = t.peaks[0];
  // Cylinder radius 250 m at any altitude below top + c (650 m), negative above.
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 60.0), 250.0, 1e-12);
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 350.0), 250.0, 1e-12);
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, pk, 640.0), 250.0, 1e-12);
  EXPECT_LT(pfmc::obstacle_radius_m(t, pk, 700.0), 0.0);
}

TEST(Terrain, AnisotropicRadiusUsesGeometricMeanScale_Eq9) {
  TerrainParams t;
  t.base_m = 0.0;
  t.clearance_margin_m = 50.0;
  t.foot_fraction = 0.05;
  t.peaks = {make_peak(0.0, 0.0, 600.0, 100.0, 400.0)};
  // s = sqrt(100·400) = 200; level 300 → r = 200·sqrt(ln 2) = 200·0.8325546111576977 = 166.51092223153954.
  EXPECT_NEAR(pfmc::obstacle_radius_m(t, t.peaks[0], 350.0), 166.51092223153954, 1e-9);
}

// ------------------------------------------------------------ active_obstacles

TEST(Terrain, ActiveObstacleDistanceAndOutwardNormalIsotropic_Eq9) {
  const TerrainParams t = one_peak(0.0);
  Obstacle out[1];
  // p = centre + (120, −160): d = sqrt(120² + 160²) = 200, outward normal (0.6, −0.8).
  const int n = pfmc::active_obstacles(t, Vec2(1120.0, 540.0), 350.0, 200.0, out);
  ASSERT_EQ(n, 1);
  EXPECT_EQ(out[0].peak, 0);
  EXPECT_NEAR(out[0].distance_m, 200.0, 1e-9);
  EXPECT_NEAR(out[0].radius_m, 149.8598300083856, 1e-9);  // as in ObstacleRadiusIsContourAtZMinusClearance
  EXPECT_NEAR(out[0].away.x(), 0.6, 1e-12);
  EXPECT_NEAR(out[0].away.y(), -0.8, 1e-12);
}

TEST(Terrain, ActiveObstacleAnisotropicDistanceAndContourNormal_Eq9) {
  TerrainParams t;
  t.base_m = 0.0;
  t.clearance_margin_m = 50.0;
  t.foot_fraction = 0.05;
  t.peaks = {make_peak(0.0, 0.0, 600.0, 100.0, 400.0)};
  Obstacle out[1];
  // p = (50, 200): u = 0.5, v = 0.5 → d = s·sqrt(u²+v²) = 200·sqrt(0.5) = 141.4213562373095.
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(50.0, 200.0), 350.0, 500.0, out), 1);
  EXPECT_NEAR(out[0].distance_m, 141.4213562373095, 1e-9);
  // Outward normal of the ellipse u²+v² = const: ∝ (x/xs², y/ys²) = (50/1e4, 200/1.6e5) = (0.005, 0.00125)
  // ∝ (4, 1) → (4, 1)/sqrt(17) = (0.9701425001453319, 0.24253562503633297).
  // (The radial direction would be (1, 4)/sqrt(17): the contour normal is not radial.)
  EXPECT_NEAR(out[0].away.x(), 0.9701425001453319, 1e-12);
  EXPECT_NEAR(out[0].away.y(), 0.24253562503633297, 1e-12);
  // The normal points down the slope: −∇h by central differences has the same direction.
  const double e = 1e-3;
  const Vec2 grad((pfmc::terrain_height_m(t, 50.0 + e, 200.0) - pfmc::terrain_height_m(t, 50.0 - e, 200.0)) / (2 * e),
                  (pfmc::terrain_height_m(t, 50.0, 200.0 + e) - pfmc::terrain_height_m(t, 50.0, 200.0 - e)) / (2 * e));
  const Vec2 down = -grad.normalized();
  EXPECT_NEAR(down.x(), out[0].away.x(), 1e-6);
  EXPECT_NEAR(down.y(), out[0].away.y(), 1e-6);
  // On the level-300 contour d equals r on both axes: (100·sqrt(ln 2), 0) and (0, 400·sqrt(ln 2)),
  // both d = 200·sqrt(ln 2) = 166.51092223153954 = r.
  const double q = std::sqrt(std::log(2.0));
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(100.0 * q, 0.0), 350.0, 500.0, out), 1);
  EXPECT_NEAR(out[0].distance_m, 166.51092223153954, 1e-9);
  EXPECT_NEAR(out[0].radius_m, 166.51092223153954, 1e-9);
  EXPECT_NEAR(out[0].away.x(), 1.0, 1e-12);
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(0.0, 400.0 * q), 350.0, 500.0, out), 1);
  EXPECT_NEAR(out[0].distance_m, 166.51092223153954, 1e-9);
  EXPECT_NEAR(out[0].away.y(), 1.0, 1e-12);
}

TEST(Terrain, ActiveObstaclesSkipFarAndLowPeaks_Eq9) {
  TerrainParams t;
  t.base_m = 0.0;
  t.clearance_margin_m = 50.0;
  t.foot_fraction = 0.05;
  t.peaks = {make_peak(0.0, 0.0, 600.0, 180.0, 180.0),      // near, active
             make_peak(5000.0, 0.0, 900.0, 200.0, 200.0),   // 5 km away: far outside any reach
             make_peak(-300.0, 0.0, 200.0, 180.0, 180.0),   // top 200 + c 50 = 250 < z = 350: ignored
             make_peak(0.0, 400.0, 800.0, 100.0, 100.0)};   // near, active
  std::vector<Obstacle> out(t.peaks.size());
  // p = (0, 200), z = 350, reach 250.
  // Peak 0: d = 200, r = 149.86 → d ≤ r + 250 → in.
  // Peak 1: d = sqrt(5000² + 200²) = 5004.0 ≫ r + 250 → out.
  // Peak 2: level 300 ≥ 200 → out whatever the distance (d = 360.6).
  // Peak 3: d = 200, level 300 of 800, r = 100·sqrt(ln(8/3)) = 100·0.9903682 = 99.03682 → in.
  const int n = pfmc::active_obstacles(t, Vec2(0.0, 200.0), 350.0, 250.0, out.data());
  ASSERT_EQ(n, 2);
  EXPECT_EQ(out[0].peak, 0);
  EXPECT_EQ(out[1].peak, 3);
  EXPECT_NEAR(out[1].radius_m, 99.03682411162659, 1e-9);
  EXPECT_NEAR(out[1].away.y(), -1.0, 1e-12);  // p is south of peak 3's centre
}

TEST(Terrain, ActiveObstaclesRespectReach_Eq9) {
  const TerrainParams t = one_peak(0.0);
  Obstacle out[1];
  // p = centre + (400, 0), z = 350: r = 149.8598, d = 400.
  // reach 200: r + reach = 349.86 < 400 → skipped.
  EXPECT_EQ(pfmc::active_obstacles(t, Vec2(1400.0, 700.0), 350.0, 200.0, out), 0);
  // reach 260: r + reach = 409.86 ≥ 400 → included.
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(1400.0, 700.0), 350.0, 260.0, out), 1);
  EXPECT_NEAR(out[0].distance_m, 400.0, 1e-9);
  // Above top + c (z = 700) nothing is active even right over the summit.
  EXPECT_EQ(pfmc::active_obstacles(t, Vec2(1000.0, 700.0), 700.0, 1000.0, out), 0);
}

TEST(Terrain, ObstacleFinderMatchesHandValues_Eq9) {
  TerrainParams t = one_peak(0.0);
  t.peaks.push_back(make_peak(5000.0, 0.0, 900.0, 200.0, 200.0));  // far away
  const pfmc::ObstacleFinder finder(t);
  Obstacle out[2];
  // Same point as ActiveObstacleDistanceAndOutwardNormalIsotropic: d = 200, r = 149.8598300083856,
  // r_p = (0.6, −0.8); the far peak is skipped.
  ASSERT_EQ(finder.find(Vec2(1120.0, 540.0), 350.0, 200.0, out), 1);
  EXPECT_EQ(out[0].peak, 0);
  EXPECT_NEAR(out[0].distance_m, 200.0, 1e-9);
  EXPECT_NEAR(out[0].radius_m, 149.8598300083856, 1e-9);
  EXPECT_NEAR(out[0].away.x(), 0.6, 1e-12);
  EXPECT_NEAR(out[0].away.y(), -0.8, 1e-12);
  // Near the foot (z = 60, r = 311.5473088684114) at d = 400 with reach 100: 411.5 ≥ 400 → in.
  ASSERT_EQ(finder.find(Vec2(1400.0, 700.0), 60.0, 100.0, out), 1);
  EXPECT_NEAR(out[0].radius_m, 311.5473088684114, 1e-9);
  // The same with reach 80: 391.5 < 400 → out.
  EXPECT_EQ(finder.find(Vec2(1400.0, 700.0), 60.0, 80.0, out), 0);
}

TEST(Terrain, CheapUpperBoundIsAboveTheHeightEverywhere_Eq9) {
  pfmc::TerrainParams t;
  t.base_m = 10.0;
  t.peaks = {{0.0, 0.0, 900.0, 180.0, 120.0, 0.0}, {400.0, 100.0, 500.0, 100.0, 100.0, 0.0}};
  // At a peak centre the bound is exact for that peak; the other (q = 16 + 1 = 17) adds
  // 500/(1 + 17 + 144.5 + 818.83…) = 500/981.33… → 10 + 900 + 0.50951… .
  EXPECT_NEAR(pfmc::terrain_upper_bound_m(t, 0.0, 0.0), 10.0 + 900.0 + 500.0 / (1.0 + 17.0 + 144.5 + 4913.0 / 6.0), 1e-9);
  for (double x = -1500.0; x <= 1500.0; x += 37.0)
    for (double y = -1500.0; y <= 1500.0; y += 41.0)
      ASSERT_GE(pfmc::terrain_upper_bound_m(t, x, y), pfmc::terrain_height_m(t, x, y)) << x << ", " << y;
}

TEST(Terrain, DivisionFreeBoundTestAgreesWithTheBound_Eq9) {
  pfmc::TerrainParams t;
  t.base_m = 10.0;
  t.peaks = {{0.0, 0.0, 900.0, 180.0, 120.0, 0.0}, {400.0, 100.0, 500.0, 100.0, 100.0, 0.0},
             {-700.0, 300.0, -50.0, 150.0, 150.0, 0.0}};  // a negative peak (a hollow) only raises the bound by 0
  const pfmc::TerrainBound bound(t);
  // Hand value at the first centre (the same as CheapUpperBoundIsAboveTheHeightEverywhere):
  // bound − h0 = 900 + 500/981.33… = 900.50951…, plus the hollow's P ≈ 1 + q + … with h⁺ = 0.
  EXPECT_TRUE(bound.below(0.0, 0.0, 900.6));
  EXPECT_FALSE(bound.below(0.0, 0.0, 900.5));
  int checked = 0;
  for (double x = -1500.0; x <= 1500.0; x += 37.0) {
    for (double y = -1500.0; y <= 1500.0; y += 41.0) {
      const double b = pfmc::terrain_upper_bound_m(t, x, y) - t.base_m;
      // Away from equality (relative 1e-9) the two forms must give the same answer;
      // the capped terms (P ≥ 1e6) only ever raise the fraction's bound.
      for (double f : {0.5, 0.999, 1.001, 2.0}) {
        const double rise = b * f + 1e-6;
        if (std::fabs(rise - b) < 1e-9 * b + 1e-3) continue;
        ASSERT_EQ(bound.below(x, y, rise), b < rise) << x << ", " << y << " f " << f;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 10000);  // 12 744 of the 24 272 (point, level) pairs are away from equality
}

TEST(Terrain, DivisionFreeBoundFailsSafeOnOverflow_Eq9) {
  // 400 peaks far away: each P_i is capped at 1e6, so the common denominator
  // overflows to infinity. The test must then say "not proven below", never "below".
  pfmc::TerrainParams t;
  for (int k = 0; k < 400; ++k) t.peaks.push_back(make_peak(1e6 + 10.0 * k, 0.0, 100.0, 50.0, 50.0));
  const pfmc::TerrainBound bound(t);
  EXPECT_FALSE(bound.below(0.0, 0.0, 1e9));
  // With 40 such peaks the fraction is finite and the answer exact: Σ 100/1e6 = 0.004 m.
  t.peaks.resize(40);
  const pfmc::TerrainBound few(t);
  EXPECT_TRUE(few.below(0.0, 0.0, 0.0041));
  EXPECT_FALSE(few.below(0.0, 0.0, 0.0039));
  // The denominator overflowing at the last term while the numerator is still
  // finite (a review's counterexample): 51 capped far peaks, then a 100 m peak
  // at q = 10 (P = 227.67). The true capped bound is 0.44 m; a parafoil 3 mm
  // up must not be declared clear of it.
  t.peaks.resize(51);
  t.peaks.push_back(make_peak(std::sqrt(10.0) * 50.0, 0.0, 100.0, 50.0, 50.0));
  const pfmc::TerrainBound edge(t);
  EXPECT_FALSE(edge.below(0.0, 0.0, 0.003));
  EXPECT_LT(edge.margin_m(0.0, 0.0, 0.003), 0.0);
}

TEST(Terrain, BoundMovesNoFasterThanItsSlopeBound_Eq9) {
  pfmc::TerrainParams t;
  t.base_m = 10.0;
  t.peaks = {{0.0, 0.0, 900.0, 180.0, 120.0, 0.0}, {400.0, 100.0, 500.0, 100.0, 100.0, 0.0}};
  const pfmc::TerrainBound bound(t);
  // Σ h⁺ · 0.85 / σ_min = 900·0.85/120 + 500·0.85/100 = 6.375 + 4.25.
  EXPECT_NEAR(bound.slope_bound(), 10.625, 1e-12);
  // The bound as margin_m sees it (capped terms included): B(p) = rise − margin.
  auto b = [&](double x, double y) { return 1e5 - bound.margin_m(x, y, 1e5); };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> pos(-1200.0, 1200.0), step(-30.0, 30.0);
  double worst_ratio = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const double x = pos(rng), y = pos(rng), dx = step(rng), dy = step(rng);
    const double l1 = std::fabs(dx) + std::fabs(dy);
    const double change = std::fabs(b(x + dx, y + dy) - b(x, y));
    ASSERT_LE(change, bound.slope_bound() * l1 + 1e-9) << x << ", " << y << " by " << dx << ", " << dy;
    if (l1 > 1e-3) worst_ratio = std::max(worst_ratio, change / l1);
  }
  // Not absurdly loose either: the steepest sampled slope is a sizeable share of the bound.
  EXPECT_GT(worst_ratio, 0.3 * bound.slope_bound());
}

TEST(Terrain, TermSteepnessPeaksOnceThenFalls_Eq9) {
  // g(q) = 2√q P′(q)/P(q)² per unit of √q. By hand at √q = 1: P = 8/3,
  // P′ = 5/2, g = 5/(64/9) = 0.703125; at √q = 2: P = 1 + 4 + 8 + 32/3 = 71/3,
  // P′ = 13, g = 52·9/5041 = 0.0928387…
  EXPECT_NEAR(pfmc::TerrainBound::steepness_beyond(1.0), 0.703125, 1e-8);
  EXPECT_NEAR(pfmc::TerrainBound::steepness_beyond(2.0), 468.0 / 5041.0, 1e-9);
  EXPECT_EQ(pfmc::TerrainBound::steepness_beyond(-3.0), 0.85);
  EXPECT_EQ(pfmc::TerrainBound::steepness_beyond(0.69), 0.85);
  // On a fine grid: g never exceeds 0.85, its maximum sits below √q = 0.6905,
  // and beyond that it only falls, so g at the nearest √q bounds all further ones.
  auto g = [](double s) {
    const double q = s * s, p = 1.0 + q + q * q / 2.0 + q * q * q / 6.0;
    return 2.0 * s * (1.0 + q + q * q / 2.0) / (p * p);
  };
  double peak = 0.0, at = 0.0;
  for (double s = 0.0; s < 0.6905; s += 1e-5) {
    if (g(s) > peak) peak = g(s), at = s;
  }
  EXPECT_NEAR(peak, 0.848911, 1e-6);
  EXPECT_NEAR(at, 0.69045, 1e-3);
  double prev = g(0.6905);
  for (double s = 0.6905; s < 60.0; s += 1e-4) {
    ASSERT_LE(g(s), prev * (1.0 + 1e-12)) << s;
    ASSERT_LE(g(s), pfmc::TerrainBound::steepness_beyond(s)) << s;
    prev = g(s);
  }
}

TEST(Terrain, BoundMovesNoFasterThanItsLocalSlopeWithinTheReach_Eq9) {
  pfmc::TerrainParams t;
  t.base_m = 10.0;
  t.peaks = {{0.0, 0.0, 900.0, 180.0, 120.0, 0.0}, {400.0, 100.0, 500.0, 100.0, 100.0, 0.0}};
  const pfmc::TerrainBound bound(t);
  auto b = [&](double x, double y) { return 1e5 - bound.margin_m(x, y, 1e5); };
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(-3000.0, 3000.0), unit(-1.0, 1.0);
  int tight = 0;
  for (int k = 0; k < 200000; ++k) {
    const double cx = pos(rng), cy = pos(rng);
    const double reach = 25.0 * std::pow(4.0, static_cast<int>(rng() % 4));
    const double slope = bound.slope_within(cx, cy, reach);
    ASSERT_LE(slope, bound.slope_bound() * (1.0 + 1e-9));
    // Two points inside the reach (the segment between them is too).
    double p[2][2];
    for (auto& q : p) {
      double dx, dy;
      do {
        dx = unit(rng);
        dy = unit(rng);
      } while (dx * dx + dy * dy > 1.0);
      q[0] = cx + reach * dx;
      q[1] = cy + reach * dy;
    }
    const double l1 = std::fabs(p[1][0] - p[0][0]) + std::fabs(p[1][1] - p[0][1]);
    const double change = std::fabs(b(p[1][0], p[1][1]) - b(p[0][0], p[0][1]));
    ASSERT_LE(change, slope * l1 + 1e-9) << cx << ", " << cy << " reach " << reach;
    if (l1 > 1.0 && change > 0.5 * slope * l1) ++tight;
  }
  EXPECT_GT(tight, 100);  // the local slope is not vacuous: often within a factor 2
  // Far from both peaks it is a small fraction of the global constant:
  // 2.5 km out, √q − 100/120 ≥ 19.9, g ≈ 72/q^3.5 ≈ 6e-8.
  EXPECT_LT(bound.slope_within(2500.0, 0.0, 100.0), 1e-6 * bound.slope_bound());
  // With both peaks within the reach it is the global one.
  EXPECT_NEAR(bound.slope_within(200.0, 50.0, 400.0), bound.slope_bound(), 1e-9 * bound.slope_bound());
  // On the first peak with a 100 m reach: that peak at full steepness,
  // 900·0.85/120 = 6.375, and the second from √q ≥ √17 − 100/100 = 3.1231:
  // q = 9.75379, P = 212.979, P′ = 58.3220, g = 2·3.12311·58.3220/212.979² = 0.00803113, times 500/100.
  EXPECT_NEAR(bound.slope_within(0.0, 0.0, 100.0), 6.375 + 5.0 * 0.00803113, 1e-6);
}

// ---- the summed terrain's contour (docs/model.md §4) -------------------------

namespace {
pfmc::TerrainParams peaks_at(std::initializer_list<pfmc::Peak> peaks) {
  pfmc::TerrainParams t;
  t.peaks = peaks;
  return t;
}
}  // namespace

TEST(ContourDistance, AnIsolatedPeakIsTheClosedFormCircle_Eq9) {
  // h = H e^{−r²/s²} is above the level inside r_b = s sqrt(ln(H / level)).
  const pfmc::TerrainParams t = peaks_at({{0.0, 0.0, 1000.0, 300.0, 300.0}});
  const double r_b = 300.0 * std::sqrt(std::log(1000.0 / 400.0));  // 287.17 m
  const pfmc::Vec2 outside(600.0, 200.0), inside(100.0, 0.0);
  const pfmc::ContourDistance a = pfmc::contour_distance(t, outside, 400.0, 1000.0);
  ASSERT_TRUE(a.found);
  EXPECT_NEAR(a.distance_m, outside.norm() - r_b, 0.5);
  EXPECT_NEAR((a.outward - outside.normalized()).norm(), 0.0, 1e-3) << "outward is radial";
  const pfmc::ContourDistance b = pfmc::contour_distance(t, inside, 400.0, 1000.0);
  ASSERT_TRUE(b.found);
  EXPECT_NEAR(b.distance_m, 100.0 - r_b, 0.5) << "negative inside";
  EXPECT_NEAR((b.outward - pfmc::Vec2(1.0, 0.0)).norm(), 0.0, 1e-3);
  EXPECT_FALSE(pfmc::contour_distance(t, outside, 400.0, 200.0).found) << "nothing within a 200 m reach";
}

TEST(ContourDistance, TwoPeaksWithASaddleAboveTheLevelAreOneWall_Eq9) {
  // Two 1000 m peaks 400 m apart (s = 200 m): the saddle between them stands
  // 2000/e = 735.8 m high, above a 400 m level, so the gap is inside the
  // region, 156.1 m from its edge across the wall. One circle per peak
  // (radius 200 sqrt(ln 2.5) = 191.4 m) leaves the gap 8.6 m outside both.
  const pfmc::TerrainParams t = peaks_at({{-200.0, 0.0, 1000.0, 200.0, 200.0}, {200.0, 0.0, 1000.0, 200.0, 200.0}});
  const double y_b = 200.0 * std::sqrt(std::log(2000.0 / std::exp(1.0) / 400.0));  // 156.13 m
  const pfmc::ContourDistance gap = pfmc::contour_distance(t, pfmc::Vec2(0.0, 0.0), 400.0, 1000.0);
  ASSERT_TRUE(gap.found);
  EXPECT_NEAR(gap.distance_m, -y_b, 0.5);
  EXPECT_GT(200.0 - 200.0 * std::sqrt(std::log(2.5)), 0.0) << "the per-peak rule's gap";
  // Seen from across the wall: the waist at the saddle puts the nearest edge
  // beside it, not on the axis (at x = ±100 m the edge is at y = 178.1 m,
  // 433.6 m away, against 443.9 m to the saddle's). Brute force on a 0.5 m grid.
  const pfmc::Vec2 p(0.0, 600.0);
  double nearest = 1e9;
  for (double x = -400.0; x <= 400.0; x += 0.5)
    for (double y = 0.0; y <= 300.0; y += 0.5)
      if (pfmc::terrain_height_m(t, x, y) > 400.0) nearest = std::min(nearest, (pfmc::Vec2(x, y) - p).norm());
  ASSERT_LT(nearest, 600.0 - y_b - 5.0);
  const pfmc::ContourDistance across = pfmc::contour_distance(t, p, 400.0, 1000.0);
  ASSERT_TRUE(across.found);
  EXPECT_NEAR(across.distance_m, nearest, 0.5);
}

TEST(ContourDistance, NeverPlacesTheBoundaryFartherThanItIs_Eq9) {
  // Three overlapping anisotropic peaks; from points all around, no ground
  // above the level may lie closer than the reported distance less the
  // tolerance (h sampled on a polar grid), and the reported point is on the contour.
  const pfmc::TerrainParams t = peaks_at({{0.0, 0.0, 1200.0, 350.0, 220.0},
                                          {420.0, 260.0, 900.0, 180.0, 300.0},
                                          {-300.0, 380.0, 700.0, 250.0, 250.0}});
  const double level = 350.0;
  int checked = 0;
  for (int k = 0; k < 24; ++k) {
    const double a = 2.0 * M_PI * k / 24.0;
    for (double r : {700.0, 1000.0}) {
      const pfmc::Vec2 p(100.0 + r * std::cos(a), 150.0 + r * std::sin(a));
      const pfmc::ContourDistance c = pfmc::contour_distance(t, p, level, 2000.0);
      ASSERT_TRUE(c.found) << p.transpose();
      if (c.distance_m <= 0.0) continue;
      EXPECT_NEAR(pfmc::terrain_height_m(t, c.boundary_m.x(), c.boundary_m.y()) - level, 0.0, 1e-3);
      const double limit = c.distance_m - 0.5;
      for (int i = 1; i <= 40; ++i)
        for (int j = 0; j < 360; ++j) {
          const double rr = limit * i / 40.0, aa = 2.0 * M_PI * j / 360.0;
          EXPECT_LE(pfmc::terrain_height_m(t, p.x() + rr * std::cos(aa), p.y() + rr * std::sin(aa)), level)
              << "ground above the level " << rr << " m from " << p.transpose() << ", reported " << c.distance_m;
        }
      ++checked;
    }
  }
  EXPECT_GT(checked, 40);
}
