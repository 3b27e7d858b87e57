// The obstacles the SVV avoids (core/obstacle_field.hpp, docs/model.md §4):
// regions of the summed terrain of Eq. 9 at the parafoil's altitude less the
// clearance margin, one term per region, with the signed distance, outward
// normal and radius Eq. 12–15 take.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/obstacle_field.hpp"
#include "core/terrain.hpp"

namespace {

using pfmc::ObstacleField;
using pfmc::ObstacleModel;
using pfmc::Peak;
using pfmc::TerrainParams;
using pfmc::Vec2;

Peak peak(double x, double y, double h, double xs, double ys = -1.0) {
  Peak p;
  p.x_m = x;
  p.y_m = y;
  p.height_m = h;
  p.xs_m = xs;
  p.ys_m = ys < 0.0 ? xs : ys;
  p.cylinder_radius_m = xs;
  return p;
}

/// The altitude at which the obstacle level is `level` above h0.
double altitude_for(const TerrainParams& t, double level) { return level + t.clearance_margin_m + t.base_m; }

/// The terms' signed distances D = distance − radius.
double gap(const pfmc::Obstacle& o) { return o.distance_m - o.radius_m; }

/// Brute force: whether any ground above `level` lies within `r` of p
/// (720 directions, radial steps of 0.25 m).
bool ground_above_within(const TerrainParams& t, const Vec2& p, double level, double r) {
  for (int k = 0; k < 720; ++k) {
    const double a = 2.0 * M_PI * k / 720.0;
    const Vec2 d(std::cos(a), std::sin(a));
    for (double s = 0.0; s <= r; s += 0.25)
      if (pfmc::terrain_height_m(t, p.x() + s * d.x(), p.y() + s * d.y()) - t.base_m > level) return true;
  }
  return false;
}

}  // namespace

TEST(SummedObstacle, AnIsolatedPeakIsThePapersCircle_Eq12) {
  // h = 900 exp(−r²/180²): the contour at level ζ is the circle
  // r = 180 sqrt(ln(900/ζ)); from outside D = d − r with the normal radial,
  // and the boundary's radius of curvature is r itself.
  TerrainParams t;
  t.base_m = 100.0;
  t.peaks = {peak(300.0, -200.0, 900.0, 180.0)};
  const ObstacleField field(t);
  const double level = 400.0;
  const double r = 180.0 * std::sqrt(std::log(900.0 / 400.0));  // 162.0930… m
  ASSERT_NEAR(r, 162.09299, 1e-4);
  std::vector<pfmc::Obstacle> out(field.capacity());
  for (double a_deg : {0.0, 37.0, 90.0, 200.0, 301.0}) {
    for (double d : {400.0, 250.0, 170.0, 120.0, 30.0}) {
      const double a = a_deg * M_PI / 180.0;
      const Vec2 p = Vec2(300.0, -200.0) + d * Vec2(std::cos(a), std::sin(a));
      ASSERT_EQ(field.find(p, altitude_for(t, level), 300.0, out.data()), 1) << a_deg << " " << d;
      EXPECT_NEAR(gap(out[0]), d - r, 1e-6) << a_deg << " " << d;
      EXPECT_NEAR(out[0].radius_m, r, 1e-6);
      // Radial to 1e-6 rad: near its minimum the distance along the curve is
      // flat to rounding a few micrometres either side of the nearest point.
      EXPECT_NEAR(out[0].away.x(), std::cos(a), 1e-6);
      EXPECT_NEAR(out[0].away.y(), std::sin(a), 1e-6);
      EXPECT_EQ(out[0].peak, 0);
    }
  }
  // Out of reach: nothing.
  EXPECT_EQ(field.find(Vec2(300.0 + r + 301.0, -200.0), altitude_for(t, level), 300.0, out.data()), 0);
  // Above the top plus the margin: nothing at all.
  EXPECT_EQ(field.find(Vec2(300.0, -200.0 + 100.0), altitude_for(t, 901.0), 300.0, out.data()), 0);
}

TEST(SummedObstacle, AgreesWithTheExhaustiveRaySearchOnAnEllipticPeak_Eq12) {
  // An anisotropic peak's contour is an ellipse whose nearest point is not on
  // the ray to the centre; contour_distance (64 rays, bisection, sliding) is
  // the reference.
  TerrainParams t;
  t.peaks = {peak(0.0, 0.0, 1000.0, 300.0, 120.0)};
  const ObstacleField field(t);
  std::vector<pfmc::Obstacle> out(field.capacity());
  for (const Vec2& p : {Vec2(450.0, 150.0), Vec2(-100.0, 260.0), Vec2(380.0, -40.0), Vec2(60.0, 40.0)}) {
    const pfmc::ContourDistance ref = pfmc::contour_distance(t, p, 500.0, 600.0);
    ASSERT_TRUE(ref.found);
    ASSERT_EQ(field.find(p, altitude_for(t, 500.0), 600.0, out.data()), 1);
    EXPECT_NEAR(gap(out[0]), ref.distance_m, 0.05) << p.transpose();
    EXPECT_GT(out[0].away.dot(ref.outward), 0.999) << p.transpose();
  }
}

