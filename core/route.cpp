#include "core/route.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "core/terrain.hpp"

namespace pfmc {

double RouteGrid::top_at(const TerrainParams& terrain, const Vec2& p_m) const {
  const int i = static_cast<int>(std::lround((p_m.x() - x0_m) / cell_m));
  const int j = static_cast<int>(std::lround((p_m.y() - y0_m) / cell_m));
  if (i < 0 || j < 0 || i >= nx || j >= ny) return terrain_height_m(terrain, p_m.x(), p_m.y()) - terrain.base_m;
  return top_m[static_cast<std::size_t>(j) * nx + i];
}

RouteGrid build_route_grid(const TerrainParams& terrain, const std::vector<Vec2>& points_m, double cell_m,
                           double margin_m) {
  double lo_x = std::numeric_limits<double>::max(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
  auto take = [&](double x, double y, double r) {
    lo_x = std::min(lo_x, x - r);
    lo_y = std::min(lo_y, y - r);
    hi_x = std::max(hi_x, x + r);
    hi_y = std::max(hi_y, y + r);
  };
  for (const Vec2& p : points_m) take(p.x(), p.y(), 0.0);
  for (const Peak& pk : terrain.peaks) take(pk.x_m, pk.y_m, 3.0 * std::max(pk.xs_m, pk.ys_m));
  // Releases far from the terrain would make the grid huge: a million cells
  // at most (a 40 km square at 40 m), coarser beyond.
  const double span = std::max(hi_x - lo_x, hi_y - lo_y) + 2.0 * (margin_m + 4.0 * cell_m);
  cell_m = std::max(cell_m, span / 1000.0);
  const double pad = margin_m + 4.0 * cell_m;
  RouteGrid g;
  g.cell_m = cell_m;
  g.x0_m = lo_x - pad;
  g.y0_m = lo_y - pad;
  g.nx = static_cast<int>(std::ceil((hi_x - lo_x + 2.0 * pad) / cell_m)) + 1;
  g.ny = static_cast<int>(std::ceil((hi_y - lo_y + 2.0 * pad) / cell_m)) + 1;
  const std::size_t n = static_cast<std::size_t>(g.nx) * g.ny;
  std::vector<double> h(n);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i)
      h[static_cast<std::size_t>(j) * g.nx + i] =
          terrain_height_m(terrain, g.x0_m + i * cell_m, g.y0_m + j * cell_m) - terrain.base_m;
  // The highest ground within the margin: a running maximum along x, then y
  // (a square of half-width w cells, w·cell ≥ margin).
  const int w = static_cast<int>(std::ceil(margin_m / cell_m));
  std::vector<double> t(n);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      double m = 0.0;
      for (int q = std::max(0, i - w); q <= std::min(g.nx - 1, i + w); ++q) m = std::max(m, h[static_cast<std::size_t>(j) * g.nx + q]);
      t[static_cast<std::size_t>(j) * g.nx + i] = m;
    }
  g.top_m.assign(n, 0.0);
  for (int j = 0; j < g.ny; ++j)
    for (int i = 0; i < g.nx; ++i) {
      double m = 0.0;
      for (int q = std::max(0, j - w); q <= std::min(g.ny - 1, j + w); ++q) m = std::max(m, t[static_cast<std::size_t>(q) * g.nx + i]);
      g.top_m[static_cast<std::size_t>(j) * g.nx + i] = m;
    }
  return g;
}

bool segment_clear(const TerrainParams& terrain, const RouteGrid* grid, const Vec2& a_m, const Vec2& b_m,
                   const Clearance& c, double d0_m, double step_m, double margin_m) {
  const Vec2 ab = b_m - a_m;
  const double len = ab.norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step_m)));
  const Vec2 side = len > 0.0 ? Vec2(Vec2(-ab.y(), ab.x()) * (margin_m / len)) : Vec2::Zero();
  for (int k = 1; k <= n; ++k) {
    const double f = static_cast<double>(k) / n;
    const Vec2 p = a_m + f * ab;
    const double d = d0_m + f * len;
    if (grid) {
      if (!c.clears(grid->top_at(terrain, p), d)) return false;
      continue;
    }
    for (const Vec2& q : {p, Vec2(p + side), Vec2(p - side)})
      if (!c.clears(terrain_height_m(terrain, q.x(), q.y()) - terrain.base_m, d)) return false;
  }
  return true;
}

std::vector<Vec2> plan_route(const TerrainParams& terrain, const RouteGrid& g, const Vec2& start_m, const Vec2& goal_m,
                             const Clearance& c) {
  auto cell_of = [&](const Vec2& p, int& i, int& j) {
    i = static_cast<int>(std::lround((p.x() - g.x0_m) / g.cell_m));
    j = static_cast<int>(std::lround((p.y() - g.y0_m) / g.cell_m));
    return i >= 0 && j >= 0 && i < g.nx && j < g.ny;
  };
  int si = 0, sj = 0, gi = 0, gj = 0;
  if (!cell_of(start_m, si, sj) || !cell_of(goal_m, gi, gj)) return {};
  const std::size_t n = static_cast<std::size_t>(g.nx) * g.ny;
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> from(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  const int start = sj * g.nx + si, goal = gj * g.nx + gi;
  // A*: the straight distance to the goal never overestimates what is left
  // and is consistent, so a cell leaves the queue at its shortest distance,
  // as Dijkstra's would, having searched only toward the goal.
  auto to_go = [&](int at) { return g.cell_m * std::hypot(at % g.nx - gi, at / g.nx - gj); };
  dist[start] = 0.0;
  open.push({to_go(start), start});
  const double diag = std::sqrt(2.0) * g.cell_m;
  while (!open.empty()) {
    const auto [f, at] = open.top();
    open.pop();
    const double d = dist[at];
    if (f > d + to_go(at) + 1e-9) continue;  // a stale entry
    if (at == goal) break;
    const int i = at % g.nx, j = at / g.nx;
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0) continue;
        const int ni = i + di, nj = j + dj;
        if (ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
        const int to = nj * g.nx + ni;
        const double nd = d + (di != 0 && dj != 0 ? diag : g.cell_m);
        // The goal cell is taken as reachable: the aim and the loiter are
        // clear by construction, and the pattern is the plan's business.
        if (nd >= dist[to] || (to != goal && !c.clears(g.top_m[to], nd))) continue;
        dist[to] = nd;
        from[to] = at;
        open.push({nd + to_go(to), to});
      }
  }
  if (from[goal] < 0) return {};
  std::vector<Vec2> cells;
  for (int at = goal; at != start; at = from[at])
    cells.push_back(Vec2(g.x0_m + (at % g.nx) * g.cell_m, g.y0_m + (at / g.nx) * g.cell_m));
  std::reverse(cells.begin(), cells.end());
  cells.back() = goal_m;
  // Shortened: from each waypoint, on to the farthest cell of the path the
  // straight line to which clears (on the grid, at the distance flown so far).
  std::vector<Vec2> route;
  Vec2 at = start_m;
  double flown = 0.0;
  std::size_t k = 0;
  while (k < cells.size()) {
    std::size_t far = k;
    for (std::size_t q = cells.size(); q-- > k + 1;)
      if (segment_clear(terrain, &g, at, cells[q], c, flown, 0.5 * g.cell_m, 0.0)) {
        far = q;
        break;
      }
    flown += (cells[far] - at).norm();
    at = cells[far];
    route.push_back(at);
    k = far + 1;
  }
  return route;
}

}  // namespace pfmc
