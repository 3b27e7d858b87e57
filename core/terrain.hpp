// Gaussian-peak terrain (Eq. 9) and the altitude-dependent obstacles it makes
// for the SVV (docs/model.md §4).
#pragma once

#include <vector>

#include "core/scenario.hpp"

namespace pfmc {

/// h(x, y) of Eq. 9 [m].
double terrain_height_m(const TerrainParams& terrain, double x_m, double y_m);

/// The summed terrain's gradient ∇h at (x, y) [m/m].
Vec2 terrain_gradient(const TerrainParams& terrain, double x_m, double y_m);

/// Where the summed terrain rises above a level near a point: the boundary
/// of {(x, y) : h(x, y) − h0 > level_m}, the super-level set of the whole of
/// Eq. 9 (so a saddle between two peaks above the level joins them into one
/// region).
struct ContourDistance {
  bool found = false;           ///< a boundary within reach_m
  double distance_m = 0.0;      ///< signed horizontal distance to it: negative inside the region
  Vec2 boundary_m = Vec2::Zero();  ///< the nearest boundary point found
  Vec2 outward = Vec2::Zero();  ///< unit normal there, away from the region (−∇h/|∇h|)
};

/// The nearest boundary point within reach_m of p, by a ray search (one ray
/// every 360°/rays, marched in steps no longer than a quarter of the
/// narrowest peak's scale, each crossing bisected) refined by projecting
/// along the level curve. The reported distance is never more than
/// tolerance_m beyond the true one where the region's boundary turns no
/// tighter than the peaks' scales (tests/test_terrain.cpp samples h around p
/// to check it). The exhaustive reference the step loop's faster search
/// (core/obstacle_field.hpp) is tested against.
ContourDistance contour_distance(const TerrainParams& terrain, const Vec2& p_m, double level_m, double reach_m,
                                 int rays = 64, double tolerance_m = 0.5);

/// The widest obstacle a peak can make at any altitude [m]: its foot contour
/// s·sqrt(ln(1/κ)), or the cylinder radius.
double widest_obstacle_radius_m(const TerrainParams& terrain, const Peak& peak);

/// A cheap upper bound on h(x, y) [m]: h0 + Σ h_i / (1 + q + q²/2 + q³/6),
/// q_i the exponent of Eq. 9 (the series of e^q truncated, so e^{−q} is
/// below its inverse for q ≥ 0). No exp: the step loop uses it to skip
/// terrain evaluations that cannot matter.
double terrain_upper_bound_m(const TerrainParams& terrain, double x_m, double y_m);

/// terrain_upper_bound_m as a test, without a division: the step loop asks,
/// once per parafoil-step, whether the terrain under (x, y) provably stays
/// below a height, and the division unit was its bottleneck. The per-peak
/// terms h_i / P_i are summed as one fraction N / D and compared as N < t·D.
/// Each P_i is capped at 1e6 (which only raises the bound), so D stays finite
/// for up to 50 peaks; beyond that an overflowed D makes the test answer
/// false, the safe answer. Holds a reference to `terrain`, which must outlive it.
class TerrainBound {
 public:
  explicit TerrainBound(const TerrainParams& terrain);
  /// True only if terrain_upper_bound_m(x, y) − h0 < rise_m [m above the base].
  bool below(double x_m, double y_m, double rise_m) const;
  /// rise_m − (bound − h0) [m] when below() holds, else a negative number.
  double margin_m(double x_m, double y_m, double rise_m) const;
  /// A Lipschitz constant of the bound over horizontal position [m per m of
  /// |Δx| + |Δy|]: the bound moves by at most this times the distance moved,
  /// so a margin found once holds until that much has been flown.
  double slope_bound() const { return slope_bound_; }
  /// A Lipschitz constant of the bound [m per m of |Δx| + |Δy|] that holds
  /// everywhere within reach_m (Euclidean) of (x_m, y_m): far from the peaks
  /// the bound is nearly flat, and slope_bound() is the worst case anywhere.
  /// Never above slope_bound() (up to rounding).
  double slope_within(double x_m, double y_m, double reach_m) const;
  /// Upper bound of 2√q P′(q)/P(q)² over q ≥ s_lo² (s_lo may be negative),
  /// the steepness of one term h/P(q) per unit of √q: 0.85 up to the
  /// maximum at √q ≈ 0.6904, the (decreasing) value itself beyond.
  static double steepness_beyond(double s_lo);

 private:
  struct Term {
    double x_m, y_m, inv_xs, inv_ys, height_m;  ///< centre, 1/σ, max(h_i, 0)
    double inv_sigma_min;                       ///< 1/min(σ_x, σ_y) [1/m]
  };
  std::vector<Term> terms_;
  double slope_bound_ = 0.0;
  void fraction(double x_m, double y_m, double& num, double& den) const;
};

/// One SVV obstacle as seen from a horizontal position at one altitude.
struct Obstacle {
  int peak = -1;           ///< index into TerrainParams::peaks
  double radius_m = 0.0;   ///< r_i: contour radius at z - c, the cylinder radius, or (summed) the boundary's radius of curvature
  double distance_m = 0.0; ///< d_i: horizontal distance to the centre (normalised and rescaled for anisotropic peaks)
  Vec2 away = Vec2::Zero();///< unit outward normal of the contour through the position (r_p of Eq. 13)
  double slope = 0.0;      ///< |∇h| at the boundary [m/m]: how far it moves out per metre the level sinks is 1/slope (0: a wall that does not move)
  double sink_room_m = 0.0;///< how far the obstacle's level can still sink before it reaches the foot [m]
};

/// The per-peak rule's contour height ζ above h0 at altitude z [m]: z − c − h0, at least κ·h_i.
double peak_contour_level_m(const TerrainParams& terrain, const Peak& peak, double z_m);

/// Contour radius r_i(z) of peak `peak` at altitude z [m] (§4), or a negative
/// number when the peak is not an obstacle at that altitude (z - c ≥ h0 + h_i).
double obstacle_radius_m(const TerrainParams& terrain, const Peak& peak, double z_m);

/// The obstacles active at altitude z around horizontal position p, written to
/// `out` (room for terrain.peaks.size()). Returns how many. Peaks that cannot
/// affect p (farther than r_i + reach_m) are skipped before any log or sqrt.
int active_obstacles(const TerrainParams& terrain, const Vec2& p_m, double z_m, double reach_m,
                     Obstacle* out);

/// active_obstacles with each peak's scale and widest contour computed once,
/// for the step loop. Holds a reference to `terrain`, which must outlive it.
class ObstacleFinder {
 public:
  explicit ObstacleFinder(const TerrainParams& terrain);
  int find(const Vec2& p_m, double z_m, double reach_m, Obstacle* out) const;

  // The per-peak constants find() tests with, for the vector range test (core/lanes.hpp).
  double scale_m(int k) const { return scale_m_[k]; }
  double inv_xs(int k) const { return inv_xs_[k]; }
  double inv_ys(int k) const { return inv_ys_[k]; }
  double widest_m(int k) const { return widest_m_[k]; }

 private:
  const TerrainParams& terrain_;
  std::vector<double> scale_m_;       ///< s_i = sqrt(xs·ys)
  std::vector<double> inv_xs_, inv_ys_;  ///< 1/σ [1/m], so that the step loop multiplies
  std::vector<double> widest_m_;      ///< the foot contour (or the cylinder)
};

}  // namespace pfmc