TEST(SummedObstacle, TwoPeaksJoinedByASaddleAboveTheLevelAreOneWall_Eq12) {
  // Two 1900 m peaks 340 m apart: the saddle stands at 2·1900·e^{−(170/180)²}
  // = 1557.4 m. At level 1300 each peak's own contour is a circle of 111 m, so
  // the per-peak rule leaves the saddle outside both; the summed terrain has
  // one region there, and one term from in front of the gap.
  TerrainParams t;
  t.peaks = {peak(-170.0, 0.0, 1900.0, 180.0), peak(170.0, 0.0, 1900.0, 180.0)};
  const double level = 1300.0, z = altitude_for(t, level);
  ASSERT_NEAR(pfmc::terrain_height_m(t, 0.0, 0.0), 1557.41, 0.01);
  const ObstacleField summed(t);
  std::vector<pfmc::Obstacle> out(summed.capacity());
  EXPECT_TRUE(summed.inside(Vec2(0.0, 0.0), level));

  const Vec2 front(0.0, -350.0);  // in front of the gap, 350 m south of it
  ASSERT_EQ(summed.find(front, z, 400.0, out.data()), 1) << "one region, one term";
  const pfmc::ContourDistance ref = pfmc::contour_distance(t, front, level, 600.0);
  ASSERT_TRUE(ref.found);
  EXPECT_NEAR(gap(out[0]), ref.distance_m, 0.05);
  // The front is concave at the waist (the contour crosses x = 0 at y = −76.5
  // m, x = ±170 m at −114.8 m): the nearest points lie either side of it,
  // mirror images, so the normal is the reference's or its mirror.
  EXPECT_NEAR(std::fabs(out[0].away.x()), std::fabs(ref.outward.x()), 1e-4);
  EXPECT_NEAR(out[0].away.y(), ref.outward.y(), 1e-4);
  EXPECT_LT(out[0].away.y(), -0.9) << "away from the wall";

  TerrainParams old = t;
  old.obstacle_model = ObstacleModel::per_peak;
  const ObstacleField per_peak(old);
  EXPECT_FALSE(per_peak.inside(Vec2(0.0, 0.0), level)) << "the per-peak rule leaves the saddle open";
  ASSERT_EQ(per_peak.find(front, z, 400.0, out.data()), 2);
  // Its two terms point away from either centre: their sideways parts cancel
  // at the gap, and the gap is where it sends the parafoil.
  EXPECT_NEAR(out[0].away.x() + out[1].away.x(), 0.0, 1e-12);

  // Inside the wall, at the saddle: D < 0, and the nearest way out is north
  // or south (the wall is symmetric; either is right).
  ASSERT_EQ(summed.find(Vec2(0.0, 0.0), z, 400.0, out.data()), 1);
  const pfmc::ContourDistance in_ref = pfmc::contour_distance(t, Vec2(0.0, 0.0), level, 600.0);
  EXPECT_NEAR(gap(out[0]), in_ref.distance_m, 0.05);
  EXPECT_LT(gap(out[0]), -50.0);
  EXPECT_NEAR(std::fabs(out[0].away.y()), 1.0, 1e-6);
}

TEST(SummedObstacle, SeparateRegionsAreSeparateTerms_Eq12) {
  // Two peaks 800 m apart: at level 400 their contours (162 m) do not touch;
  // from between them both are in reach, two terms pointing opposite ways.
  TerrainParams t;
  t.peaks = {peak(-400.0, 0.0, 900.0, 180.0), peak(400.0, 0.0, 900.0, 180.0)};
  const ObstacleField field(t);
  std::vector<pfmc::Obstacle> out(field.capacity());
  ASSERT_EQ(field.find(Vec2(0.0, 30.0), altitude_for(t, 400.0), 300.0, out.data()), 2);
  EXPECT_LT(out[0].away.x() * out[1].away.x(), 0.0);
  for (int k = 0; k < 2; ++k) EXPECT_NEAR(gap(out[k]), std::hypot(400.0, 30.0) - 162.0930, 0.01);
}

