// Spatial-velocity-vector guidance (Eq. 10–17, 21; docs/model.md §5). Paper values
// (Table 1): α = 0.02, β = 0.9, ΔR = 200 m, ε = 1, and pfmc's ω = 10 m/s.
// Derived: ω_p = βω = 9 m/s, β/α = 45, L = ΔR/sqrt(β/α) = 200/6.708203932499369
// = 29.814239699997195 m.
#include <gtest/gtest.h>

#include <cmath>

#include "core/svv.hpp"
#include "core/terrain.hpp"

namespace {

using pfmc::Obstacle;
using pfmc::SvvParams;
using pfmc::Vec2;

SvvParams paper_svv() {
  SvvParams s;
  s.mode = pfmc::GuidanceMode::svv;
  s.omega_mps = 10.0;
  s.alpha = 0.02;
  s.beta = 0.9;
  s.buffer_m = 200.0;
  s.epsilon = 1.0;
  s.min_distance_m = 1.0;
  return s;
}

Obstacle make_obstacle(int peak, double d, double r, Vec2 away) {
  Obstacle o;
  o.peak = peak;
  o.distance_m = d;
  o.radius_m = r;
  o.away = away;
  return o;
}

}  // namespace

// ------------------------------------------------------------ traction, Eq. 10–11

TEST(Traction, PointsFromPositionTowardAimWithMagnitudeOmega_Eq10_Eq11) {
  const SvvParams s = paper_svv();
  // aim − p = (300, 400), |·| = 500 → r_t = (0.6, 0.8), V_T = 10·r_t = (6, 8).
  const Vec2 v = pfmc::traction_mps(s, Vec2(0.0, 0.0), Vec2(300.0, 400.0));
  EXPECT_NEAR(v.x(), 6.0, 1e-12);
  EXPECT_NEAR(v.y(), 8.0, 1e-12);
  // p = (100, 100), aim = (100, −50): straight south, V_T = (0, −10) (the paper's Eq. 11
  // sign would give (0, +10), away from the target).
  const Vec2 w = pfmc::traction_mps(s, Vec2(100.0, 100.0), Vec2(100.0, -50.0));
  EXPECT_NEAR(w.x(), 0.0, 1e-12);
  EXPECT_NEAR(w.y(), -10.0, 1e-12);
}

TEST(Traction, ZeroAtTheAim_Eq10_Eq11) {
  const SvvParams s = paper_svv();
  const Vec2 v = pfmc::traction_mps(s, Vec2(250.0, -40.0), Vec2(250.0, -40.0));
  EXPECT_EQ(v.x(), 0.0);
  EXPECT_EQ(v.y(), 0.0);
}

// ------------------------------------------------------- avoidance strength, Eq. 12, 14, 15

TEST(Avoidance, StrengthAtObstacleEdgeIsBetaOmega_Eq12_Eq14) {
  const SvvParams s = paper_svv();
  // d = r: buffer formula with q = 0 → ω_p/(1 + 0) = βω = 0.9·10 = 9.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 150.0, 150.0), 9.0, 1e-12);
  // Inside formula at d = r: ω_p (r/d)² = 9 as well, so the field is continuous there.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 150.0 - 1e-9, 150.0), 9.0, 1e-9);
}

TEST(Avoidance, StrengthAtBufferEdgeIsAboutAlphaOmega_Eq12_Eq15) {
  const SvvParams s = paper_svv();
  // d = r + ΔR: q = ΔR/L = sqrt(β/α) → ω_p/(1 + β/α) = 9/46 = 0.19565217391304346,
  // which is the paper's intended α·ω = 0.2 to within 0.0044 (exact only if 1 + β/α were β/α).
  const double e = pfmc::avoidance_strength_mps(s, 350.0, 150.0);
  EXPECT_NEAR(e, 0.19565217391304346, 1e-12);
  EXPECT_NEAR(e, 0.2, 0.0044);
}

TEST(Avoidance, StrengthMidBuffer_Eq12_Eq15) {
  const SvvParams s = paper_svv();
  // d − r = 100: q² = (100/L)² = 100²·45/200² = 11.25 → 9/12.25 = 0.7346938775510204.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 250.0, 150.0), 0.7346938775510204, 1e-12);
}

