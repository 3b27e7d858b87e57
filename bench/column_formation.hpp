#pragma once
// A formation of n parafoils in `columns` columns behind the scenario's
// leader, `spacing_m` apart, each follower listening to the one ahead of it
// in its column and to its left neighbour (the leader for the first row):
// the large formations of the benchmarks and of the neighbour-search tests.
#include <string>

#include "core/scenario.hpp"
#include "montecarlo/config.hpp"

namespace pfmc::bench {

/// configs/paper.json (under source_dir) flown in the paper gust model at `level`.
inline Scenario paper_with_gusts(const std::string& source_dir, const char* level) {
  Scenario sc = load_scenario(source_dir + "/configs/paper.json");
  sc.gusts.model = GustModelKind::paper;
  apply_gust_level(sc.gusts, level);
  return sc;
}

inline Scenario column_formation(const Scenario& base, int n, int columns, double spacing_m) {
  Scenario sc = base;
  sc.n_parafoils = n;
  sc.vehicles.assign(n, base.vehicles[0]);
  sc.release.assign(n, base.release[0]);
  FormationParams& f = sc.formation;
  f.offsets_m.assign(n, Vec2::Zero());
  f.landing_offsets_m.assign(n, Vec2::Zero());
  f.edges.clear();
  // Behind the leader along its release heading, columns to its side.
  const double h = base.release[0].heading_rad;
  const Vec2 back(-std::cos(h), -std::sin(h)), side(-std::sin(h), std::cos(h));
  for (int i = 1; i < n; ++i) {
    const int row = i / columns, col = i % columns;
    f.offsets_m[i] = spacing_m * (row * back + col * side);
    f.landing_offsets_m[i] = f.offsets_m[i];
    sc.release[i].p_m.head<2>() += f.offsets_m[i];
    f.edges.push_back({i, i >= columns ? i - columns : 0, 1.0});
    if (col > 0) f.edges.push_back({i, i - 1, 1.0});
  }
  return sc;
}

}  // namespace pfmc::bench