TEST(SummedObstacle, NeverPlacesTheBoundaryFartherThanItIsOnRandomTerrain_Eq12) {
  // Random terrains of 2–6 peaks (heights 300–1900 m, scales 100–300 m,
  // some anisotropic) and random points: no ground above the level may lie
  // closer than the reported distance less 0.5 m (brute force on 720 rays),
  // and where nothing is reported, nothing lies within the reach.
  std::mt19937_64 rng(20261221);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int checked = 0, reported = 0;
  for (int trial = 0; trial < 120; ++trial) {
    TerrainParams t;
    const int n = 2 + static_cast<int>(U(rng) * 5.0);
    for (int k = 0; k < n; ++k) {
      const double s = 100.0 + 200.0 * U(rng);
      t.peaks.push_back(peak(-600.0 + 1200.0 * U(rng), -600.0 + 1200.0 * U(rng), 300.0 + 1600.0 * U(rng), s,
                             U(rng) < 0.3 ? s * (0.5 + U(rng)) : s));
    }
    const ObstacleField field(t);
    std::vector<pfmc::Obstacle> out(field.capacity());
    const double level = 100.0 + 900.0 * U(rng);
    const Vec2 p(-900.0 + 1800.0 * U(rng), -900.0 + 1800.0 * U(rng));
    const double reach = 250.0;
    const int found = field.find(p, altitude_for(t, level), reach, out.data());
    const bool inside = pfmc::terrain_height_m(t, p.x(), p.y()) > level;
    if (inside) continue;  // the outside case is the one the avoidance must not under-state
    ++checked;
    double nearest = 1e300;
    for (int k = 0; k < found; ++k) nearest = std::min(nearest, gap(out[k]));
    if (found > 0) {
      ++reported;
      const pfmc::ContourDistance ref = pfmc::contour_distance(t, p, level, reach + 100.0, 720);
      EXPECT_FALSE(ground_above_within(t, p, level, nearest - 0.5))
          << "trial " << trial << " D = " << nearest << ", rays " << ref.distance_m << " p " << p.transpose()
          << " level " << level << " n " << n << " found " << found;
    } else {
      EXPECT_FALSE(ground_above_within(t, p, level, reach - 0.5)) << "trial " << trial << ": missed an obstacle";
    }
  }
  EXPECT_GT(checked, 60);
  EXPECT_GT(reported, 15);
}

TEST(SummedObstacle, TheBoundIsABound) {
  // may_reach is what holds the search off: false must mean no ground above
  // the level within the reach.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int held_off = 0;
  for (int trial = 0; trial < 200; ++trial) {
    TerrainParams t;
    for (int k = 0; k < 3; ++k)
      t.peaks.push_back(peak(-500.0 + 1000.0 * U(rng), -500.0 + 1000.0 * U(rng), 200.0 + 1500.0 * U(rng),
                             80.0 + 250.0 * U(rng), 80.0 + 250.0 * U(rng)));
    const ObstacleField field(t);
    const Vec2 p(-1500.0 + 3000.0 * U(rng), -1500.0 + 3000.0 * U(rng));
    const double level = 20.0 + 1000.0 * U(rng), reach = 100.0 + 300.0 * U(rng);
    if (field.may_reach(p, level, reach)) continue;
    ++held_off;
    EXPECT_FALSE(ground_above_within(t, p, level, reach)) << "trial " << trial;
  }
  EXPECT_GT(held_off, 50);
}

TEST(SummedObstacle, NoStrikeGroundLiesOutsideTheObstaclesNearTheGround_Eq9) {
  // Ground higher than the strike height counts as a strike on touchdown; near
  // the ground (level at or below the foot) every such point is inside the
  // summed obstacle set. The per-peak rule's foot at κ·h_i = 45 m of the paper's
  // 900 m peak leaves a ring from 311 m to 351 m from its centre outside it.
  TerrainParams t;
  t.peaks = {peak(-500.0, 100.0, 900.0, 180.0), peak(100.0, -500.0, 800.0, 180.0)};
  ASSERT_NEAR(pfmc::obstacle_foot_m(t), 20.0, 1e-12);  // min(0.05·900, 20)
  const ObstacleField summed(t);
  TerrainParams old = t;
  old.obstacle_model = ObstacleModel::per_peak;
  const ObstacleField per_peak(old);
  const double z_low = t.base_m + 30.0;  // 30 m up: level z − c is below the foot
  const double level = pfmc::obstacle_level_m(t, z_low);
  EXPECT_NEAR(level, 20.0, 1e-12);
  int strike_ground = 0, ring = 0;
  for (double x = -1000.0; x <= 500.0; x += 10.0)
    for (double y = -1000.0; y <= 600.0; y += 10.0) {
      if (pfmc::terrain_height_m(t, x, y) - t.base_m <= t.strike_height_m) continue;
      ++strike_ground;
      EXPECT_TRUE(summed.inside(Vec2(x, y), level)) << x << " " << y;
      if (!per_peak.inside(Vec2(x, y), pfmc::obstacle_level_m(old, z_low))) ++ring;
    }
  EXPECT_GT(strike_ground, 1000);
  EXPECT_GT(ring, 100) << "the per-peak rule's ring of strike ground outside every obstacle";
}

