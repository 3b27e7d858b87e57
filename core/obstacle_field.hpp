// The obstacles the SVV avoids (docs/model.md §4): by default regions of the
// summed terrain of Eq. 9 above the parafoil's altitude less the clearance
// margin, one avoidance term per connected region; the older per-peak
// contours and the paper's cylinders stay as options for comparison.
#pragma once

#include <vector>

#include "core/scenario.hpp"
#include "core/terrain.hpp"

namespace pfmc {

/// The lowest level [m above h0] any `summed` obstacle is taken at: κ times
/// the highest peak, but never above the strike height, so that every piece
/// of ground a touchdown would count as a strike lies inside the obstacle
/// set near the ground.
double obstacle_foot_m(const TerrainParams& terrain);

/// Ground higher than this above h0 is obstacle at altitude z [m]: z − c − h0,
/// raised to the foot (`summed`), for the models that use a level.
double obstacle_level_m(const TerrainParams& terrain, double z_m);

/// What one parafoil's summed search remembers between steps: the peaks near
/// it and the boundary point of each region it saw, followed from step to
/// step (projected onto the new level, slid to the new nearest point) and
/// searched afresh every kRefreshSteps calls.
struct ObstacleTrack {
  static constexpr int kMaxRegions = 8;
  static constexpr int kRefreshSteps = 20;
  /// The fresh search looks this much beyond the reach [m], so that in
  /// kRefreshSteps steps nothing it did not see can come within the reach
  /// (25 m/s of closing for 2 s at 0.1 s steps, with room to spare).
  static constexpr double kSkin_m = 70.0;
  /// h − h0 [m], ∇h, the level curve's curvature [1/m] and the peak dominating there, at one point.
  struct Derivs {
    double h = 0.0, kappa = 0.0;
    Vec2 g = Vec2::Zero();
    int dominant = 0;
  };
  int age = 0;          ///< calls since the fresh search; 0: none to follow
  int n_regions = 0;       ///< points followed (several may belong to one region)
  Vec2 q_m[kMaxRegions];  ///< boundary points nearest to p along their stretch of the curve, at the last call
  Derivs d[kMaxRegions];  ///< and the terrain's derivatives there
  int group[kMaxRegions]; ///< the region each point belongs to (points of one region share it)
  int n_local = 0;
  int local[64];
};

/// The obstacle terms seen from one position, for any obstacle model.
/// Holds a reference to `terrain`, which must outlive it. Thread safe (const).
class ObstacleField {
 public:
  /// Summed-terrain peaks farther than this (Eq. 9 exponent, normalised
  /// distance) from the reach add less than e^{−28} of their height: left out.
  static constexpr double kFarNormalised = 5.3;
  /// A peak that adds less than this anywhere within the reach [m] is left
  /// out of the summed search: it moves a boundary by at most this over the
  /// slope there, far inside the search's 0.5 m tolerance where the slope is
  /// above 0.1, and the search costs one exp per peak left in.
  static constexpr double kNegligible_m = 0.01;
  /// At most this many peaks take part in one summed evaluation (validate() caps a terrain's peaks at it).
  static constexpr int kMaxPeaks = 64;

  explicit ObstacleField(const TerrainParams& terrain);

  /// Room `find` needs in `out`.
  int capacity() const { return std::max<int>(1, static_cast<int>(terrain_.peaks.size())); }

  /// The obstacle terms whose boundary lies within reach_m of p at altitude
  /// z, written to `out` as the Eq. 12–15 inputs: distance_m − radius_m is
  /// the signed distance D to the boundary (negative inside), `away` the
  /// outward normal there, radius_m the boundary's radius of curvature
  /// (summed) or the contour radius. Returns how many.
  /// With `track`, the summed search follows what it saw the step before
  /// and searches afresh only every ObstacleTrack::kRefreshSteps calls.
  int find(const Vec2& p_m, double z_m, double reach_m, Obstacle* out, ObstacleTrack* track = nullptr) const;

  /// False only where no obstacle at level_m [m above h0] can lie within
  /// reach_m of p: a bound for `summed`, cheap (one exp per peak near the
  /// reach), used to hold the search off. Always true for the other models.
  bool may_reach(const Vec2& p_m, double level_m, double reach_m) const;

  /// Whether p lies inside the obstacle set taken at level_m [m above h0].
  bool inside(const Vec2& p_m, double level_m) const;

  const TerrainParams& terrain() const { return terrain_; }

 private:
  const TerrainParams& terrain_;
  ObstacleFinder per_peak_;
  double foot_m_ = 0.0;
  std::vector<double> inv_xs_, inv_ys_, inv_sigma_min_;
  std::vector<double> negligible_normalised_;  ///< per peak: beyond this normalised distance it adds under kNegligible_m

  int find_summed(const Vec2& p_m, double level_m, double reach_m, Obstacle* out, ObstacleTrack* track) const;
};

}  // namespace pfmc
