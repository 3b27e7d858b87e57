// Wind: mean wind with optional log-law shear, plus `paper` or `dryden` gusts
// (docs/model.md §9). The gust noise comes from its own streams, drawn per time step
// whatever the vehicles do, so that a run's noise is the same for every gain
// setting and gust level.
#pragma once

#include <vector>

#include "core/random.hpp"
#include "core/scenario.hpp"

namespace pfmc {

/// Horizontal mean wind at height `height_agl_m` above the terrain base [m/s].
Vec2 mean_wind_mps(const MeanWind& w, double height_agl_m);

/// The same, with the direction and the log-law normaliser computed once.
class MeanWindField {
 public:
  explicit MeanWindField(const MeanWind& w);
  Vec2 at(double height_agl_m) const;

 private:
  Vec2 ref_mps_;
  bool shear_;
  double roughness_m_;
  double inv_log_ref_;
};

/// MIL-F-8785C Dryden length scale and intensity at one height (docs/model.md §9).
struct DrydenScales {
  double length_u_m = 0.0;   ///< L_u = L_v
  double sigma_u_mps = 0.0;  ///< σ_u = σ_v
};
/// Below 1000 ft the low-altitude formulas, above 2000 ft L = 1750 ft and the
/// configured σ, linear in between. Heights below 10 ft are treated as 10 ft.
DrydenScales dryden_scales(const GustParams& g, double height_agl_m);

/// Generates the gust of every parafoil, one call per time step.
class GustGenerator {
 public:
  /// @param mean_toward_rad Dryden's longitudinal axis (the mean wind direction).
  GustGenerator(const GustParams& params, int n_parafoils, std::uint64_t campaign_seed,
                std::uint64_t run_index, double mean_toward_rad, double dt_s);

  /// Advances to time t_s (called with t = 0, Δt, 2Δt, … in order) and writes
  /// the horizontal gust of each parafoil to `out` [m/s]. `height_agl_m` gives
  /// each parafoil's height (Dryden's scales; a shared field uses parafoil 0's).
  void advance(double t_s, const double* height_agl_m, Vec2* out);

 private:
  struct Stream {
    Engine engine;
    // paper
    Vec2 knot_prev = Vec2::Zero();
    Vec2 knot_next = Vec2::Zero();
    double knot_direction_rad = 0.0;
    double knot_next_time_s = 0.0;
    // dryden: longitudinal OU state (unit variance) and lateral two-state filter
    double x_u = 0.0;
    double z1 = 0.0;
    double z2 = 0.0;
  };
  Vec2 draw_knot(Stream& s);
  Vec2 step_paper(Stream& s, double t_s);
  Vec2 step_dryden(Stream& s, double height_agl_m);

  GustParams p_;
  double dt_s_;
  Vec2 axis_u_;
  Vec2 axis_v_;
  std::vector<Stream> streams_;
  int n_parafoils_;
};

}  // namespace pfmc
