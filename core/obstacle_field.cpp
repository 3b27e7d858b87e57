#include "core/obstacle_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/fastmath.hpp"
#include "core/vehicle.hpp"

namespace pfmc {

double obstacle_foot_m(const TerrainParams& terrain) {
  double top = 0.0;
  for (const Peak& pk : terrain.peaks) top = std::max(top, pk.height_m);
  // A floor keeps ln(level) finite: Gaussians are positive everywhere.
  return std::max(std::min(terrain.foot_fraction * top, terrain.strike_height_m), 0.1);
}

double obstacle_level_m(const TerrainParams& terrain, double z_m) {
  const double level = z_m - terrain.clearance_margin_m - terrain.base_m;
  return terrain.obstacle_model == ObstacleModel::summed ? std::max(level, obstacle_foot_m(terrain)) : level;
}

namespace {

/// h − h0 of the peaks near the point of interest, with its derivatives.
struct LocalTerrain {
  explicit LocalTerrain(const TerrainParams& terrain) : t(terrain) {}
  const TerrainParams& t;
  int idx[ObstacleField::kMaxPeaks];
  int n = 0;

  double height(const Vec2& p) const {
    double sum = 0.0;
    for (int j = 0; j < n; ++j) {
      const Peak& pk = t.peaks[idx[j]];
      const double u = (p.x() - pk.x_m) / pk.xs_m, v = (p.y() - pk.y_m) / pk.ys_m;
      sum += pk.height_m * fm::exp(-(u * u + v * v));
    }
    return sum;
  }
  double height(const Vec2& p, Vec2& grad) const {
    double sum = 0.0;
    grad = Vec2::Zero();
    for (int j = 0; j < n; ++j) {
      const Peak& pk = t.peaks[idx[j]];
      const double u = (p.x() - pk.x_m) / pk.xs_m, v = (p.y() - pk.y_m) / pk.ys_m;
      const double e = pk.height_m * fm::exp(-(u * u + v * v));
      sum += e;
      grad += Vec2(-2.0 * u / pk.xs_m * e, -2.0 * v / pk.ys_m * e);
    }
    return sum;
  }
  /// h − h0, ∇h, the level curve's curvature (positive where the region above
  /// it is convex: 1/r on a circular contour of radius r) and the dominant
  /// peak at p, in one pass.
  using Derivs = ObstacleTrack::Derivs;
  Derivs derivs(const Vec2& p) const {
    Derivs d;
    double hxx = 0.0, hyy = 0.0, hxy = 0.0, top = -1.0;
    for (int j = 0; j < n; ++j) {
      const Peak& pk = t.peaks[idx[j]];
      const double u = (p.x() - pk.x_m) / pk.xs_m, v = (p.y() - pk.y_m) / pk.ys_m;
      const double e = pk.height_m * fm::exp(-(u * u + v * v));
      const double ax = 1.0 / pk.xs_m, ay = 1.0 / pk.ys_m;
      d.h += e;
      d.g += Vec2(-2.0 * u * ax * e, -2.0 * v * ay * e);
      hxx += (4.0 * u * u - 2.0) * ax * ax * e;
      hyy += (4.0 * v * v - 2.0) * ay * ay * e;
      hxy += 4.0 * u * v * ax * ay * e;
      if (e > top) top = e, d.dominant = idx[j];
    }
    const double hx = d.g.x(), hy = d.g.y(), g2 = hx * hx + hy * hy;
    if (g2 > 0.0) d.kappa = -(hxx * hy * hy - 2.0 * hxy * hx * hy + hyy * hx * hx) / (g2 * std::sqrt(g2));
    return d;
  }
};

/// Newton steps on ln h − ln level along ∇ln h, each no longer than
/// max_step_m, onto the level curve; false if they do not get there.
bool project(const LocalTerrain& L, double log_level, double max_step_m, Vec2& c) {
  for (int it = 0; it < 16; ++it) {
    Vec2 g;
    const double h = L.height(c, g);
    if (!(h > 0.0)) return false;
    const double f = std::log(h) - log_level;
    if (std::fabs(f) < 1e-10) return true;
    const Vec2 gl = g / h;  // ∇ ln h
    const double n2 = gl.squaredNorm();
    if (!(n2 > 1e-24)) return false;
    Vec2 step = gl * (-f / n2);
    const double len = step.norm();
    if (len > max_step_m) step *= max_step_m / len;
    c += step;
  }
  const double h = L.height(c);
  return h > 0.0 && std::fabs(std::log(h) - log_level) < 1e-7;
}

/// The first crossing of the level along p + t·d, t ∈ (0, t_max]: marched in
/// steps of step_m unless [0, t_max] is known to bracket it, then refined by
/// Newton on ln h kept inside the bracket. Negative when there is none.
double ray_crossing(const LocalTerrain& L, const Vec2& p, const Vec2& d, double level, double log_level, bool inside0,
                    double t_max, double step_m, bool bracketed) {
  double lo = 0.0, hi = t_max;
  if (!bracketed) {
    hi = -1.0;
    for (double t0 = 0.0; t0 < t_max;) {
      const double t1 = std::min(t0 + step_m, t_max);
      if ((L.height(p + t1 * d) > level) != inside0) {
        lo = t0;
        hi = t1;
        break;
      }
      t0 = t1;
    }
    if (hi < 0.0) return -1.0;
  }
  double t = lo;
  for (int it = 0; it < 40; ++it) {
    Vec2 g;
    const double h = L.height(p + t * d, g);
    const bool in = h > level;
    (in == inside0 ? lo : hi) = t;
    const double f = h > 0.0 ? std::log(h) - log_level : -std::numeric_limits<double>::infinity();
    if (std::fabs(f) < 1e-10 || hi - lo < 1e-4) break;
    const double df = h > 0.0 ? g.dot(d) / h : 0.0;
    double tn = df != 0.0 && std::isfinite(f) ? t - f / df : 0.5 * (lo + hi);
    if (!(tn > lo && tn < hi)) tn = 0.5 * (lo + hi);
    t = tn;
  }
  return t;
}

/// Slides q along the level curve to the point nearest p: that point's
/// normal passes through p. Each round is a Newton step on the squared
/// distance along the curve (the tangent's foot of p, scaled by the
/// curvature's 1/(1 + κ n·(p − q)): a plain foot step overshoots nearly
/// twofold where the curve bulges toward p with a radius near the distance),
/// then back onto the curve, kept while it brings q closer.
Vec2 slide(const LocalTerrain& L, double log_level, double max_step_m, const Vec2& p, Vec2 q) {
  for (int it = 0; it < 24; ++it) {
    const LocalTerrain::Derivs d = L.derivs(q);
    const Vec2& g = d.g;
    const double kappa = d.kappa;
    if (!(g.squaredNorm() > 1e-30)) break;
    const Vec2 n_out = -g.normalized();
    const Vec2 tan(-n_out.y(), n_out.x());
    const double denom = std::max(0.25, 1.0 + kappa * n_out.dot(p - q));
    Vec2 step = tan * (tan.dot(p - q) / denom);
    const double len = step.norm();
    if (len < 1e-6) break;
    if (len > max_step_m) step *= max_step_m / len;  // one lobe at a time
    bool moved = false;
    for (double frac = 1.0; frac > 1e-3; frac *= 0.5) {
      Vec2 c = q + frac * step;
      if (project(L, log_level, max_step_m, c) && (c - p).squaredNorm() < (q - p).squaredNorm()) {
        q = c;
        moved = true;
        break;
      }
    }
    if (!moved) break;
  }
  return q;
}

}  // namespace

ObstacleField::ObstacleField(const TerrainParams& terrain) : terrain_(terrain), per_peak_(terrain) {
  foot_m_ = obstacle_foot_m(terrain);
  for (const Peak& pk : terrain.peaks) {
    inv_xs_.push_back(1.0 / pk.xs_m);
    inv_ys_.push_back(1.0 / pk.ys_m);
    inv_sigma_min_.push_back(1.0 / std::min(pk.xs_m, pk.ys_m));
    negligible_normalised_.push_back(pk.height_m > kNegligible_m ? std::sqrt(std::log(pk.height_m / kNegligible_m)) : 0.0);
  }
}

int ObstacleField::find(const Vec2& p_m, double z_m, double reach_m, Obstacle* out, ObstacleTrack* track) const {
  if (terrain_.obstacle_model != ObstacleModel::summed) return per_peak_.find(p_m, z_m, reach_m, out);
  return find_summed(p_m, obstacle_level_m(terrain_, z_m), reach_m, out, track);
}

bool ObstacleField::may_reach(const Vec2& p_m, double level_m, double reach_m) const {
  if (terrain_.obstacle_model != ObstacleModel::summed) return true;
  // Within reach of p, peak k's normalised distance is at least s_k − reach/σ_min.
  double bound = 0.0;
  for (std::size_t k = 0; k < terrain_.peaks.size(); ++k) {
    const Peak& pk = terrain_.peaks[k];
    if (!(pk.height_m > 0.0)) continue;
    const double u = (p_m.x() - pk.x_m) * inv_xs_[k], v = (p_m.y() - pk.y_m) * inv_ys_[k];
    const double lo = std::max(0.0, std::sqrt(u * u + v * v) - reach_m * inv_sigma_min_[k]);
    if (lo > kFarNormalised) continue;
    bound += pk.height_m * fm::exp(-lo * lo);
  }
  return bound > level_m;
}

bool ObstacleField::inside(const Vec2& p_m, double level_m) const {
  const TerrainParams& t = terrain_;
  if (t.obstacle_model == ObstacleModel::summed) return terrain_height_m(t, p_m.x(), p_m.y()) - t.base_m > level_m;
  const double z = level_m + t.clearance_margin_m + t.base_m;
  for (const Peak& pk : t.peaks) {
    const double r = obstacle_radius_m(t, pk, z);
    if (r < 0.0) continue;
    const double u = (p_m.x() - pk.x_m) / pk.xs_m, v = (p_m.y() - pk.y_m) / pk.ys_m;
    if (std::sqrt(pk.xs_m * pk.ys_m) * std::sqrt(u * u + v * v) < r) return true;
  }
  return false;
}

namespace {

/// How far inward from boundary point q (along −n) the ground keeps rising:
/// the distance to the region's crest line [m], up to max_m. A circle's
/// crest is its centre, r away; a ridge's is its spine.
double crest_depth_m(const LocalTerrain& L, const Vec2& q, const Vec2& inward, double step_m, double max_m) {
  for (double t = step_m; t <= max_m; t += step_m) {
    Vec2 g;
    L.height(q + t * inward, g);
    if (!(g.dot(inward) > 0.0)) {  // past the crest: bisect the sign change of the slope
      double lo = t - step_m, hi = t;
      for (int it = 0; it < 30 && hi - lo > 1e-3; ++it) {
        const double mid = 0.5 * (lo + hi);
        L.height(q + mid * inward, g);
        (g.dot(inward) > 0.0 ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    }
  }
  return max_m;
}

/// One obstacle term from a region's nearest boundary point q (derivatives
/// d there), seen from p. Eq. 15 needs a radius inside: the boundary's
/// radius of curvature, but no more than the depth to the region's crest,
/// so that the field grows inside a long wall as it does inside a circle
/// (with the curvature alone a straight wall's field would stay at ω_p,
/// below the traction, all the way in).
Obstacle term_at(const LocalTerrain& L, const LocalTerrain::Derivs& d, const Vec2& p, const Vec2& q, bool inside,
                 double sigma_min_m, double sink_room_m) {
  const Vec2 away = d.g.squaredNorm() > 0.0 ? Vec2(-d.g.normalized()) : Vec2((p - q).normalized());
  const double dist = (q - p).norm();
  const double d_signed = inside ? -dist : dist;
  double radius = d.kappa > 1e-4 ? 1.0 / d.kappa : 1e4;
  if (inside) radius = std::min(radius, crest_depth_m(L, q, -away, sigma_min_m / 8.0, 4.0 * sigma_min_m));
  radius = std::max(radius, -d_signed);
  return {d.dominant, radius, radius + d_signed, away, d.g.norm(), sink_room_m};
}

}  // namespace

int ObstacleField::find_summed(const Vec2& p, double level, double reach, Obstacle* out, ObstacleTrack* track) const {
  LocalTerrain L{terrain_};  // idx is filled before it is read: not zeroed
  double sigma_min = std::numeric_limits<double>::infinity(), sigma_max = 0.0;
  const double log_level = std::log(level);
  auto scales = [&] {
    for (int j = 0; j < L.n; ++j) {
      const Peak& pk = terrain_.peaks[L.idx[j]];
      sigma_min = std::min({sigma_min, pk.xs_m, pk.ys_m});
      sigma_max = std::max({sigma_max, pk.xs_m, pk.ys_m});
    }
  };

  // Following: from each region's point of the step before, one Newton step
  // of the two conditions the nearest point meets (on this step's level, its
  // normal through p), with the derivatives kept from the step before.
  if (track && track->age > 0 && track->age < ObstacleTrack::kRefreshSteps) {
    L.n = track->n_local;
    for (int j = 0; j < L.n; ++j) L.idx[j] = track->local[j];
    scales();
    bool ok = L.n > 0 || track->n_regions == 0;
    int n_keep = 0;
    double dist[ObstacleTrack::kMaxRegions];
    for (int r = 0; ok && r < track->n_regions; ++r) {
      const Vec2 q = track->q_m[r];
      const LocalTerrain::Derivs& d = track->d[r];
      if (!(d.h > 0.0) || !(d.g.squaredNorm() > 1e-30)) {
        ok = false;
        break;
      }
      const Vec2 n_out_q = -d.g.normalized();
      const Vec2 tan(-n_out_q.y(), n_out_q.x());
      const Vec2 gl = d.g / d.h;  // ∇ ln h
      const Vec2 onto = gl * (-(std::log(d.h) - log_level) / gl.squaredNorm());
      const Vec2 along = tan * (tan.dot(p - q) / std::max(0.25, 1.0 + d.kappa * n_out_q.dot(p - q)));
      const Vec2 q1 = q + onto + along;
      // A long step means the nearest point jumped (a new lobe, a region
      // splitting or joining): search afresh.
      if (!((q1 - q).norm() < 0.25 * sigma_min)) {
        ok = false;
        break;
      }
      const LocalTerrain::Derivs d1 = L.derivs(q1);
      // p on the region's side of its boundary: inside, search afresh.
      if (!(d1.g.squaredNorm() > 1e-30) || d1.g.dot(p - q1) > 0.0) {
        ok = false;
        break;
      }
      const double dq = (q1 - p).norm();
      if (dq > reach + ObstacleTrack::kSkin_m) continue;
      track->q_m[n_keep] = q1;
      track->d[n_keep] = d1;
      track->group[n_keep] = track->group[r];
      dist[n_keep++] = dq;
    }
    // Each region's nearest followed point (two may be one region's, either
    // side of a waist: the nearer changes as p moves along).
    int n_out = 0;
    for (int a = 0; ok && a < n_keep; ++a) {
      bool nearest = dist[a] <= reach;
      for (int b = 0; b < n_keep && nearest; ++b)
        if (b != a && track->group[b] == track->group[a] && (dist[b] < dist[a] || (dist[b] == dist[a] && b < a)))
          nearest = false;
      if (nearest) out[n_out++] = term_at(L, track->d[a], p, track->q_m[a], false, sigma_min, level - foot_m_);
    }
    if (ok) {
      track->n_regions = n_keep;
      ++track->age;
      return n_out;
    }
    L.n = 0;
    sigma_min = std::numeric_limits<double>::infinity();
    sigma_max = 0.0;
  }
  if (track) track->age = 0;

  // Searching afresh, as far as the reach plus the track's skin.
  const double look = track ? reach + ObstacleTrack::kSkin_m : reach;
  double bound = 0.0;
  for (int k = 0; k < static_cast<int>(terrain_.peaks.size()) && L.n < kMaxPeaks; ++k) {
    const Peak& pk = terrain_.peaks[k];
    if (!(pk.height_m > 0.0)) continue;
    const double u = (p.x() - pk.x_m) * inv_xs_[k], v = (p.y() - pk.y_m) * inv_ys_[k];
    const double s_k = std::sqrt(u * u + v * v);
    // Kept for following too: while followed, p moves up to the skin and
    // the points followed lie up to the reach and skin from it.
    if (std::max(0.0, s_k - (look + (track ? ObstacleTrack::kSkin_m : 0.0)) * inv_sigma_min_[k]) >
        negligible_normalised_[k])
      continue;
    const double lo = std::max(0.0, s_k - look * inv_sigma_min_[k]);
    bound += pk.height_m * fm::exp(-lo * lo);
    L.idx[L.n++] = k;
  }
  if (!(bound > level)) {  // nothing above the level within reach (and skin: nothing to follow for a while)
    if (track) {
      track->age = 1;
      track->n_regions = 0;
      track->n_local = 0;
    }
    return 0;
  }
  scales();
  const double step_m = sigma_min / 3.0;  // a marched ray cannot step over a lobe narrower than this
  Vec2 g0;
  const bool inside0 = L.height(p, g0) > level;
  // Inside, the way out is looked for this far; deeper than that counts as this deep.
  const double depth_max_m = reach + 3.0 * sigma_max;

  // Ray directions: toward each peak whose top is above the level (that ray
  // ends inside, so it brackets a crossing) and uphill from outside; away
  // from each peak and downhill from inside.
  struct Ray {
    Vec2 d;
    double t_max;
    bool bracketed;
  };
  Ray rays[kMaxPeaks + 9];
  int n_rays = 0;
  auto add = [&](const Vec2& dir, double t_max, bool bracketed) {
    const double len = dir.norm();
    if (!(len > 1e-9)) return;
    const Vec2 d = dir / len;
    for (int r = 0; r < n_rays; ++r)
      if (rays[r].d.dot(d) > 0.99999 && rays[r].bracketed == bracketed) return;
    rays[n_rays++] = {d, t_max, bracketed};
  };
  for (int j = 0; j < L.n; ++j) {
    const Peak& pk = terrain_.peaks[L.idx[j]];
    const Vec2 c(pk.x_m, pk.y_m);
    if (!inside0) {
      const double dist = (c - p).norm();
      if (L.height(c) > level) add(c - p, dist, true);
    } else {
      add(p - c, depth_max_m, false);
    }
  }
  // Uphill from outside only where no ray is bracketed: a region the sum
  // makes without any peak's top above the level (next to a bracketed ray
  // it finds the same crossing, at the cost of a march).
  if (inside0 || n_rays == 0) add(inside0 ? Vec2(-g0) : g0, inside0 ? depth_max_m : look, false);
  // Inside, the way out may lie across a ridge line where neither kind of
  // ray looks (at a saddle ∇h vanishes): eight compass rays as well.
  if (inside0)
    for (int k = 0; k < 8; ++k) add(Vec2(std::cos(k * kPi / 4.0), std::sin(k * kPi / 4.0)), depth_max_m, false);

  // Each ray's crossing, slid to the nearest point of its stretch of the curve.
  struct Candidate {
    Vec2 q;
    double dist_m;
    int peak;
  };
  Candidate cand[kMaxPeaks + 9];
  int n_cand = 0;
  for (int r = 0; r < n_rays; ++r) {
    const double t = ray_crossing(L, p, rays[r].d, level, log_level, inside0, rays[r].t_max, step_m, rays[r].bracketed);
    if (t < 0.0) continue;
    const Vec2 q = slide(L, log_level, sigma_min, p, p + t * rays[r].d);
    const double dist = (q - p).norm();
    if (!inside0 && dist > look) continue;
    cand[n_cand++] = {q, dist, L.derivs(q).dominant};
  }
  if (n_cand == 0) {
    if (!inside0) {
      if (track) {  // nothing within the reach and skin: nothing to follow for a while either
        track->age = 1;
        track->n_regions = 0;
        track->n_local = L.n;
        for (int j = 0; j < L.n; ++j) track->local[j] = L.idx[j];
      }
      return 0;
    }
    // Deep inside, no way out found: as deep as looked, pushed downhill.
    const Vec2 away = g0.squaredNorm() > 0.0 ? Vec2(-g0.normalized()) : Vec2(1.0, 0.0);
    out[0] = {L.derivs(p).dominant, depth_max_m, 0.0, away, g0.norm(), level - foot_m_};
    return 1;
  }

  // Inside, the one region that matters is the one p is in, and its nearest
  // way out is the nearest candidate: a slide can end on another region's
  // boundary, which seen from inside is no way out.
  if (inside0) {
    int best = 0;
    for (int a = 1; a < n_cand; ++a)
      if (cand[a].dist_m < cand[best].dist_m) best = a;
    cand[0] = cand[best];
    n_cand = 1;
  }

  // One term per connected region. Two peaks whose tops are above the level
  // belong to one region when the segment between them stays above it (a
  // saddle above the level joins them); candidates are grouped by the peak
  // that dominates the ground at their boundary point.
  int group[kMaxPeaks + 9];
  for (int a = 0; a < n_cand; ++a) group[a] = a;
  auto above_between = [&](int ka, int kb) {
    const Peak& A = terrain_.peaks[ka];
    const Peak& B = terrain_.peaks[kb];
    const Vec2 ca(A.x_m, A.y_m), cb(B.x_m, B.y_m);
    for (int s = 0; s <= 16; ++s)
      if (!(L.height(ca + (cb - ca) * (s / 16.0)) > level)) return false;
    return true;
  };
  for (int a = 0; a < n_cand; ++a)
    for (int b = 0; b < a; ++b) {
      const bool same = (cand[a].q - cand[b].q).norm() < 1.0 || cand[a].peak == cand[b].peak ||
                        above_between(cand[a].peak, cand[b].peak);
      if (same) {
        group[a] = group[b];  // always a representative: b was placed before a
        break;
      }
    }
  int n_out = 0, n_regions = 0;
  for (int a = 0; a < n_cand; ++a) {
    if (group[a] != a) continue;
    int best = a;
    for (int b = a + 1; b < n_cand; ++b)
      if (group[b] == a && cand[b].dist_m < cand[best].dist_m) best = b;
    const Candidate& c = cand[best];
    if (inside0 || c.dist_m <= reach) out[n_out++] = term_at(L, L.derivs(c.q), p, c.q, inside0, sigma_min, level - foot_m_);
  }
  // Every distinct candidate is followed, with its region: the nearest of a
  // region may pass from one to another between fresh searches.
  if (!inside0 && track)
    for (int a = 0; a < n_cand && n_regions < ObstacleTrack::kMaxRegions; ++a) {
      bool dup = false;
      for (int b = 0; b < a && !dup; ++b) dup = (cand[a].q - cand[b].q).squaredNorm() < 1.0;
      if (dup) continue;
      track->q_m[n_regions] = cand[a].q;
      track->d[n_regions] = L.derivs(cand[a].q);
      track->group[n_regions++] = group[a];
    }
  if (track && !inside0) {
    track->age = 1;
    track->n_regions = n_regions;
    track->n_local = L.n;
    for (int j = 0; j < L.n; ++j) track->local[j] = L.idx[j];
  }
  return n_out;
}

}  // namespace pfmc