TEST(Avoidance, StrengthZeroBeyondBuffer_Eq12_Eq15) {
  const SvvParams s = paper_svv();
  EXPECT_EQ(pfmc::avoidance_strength_mps(s, 350.001, 150.0), 0.0);
  EXPECT_EQ(pfmc::avoidance_strength_mps(s, 5000.0, 150.0), 0.0);
}

TEST(Avoidance, StrengthInsideGrowsAsRadiusOverDistanceSquared_Eq12_Eq14) {
  const SvvParams s = paper_svv();
  // d = r/2: 9·(150/75)² = 9·4 = 36.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 75.0, 150.0), 36.0, 1e-12);
  // d = 100: 9·(1.5)² = 20.25.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 100.0, 150.0), 20.25, 1e-12);
}

TEST(Avoidance, StrengthFloorsDistanceAtMinimum_Eq12_Eq14) {
  const SvvParams s = paper_svv();
  // d floored at 1 m: 9·(150/1)² = 9·22500 = 202500, finite at d = 0.5 and d = 0.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 0.5, 150.0), 202500.0, 1e-6);
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 0.0, 150.0), 202500.0, 1e-6);
  // At exactly the floor the same.
  EXPECT_NEAR(pfmc::avoidance_strength_mps(s, 1.0, 150.0), 202500.0, 1e-6);
}

TEST(Avoidance, DirectionIsAwayFromCentre_Eq13) {
  const SvvParams s = paper_svv();
  // At d = r, strength 9 along r_p = (0.6, −0.8): V_P = (5.4, −7.2).
  const Vec2 v = pfmc::avoidance_mps(s, make_obstacle(0, 150.0, 150.0, Vec2(0.6, -0.8)));
  EXPECT_NEAR(v.x(), 5.4, 1e-12);
  EXPECT_NEAR(v.y(), -7.2, 1e-12);
  // Using active_obstacles: peak at (0, 0), parafoil at (−120, −160): r_p from the centre
  // toward the parafoil = (−0.6, −0.8).
  pfmc::TerrainParams t;
  pfmc::Peak pk;
  pk.height_m = 600.0;
  pk.xs_m = pk.ys_m = 180.0;
  t.peaks = {pk};
  Obstacle ob[1];
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(-120.0, -160.0), 350.0, 200.0, ob), 1);
  const Vec2 w = pfmc::avoidance_mps(s, ob[0]);
  // d = 200, r = 149.8598300083856 → in the buffer, strength 9/(1 + (50.14017/29.81424)²)
  // = 9/(1 + 2.828291) = 2.350918324872693.
  EXPECT_NEAR(w.norm(), 2.350918324872693, 1e-9);
  EXPECT_NEAR(w.normalized().x(), -0.6, 1e-12);
  EXPECT_NEAR(w.normalized().y(), -0.8, 1e-12);
}

// ------------------------------------------------------------- guidance, Eq. 16–17

TEST(Guidance, PerpendicularToAvoidanceWithMagnitudeEpsilon_Eq16_Eq17) {
  SvvParams s = paper_svv();
  const Vec2 vp(3.0, -4.0);
  // r_t = (1, 0), r_p = (0.6, −0.8): c = 1·(−0.8) − 0.6·0 = −0.8 ≤ 0 → ε(−V_Py, V_Px) = (4, 3).
  const Vec2 g = pfmc::guidance_mps(s, Vec2(1.0, 0.0), vp);
  EXPECT_NEAR(g.x(), 4.0, 1e-12);
  EXPECT_NEAR(g.y(), 3.0, 1e-12);
  EXPECT_NEAR(g.dot(vp), 0.0, 1e-12);   // 4·3 + 3·(−4) = 0
  EXPECT_NEAR(g.norm(), 5.0, 1e-12);    // ε|V_P| = 1·5
  s.epsilon = 2.0;
  const Vec2 g2 = pfmc::guidance_mps(s, Vec2(1.0, 0.0), vp);
  EXPECT_NEAR(g2.norm(), 10.0, 1e-12);  // ε|V_P| = 2·5
  EXPECT_NEAR(g2.dot(vp), 0.0, 1e-12);
}

