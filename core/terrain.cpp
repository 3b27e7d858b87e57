#include "core/terrain.hpp"

#include <algorithm>
#include <limits>
#include <cmath>

#include "core/fastmath.hpp"
#include "core/obstacle_field.hpp"
#include "core/vehicle.hpp"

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

Vec2 terrain_gradient(const TerrainParams& terrain, double x_m, double y_m) {
  Vec2 g = Vec2::Zero();
  for (const Peak& pk : terrain.peaks) {
    const double u = (x_m - pk.x_m) / pk.xs_m;
    const double v = (y_m - pk.y_m) / pk.ys_m;
    const double q = u * u + v * v;
    if (q >= 25.0) continue;
    const double e = pk.height_m * fm::exp(-q);
    g += Vec2(-2.0 * u / pk.xs_m * e, -2.0 * v / pk.ys_m * e);
  }
  return g;
}

ContourDistance contour_distance(const TerrainParams& terrain, const Vec2& p_m, double level_m, double reach_m,
                                 int rays, double tolerance_m) {
  ContourDistance out;
  if (terrain.peaks.empty() || rays < 4) return out;
  // f > 0 inside the region.
  auto f = [&](const Vec2& q) { return terrain_height_m(terrain, q.x(), q.y()) - terrain.base_m - level_m; };
  double scale_m = std::numeric_limits<double>::infinity();
  for (const Peak& pk : terrain.peaks) scale_m = std::min({scale_m, pk.xs_m, pk.ys_m});
  const double step_m = std::min(scale_m / 4.0, reach_m / 16.0);
  const bool inside = f(p_m) > 0.0;
  // The first crossing of the level along each ray, each then slid to the
  // nearest point of its stretch of the curve: one ray's nearest stretch may
  // not hold the nearest point, where two lobes of the region face p.
  double best = std::numeric_limits<double>::infinity();
  std::vector<Vec2> crossings;
  for (int k = 0; k < rays; ++k) {
    const double a = 2.0 * kPi * k / rays;
    const Vec2 d(std::cos(a), std::sin(a));
    double r0 = 0.0;
    for (double r1 = step_m; r0 < reach_m; r1 += step_m) {
      if ((f(p_m + r1 * d) > 0.0) != inside) {
        double lo = r0, hi = r1;  // the crossing, to well below the tolerance
        while (hi - lo > 0.01 * tolerance_m) {
          const double mid = 0.5 * (lo + hi);
          ((f(p_m + mid * d) > 0.0) != inside ? hi : lo) = mid;
        }
        crossings.push_back(p_m + hi * d);
        best = std::min(best, hi);
        break;
      }
      r0 = r1;
    }
  }
  if (!(best <= reach_m)) return out;
  // Newton steps along the gradient onto the level curve; false if they do not get there.
  auto project = [&](Vec2& c) {
    for (int n = 0; n < 12 && !(std::fabs(f(c)) < 1e-9); ++n) {
      const Vec2 gc = terrain_gradient(terrain, c.x(), c.y());
      if (gc.squaredNorm() < 1e-18) return false;
      c -= gc * (f(c) / gc.squaredNorm());
    }
    return std::fabs(f(c)) < 1e-6;
  };
  auto slide = [&](Vec2 q) {
    const Vec2 start = q;
    if (!project(q)) q = start;
    // Slide along the level curve toward p: the closest point has its normal
    // through p. Each round moves q toward p's foot on the tangent, then back
    // onto the curve, while that brings it closer.
    for (int it = 0; it < 50; ++it) {
      const Vec2 g = terrain_gradient(terrain, q.x(), q.y());
      if (g.squaredNorm() < 1e-18) break;
      const Vec2 t(-g.y(), g.x());
      const Vec2 step = t * (t.dot(p_m - q) / t.squaredNorm());
      // The tangent's foot overshoots where the curve bends away from p:
      // halve the step until the point on the curve is closer.
      bool moved = false;
      for (double frac = 1.0; frac > 1e-3 && !moved; frac *= 0.5) {
        Vec2 c = q + frac * step;
        if (project(c) && (c - p_m).norm() < (q - p_m).norm()) {
          moved = (c - q).norm() >= 0.01 * tolerance_m;
          q = c;
          if (!moved) break;
        }
      }
      if (!moved) break;
    }
    return q;
  };
  Vec2 q = crossings.front();
  for (const Vec2& x : crossings) {
    const Vec2 c = slide(x);
    if ((c - p_m).norm() < (q - p_m).norm()) q = c;
  }
  const Vec2 g = terrain_gradient(terrain, q.x(), q.y());
  out.found = true;
  out.boundary_m = q;
  out.distance_m = inside ? -(q - p_m).norm() : (q - p_m).norm();
  out.outward = g.squaredNorm() > 0.0 ? Vec2(-g / g.norm()) : Vec2((p_m - q).normalized());
  return out;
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
  if (terrain.obstacle_model == ObstacleModel::summed) {
    const double foot = obstacle_foot_m(terrain);
    return peak.height_m > foot ? std::sqrt(peak.xs_m * peak.ys_m) * std::sqrt(std::log(peak.height_m / foot)) : 0.0;
  }
  return std::sqrt(peak.xs_m * peak.ys_m) * std::sqrt(std::log(1.0 / terrain.foot_fraction));
}

double peak_contour_level_m(const TerrainParams& terrain, const Peak& peak, double z_m) {
  return std::max(z_m - terrain.clearance_margin_m - terrain.base_m, terrain.foot_fraction * peak.height_m);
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
    // A Gaussian's slope on its contour of height ζ is 2·ζ·r/s²; the cylinder's wall does not move.
    const double zeta = peak_contour_level_m(terrain_, pk, z_m);
    ob.slope = terrain_.obstacle_model == ObstacleModel::cylinder || r <= 0.0 ? 0.0 : 2.0 * zeta * r / (s * s);
    ob.sink_room_m = zeta - terrain_.foot_fraction * pk.height_m;
  }
  return n;
}

int active_obstacles(const TerrainParams& terrain, const Vec2& p_m, double z_m, double reach_m,
                     Obstacle* out) {
  return ObstacleFinder(terrain).find(p_m, z_m, reach_m, out);
}

}  // namespace pfmc
