#include "core/terrain.hpp"

#include <algorithm>
#include <cmath>

#include "core/fastmath.hpp"

namespace pfmc {

double terrain_height_m(const TerrainParams& terrain, double x_m, double y_m) {
  double h = terrain.base_m;
  for (const Peak& pk : terrain.peaks) {
    const double u = (x_m - pk.x_m) / pk.xs_m;
    const double v = (y_m - pk.y_m) / pk.ys_m;
    const double q = u * u + v * v;
    if (q < 25.0) h += pk.height_m * fm::exp(-q);  // exp(-25) < 1.4e-11: below a micrometre for any peak
  }
  return h;
}

double terrain_upper_bound_m(const TerrainParams& terrain, double x_m, double y_m) {
  double h = terrain.base_m;
  for (const Peak& pk : terrain.peaks) {
    const double u = (x_m - pk.x_m) / pk.xs_m;
    const double v = (y_m - pk.y_m) / pk.ys_m;
    const double q = u * u + v * v;
    h += std::max(0.0, pk.height_m) / (1.0 + q * (1.0 + q * (0.5 + q / 6.0)));  // e^q ≥ 1 + q + q²/2 + q³/6
  }
  return h;
}

TerrainBound::TerrainBound(const TerrainParams& terrain) {
  // Each term f = h/P(q) has |∇f| = h P'(q)/P² |∇q| with |∇q| ≤ 2√q/σ_min and
  // P' = 1 + q + q²/2; max over q ≥ 0 of 2√q P'/P² is 0.848911… (at q ≈ 0.4767,
  // found on a 1e-5 grid), taken as 0.85. The cap at 1e6 only flattens f.
  // |Δ|₂ ≤ |Δx| + |Δy| makes it a bound per metre of either norm.
  for (const Peak& pk : terrain.peaks) {
    terms_.push_back({pk.x_m, pk.y_m, 1.0 / pk.xs_m, 1.0 / pk.ys_m, std::max(0.0, pk.height_m),
                      1.0 / std::min(pk.xs_m, pk.ys_m)});
    slope_bound_ += std::max(0.0, pk.height_m) * 0.85 / std::min(pk.xs_m, pk.ys_m);
  }
}

double TerrainBound::steepness_beyond(double s_lo) {
  // g(q) = 2√q P′/P² rises to 0.848911… at √q ≈ 0.69045 and falls after
  // (tests/test_terrain.cpp checks both on a fine grid).
  if (!(s_lo > 0.6905)) return 0.85;
  const double q = s_lo * s_lo;
  const double p = 1.0 + q * (1.0 + q * (0.5 + q * (1.0 / 6.0)));
  const double dp = 1.0 + q * (1.0 + 0.5 * q);
  // A relative 1e-9 more than g covers the few roundings above.
  return std::min(0.85, 2.0 * s_lo * dp / (p * p) * (1.0 + 1e-9));
}

double TerrainBound::slope_within(double x_m, double y_m, double reach_m) const {
  // Each term's gradient is at most h · g(q) / σ_min, with √q moving by at
  // most reach/σ_min within the reach; g is taken at the nearest such √q.
  double slope = 0.0;
  for (const Term& t : terms_) {
    const double u = (x_m - t.x_m) * t.inv_xs;
    const double v = (y_m - t.y_m) * t.inv_ys;
    const double s_lo = std::sqrt(u * u + v * v) - reach_m * t.inv_sigma_min;
    slope += t.height_m * steepness_beyond(s_lo) * t.inv_sigma_min;
  }
  return slope * (1.0 + 1e-12);
}

void TerrainBound::fraction(double x_m, double y_m, double& num, double& den) const {
  num = 0.0;  // Σ h_i / P_i = num / den
  den = 1.0;
  for (const Term& t : terms_) {
    const double u = (x_m - t.x_m) * t.inv_xs;
    const double v = (y_m - t.y_m) * t.inv_ys;
    const double q = u * u + v * v;
    const double p = std::min(1.0 + q * (1.0 + q * (0.5 + q * (1.0 / 6.0))), 1e6);
    num = num * p + t.height_m * den;
    den *= p;
  }
}

bool TerrainBound::below(double x_m, double y_m, double rise_m) const {
  double num, den;
  fraction(x_m, y_m, num, den);
  return std::isfinite(den) && num < rise_m * den;  // false for NaN or an overflowed denominator
}

double TerrainBound::margin_m(double x_m, double y_m, double rise_m) const {
  double num, den;
  fraction(x_m, y_m, num, den);
  return std::isfinite(den) && num < rise_m * den ? rise_m - num / den : -1.0;
}

double widest_obstacle_radius_m(const TerrainParams& terrain, const Peak& peak) {
  if (terrain.obstacle_model == ObstacleModel::cylinder) return peak.cylinder_radius_m;
  return std::sqrt(peak.xs_m * peak.ys_m) * std::sqrt(std::log(1.0 / terrain.foot_fraction));
}

double obstacle_radius_m(const TerrainParams& terrain, const Peak& peak, double z_m) {
  const double level = z_m - terrain.clearance_margin_m - terrain.base_m;  // contour height above h0
  if (level >= peak.height_m) return -1.0;
  if (terrain.obstacle_model == ObstacleModel::cylinder) return peak.cylinder_radius_m;
  const double zeta = std::max(level, terrain.foot_fraction * peak.height_m);
  const double s = std::sqrt(peak.xs_m * peak.ys_m);
  return s * std::sqrt(std::log(peak.height_m / zeta));
}

ObstacleFinder::ObstacleFinder(const TerrainParams& terrain) : terrain_(terrain) {
  for (const Peak& pk : terrain.peaks) {
    scale_m_.push_back(std::sqrt(pk.xs_m * pk.ys_m));
    inv_xs_.push_back(1.0 / pk.xs_m);
    inv_ys_.push_back(1.0 / pk.ys_m);
    widest_m_.push_back(widest_obstacle_radius_m(terrain, pk));
  }
}

int ObstacleFinder::find(const Vec2& p_m, double z_m, double reach_m, Obstacle* out) const {
  int n = 0;
  const double level = z_m - terrain_.clearance_margin_m - terrain_.base_m;
  for (int k = 0; k < static_cast<int>(terrain_.peaks.size()); ++k) {
    const Peak& pk = terrain_.peaks[k];
    if (level >= pk.height_m) continue;  // flying above this peak's top plus c
    const double s = scale_m_[k];
    const double u = (p_m.x() - pk.x_m) * inv_xs_[k];
    const double v = (p_m.y() - pk.y_m) * inv_ys_[k];
    const double q = u * u + v * v;
    const double far_m = widest_m_[k] + reach_m;
    if (s * s * q > far_m * far_m) continue;  // out of range whatever the altitude: no sqrt, no log
    const double d = s * std::sqrt(q);
    const double r = obstacle_radius_m(terrain_, pk, z_m);
    if (d > r + reach_m) continue;
    Obstacle& ob = out[n++];
    ob.peak = k;
    ob.radius_m = r;
    ob.distance_m = d;
    // Outward normal of the elliptic contour: the gradient of u² + v².
    Vec2 g(u * inv_xs_[k], v * inv_ys_[k]);
    const double gn = g.norm();
    ob.away = gn > 0.0 ? Vec2(g / gn) : Vec2(1.0, 0.0);  // exactly on the centre: a fixed choice
  }
  return n;
}

int active_obstacles(const TerrainParams& terrain, const Vec2& p_m, double z_m, double reach_m,
                     Obstacle* out) {
  return ObstacleFinder(terrain).find(p_m, z_m, reach_m, out);
}

}  // namespace pfmc