TEST(Guidance, PositiveCrossGivesVpyMinusVpx_Eq16_Eq17) {
  const SvvParams s = paper_svv();
  // r_t = (1, 0), V_P = (3, 4): c = 1·0.8 − 0.6·0 = 0.8 > 0 → ε(V_Py, −V_Px) = (4, −3).
  const Vec2 g = pfmc::guidance_mps(s, Vec2(1.0, 0.0), Vec2(3.0, 4.0));
  EXPECT_NEAR(g.x(), 4.0, 1e-12);
  EXPECT_NEAR(g.y(), -3.0, 1e-12);
  // r_t = (0, 1) (north), V_P = (−2, 0): c = 0·0 − (−1)·1 = 1 > 0 → (V_Py, −V_Px) = (0, 2).
  const Vec2 h = pfmc::guidance_mps(s, Vec2(0.0, 1.0), Vec2(-2.0, 0.0));
  EXPECT_NEAR(h.x(), 0.0, 1e-12);
  EXPECT_NEAR(h.y(), 2.0, 1e-12);
}

TEST(Guidance, ZeroCrossTakesNonPositiveBranch_Eq16_Eq17) {
  const SvvParams s = paper_svv();
  // Stagnation: flying east straight at an obstacle, r_p = (−1, 0), V_P = (−5, 0):
  // c = 1·0 − (−1)·0 = 0 → c ≤ 0 branch ε(−V_Py, V_Px) = (0, −5): escape to the right (south).
  const Vec2 g = pfmc::guidance_mps(s, Vec2(1.0, 0.0), Vec2(-5.0, 0.0));
  EXPECT_NEAR(g.x(), 0.0, 1e-12);
  EXPECT_NEAR(g.y(), -5.0, 1e-12);
  // Also with no traction direction at all (r_t = 0, c = 0): V_P = (0, 2) → (−2, 0).
  const Vec2 h = pfmc::guidance_mps(s, Vec2(0.0, 0.0), Vec2(0.0, 2.0));
  EXPECT_NEAR(h.x(), -2.0, 1e-12);
  EXPECT_NEAR(h.y(), 0.0, 1e-12);
}

TEST(Guidance, ObstacleOnLeftOfPathSteersRight_Eq13_Eq16_Eq17) {
  const SvvParams s = paper_svv();
  // Parafoil at (0, 0) flying east toward the aim (1000, 0); a 600 m peak (scale 180 m) centred
  // at (200, 60), ahead and to the LEFT (north) of the track; z = 350 → r = 149.8598300083856.
  pfmc::TerrainParams t;
  pfmc::Peak pk;
  pk.x_m = 200.0;
  pk.y_m = 60.0;
  pk.height_m = 600.0;
  pk.xs_m = pk.ys_m = 180.0;
  t.peaks = {pk};
  Obstacle ob[1];
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(0.0, 0.0), 350.0, s.buffer_m, ob), 1);
  // d = sqrt(200² + 60²) = 208.806130178211; d − r = 58.94630017; q = 58.9463/29.81424 = 1.977121;
  // strength 9/(1 + 3.9090) = 1.8333674370767286; r_p = (−200, −60)/d = (−0.9578262852, −0.2873478856);
  // V_P = (−1.756047521700626, −0.5268142565101879).
  const Vec2 vt = pfmc::traction_mps(s, Vec2(0.0, 0.0), Vec2(1000.0, 0.0));  // (10, 0)
  const pfmc::SvvField f = pfmc::svv_field(s, vt, ob, 1);
  EXPECT_NEAR(f.v_p.x(), -1.756047521700626, 1e-9);
  EXPECT_NEAR(f.v_p.y(), -0.5268142565101879, 1e-9);
  // c = r_tx r_py − r_px r_ty = 1·(−0.28735) − (−0.95783)·0 = −0.28735 ≤ 0 → V_G = (−V_Py, V_Px)
  // = (0.5268142565101879, −1.756047521700626): forward and to the right (south).
  EXPECT_NEAR(f.v_g.x(), 0.5268142565101879, 1e-9);
  EXPECT_NEAR(f.v_g.y(), -1.756047521700626, 1e-9);
  EXPECT_LT(f.v_g.y(), 0.0);
  EXPECT_GT(f.v_g.x(), 0.0);  // it does not brake against the traction
  // Resultant (10 − 1.75605 + 0.52681, −0.52681 − 1.75605) = (8.77076673480956, −2.2828617782108136):
  // the parafoil turns right, away from the obstacle on its left.
  EXPECT_NEAR(f.total().x(), 8.77076673480956, 1e-9);
  EXPECT_NEAR(f.total().y(), -2.2828617782108136, 1e-9);

  // Mirror image: the peak at (200, −60), on the RIGHT: V_G = (V_Py, −V_Px) with c > 0, steering left.
  t.peaks[0].y_m = -60.0;
  ASSERT_EQ(pfmc::active_obstacles(t, Vec2(0.0, 0.0), 350.0, s.buffer_m, ob), 1);
  const pfmc::SvvField m = pfmc::svv_field(s, vt, ob, 1);
  // V_P = (−1.756047521700626, +0.5268142565101879) → V_G = (0.5268142565101879, 1.756047521700626).
  EXPECT_NEAR(m.v_g.x(), 0.5268142565101879, 1e-9);
  EXPECT_NEAR(m.v_g.y(), 1.756047521700626, 1e-9);
}

