// The route round terrain (core/route.hpp): a wall across the path is planned
// round an end, a gap wide enough is flown through, and every leg of a route
// clears the exact ground at the height the parafoil will have there.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/route.hpp"
#include "core/terrain.hpp"

namespace {

using pfmc::Vec2;

pfmc::TerrainParams wall(const std::vector<double>& ys_m) {
  pfmc::TerrainParams t;
  for (double y : ys_m) {
    pfmc::Peak p;
    p.x_m = -1500.0;
    p.y_m = y;
    p.height_m = 1700.0;
    p.xs_m = p.ys_m = 180.0;
    t.peaks.push_back(p);
  }
  return t;
}

/// Released 1500 m before the wall at 1900 m: level 1850 m, sinking 1 m per
/// 2.2 m flown (about 1170 m at the wall, far below its 1700 m crest).
pfmc::Clearance glide() {
  pfmc::Clearance c;
  c.level0_m = 1900.0 - 50.0;
  c.drop_per_m = 1.0 / 2.2;
  c.foot_m = 20.0;
  return c;
}

/// Every leg clears the exact ground (no margin) every 5 m at the distance flown.
void expect_route_clears(const pfmc::TerrainParams& t, const std::vector<Vec2>& route, const Vec2& start,
                         const pfmc::Clearance& c) {
  Vec2 at = start;
  double flown = 0.0;
  for (const Vec2& w : route) {
    EXPECT_TRUE(pfmc::segment_clear(t, nullptr, at, w, c, flown, 5.0, 0.0))
        << "leg to (" << w.x() << ", " << w.y() << ")";
    flown += (w - at).norm();
    at = w;
  }
}

double route_length_m(const Vec2& start, const std::vector<Vec2>& route) {
  double len = 0.0;
  Vec2 at = start;
  for (const Vec2& w : route) len += (w - at).norm(), at = w;
  return len;
}

}  // namespace

TEST(Route, AWallAcrossThePathIsPlannedRoundAnEnd) {
  const pfmc::TerrainParams t = wall({-600.0, -300.0, 0.0, 300.0, 600.0});
  const Vec2 start(-3000.0, 30.0), goal(0.0, 0.0);
  const pfmc::Clearance c = glide();
  ASSERT_FALSE(pfmc::segment_clear(t, nullptr, start, goal, c, 0.0, 20.0, 100.0));
  const pfmc::RouteGrid g = pfmc::build_route_grid(t, {start, goal}, 40.0, 100.0);
  const std::vector<Vec2> route = pfmc::plan_route(t, g, start, goal, c);
  ASSERT_FALSE(route.empty());
  EXPECT_EQ(route.back(), goal);
  expect_route_clears(t, route, start, c);
  // The wall's region at about 1170 m reaches 0.61 scales (110 m) past its end
  // peaks, the grid keeps 100 m more: the way round passes beyond |y| = 780 m.
  double y_far = 0.0;
  for (const Vec2& w : route) y_far = std::max(y_far, std::fabs(w.y()));
  EXPECT_GT(y_far, 780.0);
  // Round one end, not a wander: at most the way through (780, ±y) and a bit.
  const double direct = std::hypot(1500.0, 780.0) * 2.0;
  EXPECT_LT(route_length_m(start, route), 1.1 * direct);
  EXPECT_LE(route.size(), 4u);
}

TEST(Route, AGapWideEnoughIsFlownThrough) {
  // Two walls of three peaks with 800 m between the inner centres: at about
  // 1170 m each inner region reaches 110 m toward the gap, which leaves 580 m,
  // more than twice the 100 m margin. The way through is the straight one, near y = 0.
  const pfmc::TerrainParams t = wall({-1000.0, -700.0, -400.0, 400.0, 700.0, 1000.0});
  const Vec2 start(-3000.0, 200.0), goal(0.0, 0.0);
  const pfmc::Clearance c = glide();
  const pfmc::RouteGrid g = pfmc::build_route_grid(t, {start, goal}, 40.0, 100.0);
  const std::vector<Vec2> route = pfmc::plan_route(t, g, start, goal, c);
  ASSERT_FALSE(route.empty());
  expect_route_clears(t, route, start, c);
  for (const Vec2& w : route) EXPECT_LT(std::fabs(w.y()), 300.0);
}

TEST(Route, NoWayRoundGivesNoRoute) {
  // A wall far wider than the grid's reach round it, and a level below its
  // saddles: nothing clears, and the planner says so rather than cut through.
  std::vector<double> ys;
  for (int k = -12; k <= 12; ++k) ys.push_back(300.0 * k);
  const pfmc::TerrainParams t = wall(ys);
  const Vec2 start(-3000.0, 0.0), goal(0.0, 0.0);
  pfmc::Clearance c = glide();
  const pfmc::RouteGrid g = pfmc::build_route_grid(t, {start, goal}, 40.0, 100.0);
  EXPECT_TRUE(pfmc::plan_route(t, g, start, goal, c).empty());
  // High enough to cross everywhere: the straight line clears.
  c.level0_m = 3000.0;
  EXPECT_TRUE(pfmc::segment_clear(t, nullptr, start, goal, c, 0.0, 20.0, 100.0));
}

TEST(Route, TheGridHoldsTheHighestGroundWithinTheMargin) {
  // Cells 40 m apart, a margin of 100 m taken as 3 cells (120 m) each way:
  // a cell holds the highest ground among the cell centres within 120 m of
  // its own. Beside the summit the top is within a half cell of it; 400 m out
  // it is the ground 240–300 m out.
  const pfmc::TerrainParams t = wall({0.0});
  const pfmc::RouteGrid g = pfmc::build_route_grid(t, {Vec2(-2000.0, 0.0), Vec2(0.0, 0.0)}, 40.0, 100.0);
  auto h = [&](double y) { return pfmc::terrain_height_m(t, -1500.0, y); };
  EXPECT_GE(g.top_at(t, Vec2(-1500.0, 100.0)), h(28.3) - 1e-9);
  const double far = g.top_at(t, Vec2(-1500.0, 400.0));
  EXPECT_GE(far, h(300.0) - 1e-9);
  EXPECT_LE(far, h(240.0) + 1e-9);
}

TEST(Route, AFarReleaseGetsACoarserGridNotAHugeOne) {
  // 60 km from the target at 40 m would be 1500 cells a side: the cells grow
  // so that the longer side has about 1000, and the route still goes round.
  const pfmc::TerrainParams t = wall({-600.0, -300.0, 0.0, 300.0, 600.0});
  const Vec2 start(-60000.0, 30.0), goal(0.0, 0.0);
  const pfmc::RouteGrid g = pfmc::build_route_grid(t, {start, goal}, 40.0, 100.0);
  EXPECT_GT(g.cell_m, 40.0);
  EXPECT_LE(g.nx, 1010);
  EXPECT_LE(static_cast<long>(g.nx) * g.ny, 1010L * 1010L);
  pfmc::Clearance c;  // high enough to get there, not to cross the wall at the end
  c.level0_m = 1000.0 + 60000.0 / 30.0;
  c.drop_per_m = 1.0 / 30.0;
  c.foot_m = 20.0;
  const std::vector<Vec2> route = pfmc::plan_route(t, g, start, goal, c);
  ASSERT_FALSE(route.empty());
  double y_far = 0.0;
  for (const Vec2& w : route) y_far = std::max(y_far, std::fabs(w.y()));
  EXPECT_GT(y_far, 700.0);
}