TEST(SummedObstacle, FollowingStepToStepAgreesWithAFreshSearch_Eq12) {
  // The step loop follows each region's nearest point (one Newton step a
  // step, a fresh search every ObstacleTrack::kRefreshSteps); along flights
  // past a two-peak wall and between separate peaks, descending 0.4 m and
  // moving 1.5 m a step, it must report what a fresh search reports.
  TerrainParams t;
  t.peaks = {peak(-170.0, 0.0, 1900.0, 180.0), peak(170.0, 0.0, 1900.0, 180.0), peak(900.0, 300.0, 1200.0, 150.0, 220.0)};
  const ObstacleField field(t);
  std::vector<pfmc::Obstacle> a(field.capacity()), b(field.capacity());
  int compared = 0, followed = 0;
  for (const double y0 : {-420.0, -330.0, 380.0}) {
    pfmc::ObstacleTrack track;
    for (int k = 0; k < 1200; ++k) {
      const Vec2 p(-900.0 + 1.5 * k, y0 + 0.1 * k);
      const double z = 1500.0 - 0.4 * k;
      const double reach = 250.0;
      if (track.age > 0) ++followed;
      const int na = field.find(p, z, reach, a.data(), &track);
      const int nb = field.find(p, z, reach, b.data());
      ASSERT_EQ(na, nb) << "y0 " << y0 << " step " << k;
      for (int j = 0; j < na; ++j) {
        // Terms come in the order the regions were first seen: match by peak.
        double best = 1e300;
        for (int i = 0; i < nb; ++i) best = std::min(best, std::fabs(gap(a[j]) - gap(b[i])));
        EXPECT_LT(best, 0.5) << "y0 " << y0 << " step " << k;
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 1000);
  EXPECT_GT(followed, 1200);  // the rest: nothing within the reach (no bound passed), or inside
}

TEST(SummedObstacle, InsideALongWallTheRadiusIsTheDepthToItsSpine_Eq15) {
  // Eq. 15 grows the field inside as (r/d)²; for a circle r is its radius,
  // the depth to its centre. Inside a straight wall of peaks the boundary is
  // nearly flat (its radius of curvature is kilometres) and the field would
  // stay at ω_p, below the traction, all the way in: the radius taken is the
  // depth from the boundary point to the wall's spine instead.
  TerrainParams t;
  for (double x = -600.0; x <= 600.0; x += 300.0) t.peaks.push_back(peak(x, 0.0, 1700.0, 180.0));
  const ObstacleField field(t);
  std::vector<pfmc::Obstacle> out(field.capacity());
  const double level = 1400.0, z = altitude_for(t, level);
  // Just inside the south face, in front of the middle peak.
  const pfmc::ContourDistance edge = pfmc::contour_distance(t, Vec2(0.0, -400.0), level, 600.0);
  ASSERT_TRUE(edge.found);
  const Vec2 p = edge.boundary_m + Vec2(0.0, 10.0);
  ASSERT_EQ(field.find(p, z, 250.0, out.data()), 1);
  EXPECT_NEAR(gap(out[0]), -10.0, 0.05);
  EXPECT_NEAR(out[0].radius_m, -edge.boundary_m.y(), 0.5) << "the spine is the line y = 0";
  EXPECT_LT(out[0].radius_m, 150.0) << "not the flat front's kilometres";
}

TEST(SummedObstacle, TheBoundarysSlopeAndTheRoomLeftAboveTheFoot_Eq9) {
  // The sink look-ahead moves a boundary out by the level's drop over |∇h|:
  // on a Gaussian's contour of height ζ at radius r, |∇h| = 2ζr/s²; the drop
  // stops at the foot.
  TerrainParams t;
  t.peaks = {peak(0.0, 0.0, 900.0, 180.0)};
  const ObstacleField field(t);
  std::vector<pfmc::Obstacle> out(field.capacity());
  const double level = 400.0, r = 180.0 * std::sqrt(std::log(900.0 / 400.0));
  ASSERT_EQ(field.find(Vec2(300.0, 0.0), altitude_for(t, level), 300.0, out.data()), 1);
  EXPECT_NEAR(out[0].slope, 2.0 * 400.0 * r / (180.0 * 180.0), 1e-6);
  EXPECT_NEAR(out[0].sink_room_m, 400.0 - 20.0, 1e-9);  // foot min(0.05·900, 20) = 20 m
}