// --------------------------------------------------------------- resultant, Eq. 21

TEST(SvvField, ResultantIsSumOfPerObstacleFields_Eq21) {
  const SvvParams s = paper_svv();
  const Obstacle obs[3] = {
      make_obstacle(0, 100.0, 100.0, Vec2(0.0, 1.0)),   // at the edge: V_P = (0, 9)
      make_obstacle(1, 150.0, 50.0, Vec2(-1.0, 0.0)),   // d − r = 100: 0.7346938775510204 along −x
      make_obstacle(2, 400.0, 100.0, Vec2(1.0, 0.0))};  // beyond r + ΔR = 300: nothing
  const Vec2 vt(10.0, 0.0);
  unsigned char active[3] = {0, 0, 0};
  const pfmc::SvvField f = pfmc::svv_field(s, vt, obs, 3, active);
  // V_P = (0, 9) + (−0.7346938775510204, 0) = (−0.7346938775510204, 9).
  EXPECT_NEAR(f.v_p.x(), -0.7346938775510204, 1e-12);
  EXPECT_NEAR(f.v_p.y(), 9.0, 1e-12);
  // V_G per obstacle, summed: obstacle 0: r_p = (0, 1), c = 1 > 0 → (V_Py, −V_Px) = (9, 0);
  // obstacle 1: r_p = (−1, 0), c = 0 → (−V_Py, V_Px) = (0, −0.7346938775510204).
  // Sum (9, −0.7346938775510204). (Turning the summed V_P instead would give (9, +0.7347).)
  EXPECT_NEAR(f.v_g.x(), 9.0, 1e-12);
  EXPECT_NEAR(f.v_g.y(), -0.7346938775510204, 1e-12);
  // V = V_T + V_P + V_G = (10 − 0.73469 + 9, 9 − 0.73469) = (18.26530612244898, 8.26530612244898).
  EXPECT_NEAR(f.total().x(), 18.26530612244898, 1e-12);
  EXPECT_NEAR(f.total().y(), 8.26530612244898, 1e-12);
  EXPECT_NEAR(f.v_t.x(), 10.0, 1e-12);
  EXPECT_EQ(active[0], 1);
  EXPECT_EQ(active[1], 1);
  EXPECT_EQ(active[2], 0);
}

TEST(SvvField, ApfModeHasNoGuidanceField_Eq21) {
  SvvParams s = paper_svv();
  s.mode = pfmc::GuidanceMode::apf;
  const Obstacle obs[2] = {make_obstacle(0, 100.0, 100.0, Vec2(0.0, 1.0)),
                           make_obstacle(1, 150.0, 50.0, Vec2(-1.0, 0.0))};
  const pfmc::SvvField f = pfmc::svv_field(s, Vec2(10.0, 0.0), obs, 2);
  EXPECT_EQ(f.v_g.x(), 0.0);
  EXPECT_EQ(f.v_g.y(), 0.0);
  // V_P is unchanged: (−0.7346938775510204, 9); V = (9.26530612244898, 9).
  EXPECT_NEAR(f.v_p.x(), -0.7346938775510204, 1e-12);
  EXPECT_NEAR(f.v_p.y(), 9.0, 1e-12);
  EXPECT_NEAR(f.total().x(), 9.26530612244898, 1e-12);
  EXPECT_NEAR(f.total().y(), 9.0, 1e-12);
}
