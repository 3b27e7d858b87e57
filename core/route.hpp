// A route round terrain the parafoil cannot clear: the SVV fields are local
// and react at the buffer's edge, which round a wall or a ridge is too late
// and on the wrong side as often as not. A guidance unit that knows the
// terrain plans the way round before it gets there; this is that plan, on a
// grid, at the height the parafoil will have when it reaches each cell.
#pragma once

#include <vector>

#include "core/scenario.hpp"

namespace pfmc {

/// The terrain's tops on a square grid, each cell holding the highest ground
/// [m above h0] within margin_m of its centre (a square of that half-width),
/// so that a path through free cells keeps that far from the obstacle.
struct RouteGrid {
  double x0_m = 0.0, y0_m = 0.0;  ///< centre of cell (0, 0)
  double cell_m = 0.0;
  int nx = 0, ny = 0;
  std::vector<double> top_m;      ///< nx × ny, row-major in y
  /// The top at p: the nearest cell's, or the exact ground outside the grid
  /// (no dilation there: the grid covers every peak with its margin).
  double top_at(const TerrainParams& terrain, const Vec2& p_m) const;
};

/// The grid over the box round `points_m` and every peak within three scales,
/// with margin_m more on each side; cells of cell_m, or coarser where that
/// would make more than 1000 a side.
RouteGrid build_route_grid(const TerrainParams& terrain, const std::vector<Vec2>& points_m, double cell_m,
                           double margin_m);

/// What a parafoil can clear: at ground distance d along its path the obstacle
/// level is level0_m − drop_per_m·d [m above h0] (its height less the
/// clearance margin, sinking with the glide); ground below foot_m is never an
/// obstacle, but below ground_level_m (the level at which it is down to h0)
/// it reaches nothing.
struct Clearance {
  double level0_m = 0.0;
  double drop_per_m = 0.0;
  double foot_m = 0.0;
  double ground_level_m = -50.0;
  bool clears(double top_m, double d_m) const {
    const double level = level0_m - drop_per_m * d_m;
    return level > ground_level_m && (top_m <= foot_m || top_m < level);
  }
};

/// Whether the straight segment a → b clears the terrain, checked every
/// step_m: with the grid when one is given, else on the exact ground at the
/// segment and margin_m to either side of it. The distance along starts at d0_m.
bool segment_clear(const TerrainParams& terrain, const RouteGrid* grid, const Vec2& a_m, const Vec2& b_m,
                   const Clearance& c, double d0_m, double step_m, double margin_m);

/// The shortest way on the grid from start to goal through cells the
/// parafoil clears when it gets there (8-neighbour A*; a cell reached later
/// is lower, so the first arrival is the one that matters), shortened
/// to the waypoints between which the straight line clears. Empty when no
/// way is found. The last waypoint is the goal.
std::vector<Vec2> plan_route(const TerrainParams& terrain, const RouteGrid& grid, const Vec2& start_m,
                             const Vec2& goal_m, const Clearance& c);

}  // namespace pfmc
