#include "core/svv.hpp"

#include <cmath>

namespace pfmc {

Vec2 traction_mps(const SvvParams& svv, const Vec2& p_m, const Vec2& aim_m) {
  const Vec2 to_aim = aim_m - p_m;
  const double d = to_aim.norm();
  if (d < 1e-9) return Vec2::Zero();
  return to_aim * (svv.omega_mps / d);
}

double avoidance_strength_mps(const SvvParams& svv, double distance_m, double radius_m) {
  const double omega_p = svv.beta * svv.omega_mps;
  if (distance_m > radius_m + svv.buffer_m) return 0.0;
  if (distance_m >= radius_m) {
    const double l = svv.buffer_m / std::sqrt(svv.beta / svv.alpha);
    const double q = (distance_m - radius_m) / l;
    return omega_p / (1.0 + q * q);
  }
  const double d = std::max(distance_m, svv.min_distance_m);
  const double ratio = radius_m / d;
  return omega_p * ratio * ratio;
}

Vec2 avoidance_mps(const SvvParams& svv, const Obstacle& ob) {
  return avoidance_strength_mps(svv, ob.distance_m, ob.radius_m) * ob.away;
}

Vec2 guidance_on_side_mps(const SvvParams& svv, const Vec2& v_p, int side) {
  return side > 0 ? Vec2(svv.epsilon * Vec2(v_p.y(), -v_p.x())) : Vec2(svv.epsilon * Vec2(-v_p.y(), v_p.x()));
}

Vec2 guidance_mps(const SvvParams& svv, const Vec2& r_t, const Vec2& v_p) {
  const double n = v_p.norm();
  if (n == 0.0) return Vec2::Zero();
  const Vec2 r_p = v_p / n;
  const double c = r_t.x() * r_p.y() - r_p.x() * r_t.y();
  return guidance_on_side_mps(svv, v_p, c > 0.0 ? 1 : -1);
}


SvvField svv_field(const SvvParams& svv, const Vec2& v_t, const Obstacle* obs, int n_obs,
                   unsigned char* peak_active, EscapeMemory* memory) {
  SvvField f;
  f.v_t = v_t;
  if (n_obs == 0) return f;  // the usual case: no direction needed
  const double vt_norm = v_t.norm();
  const Vec2 r_t = vt_norm > 0.0 ? Vec2(v_t / vt_norm) : Vec2::Zero();
  EscapeMemory kept = memory ? *memory : EscapeMemory{};
  bool used[EscapeMemory::kSlots] = {};
  for (int k = 0; k < n_obs; ++k) {
    const Vec2 vp = avoidance_mps(svv, obs[k]);
    if (vp.x() == 0.0 && vp.y() == 0.0) continue;
    if (peak_active) peak_active[obs[k].peak] = 1;
    f.v_p += vp;
    if (svv.mode != GuidanceMode::svv) continue;
    if (memory == nullptr || svv.escape_side != EscapeSide::kept) {
      f.v_g += guidance_mps(svv, r_t, vp);
      continue;
    }
    // Eq. 17 with memory: the side of c's sign when the obstacle starts to act, kept while it acts.
    const Vec2 r_p = vp / vp.norm();
    const double c = r_t.x() * r_p.y() - r_p.x() * r_t.y();
    int slot = -1;
    double best = 0.5;  // cos 60°
    for (int j = 0; j < kept.n; ++j)
      if (!used[j] && kept.normal[j].dot(obs[k].away) > best) best = kept.normal[j].dot(obs[k].away), slot = j;
    signed char side = slot >= 0 ? kept.side[slot] : 0;
    Vec2 r_t0 = slot >= 0 ? kept.r_t[slot] : r_t;
    if (side == 0 || r_t.dot(r_t0) < EscapeMemory::kRetakeCos) {
      side = c > 0.0 ? 1 : -1;
      r_t0 = r_t;
    }
    if (slot < 0 && kept.n < EscapeMemory::kSlots) slot = kept.n++;
    if (slot >= 0) {
      used[slot] = true;
      kept.normal[slot] = obs[k].away;
      kept.r_t[slot] = r_t0;
      kept.side[slot] = side;
    }
    f.v_g += guidance_on_side_mps(svv, vp, side);
  }
  if (memory) {  // what acted this step, in order
    memory->n = 0;
    for (int j = 0; j < kept.n; ++j)
      if (used[j]) {
        memory->normal[memory->n] = kept.normal[j];
        memory->r_t[memory->n] = kept.r_t[j];
        memory->side[memory->n++] = kept.side[j];
      }
  }
  return f;
}

}  // namespace pfmc
