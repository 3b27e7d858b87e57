// Spatial-velocity-vector guidance (Eq. 10–17, 21). All fields are horizontal.
#pragma once

#include "core/scenario.hpp"
#include "core/terrain.hpp"

namespace pfmc {

/// Traction field, Eq. 10–11: V_T = ω·r_t, r_t the unit vector from p toward
/// the aim (the paper's Eq. 11 has the sign reversed). Zero at the aim itself.
Vec2 traction_mps(const SvvParams& svv, const Vec2& p_m, const Vec2& aim_m);

/// Avoidance strength of one obstacle, Eq. 12, 14–15 [m/s]: ω_p (r/d)² inside,
/// ω_p / (1 + ((d - r)/L)²) in the buffer, 0 beyond r + ΔR; ω_p = βω,
/// L = ΔR / sqrt(β/α).
double avoidance_strength_mps(const SvvParams& svv, double distance_m, double radius_m);

/// Avoidance field of one obstacle, Eq. 13: strength × r_p (away from the centre).
Vec2 avoidance_mps(const SvvParams& svv, const Obstacle& ob);

/// Guidance field of one obstacle, Eq. 16–17: V_P turned by 90°, to the side
/// the sign of c = r_t × r_p gives; c ≤ 0 (the stagnation point included)
/// takes ε(−V_Py, V_Px).
Vec2 guidance_mps(const SvvParams& svv, const Vec2& r_t, const Vec2& v_p);

/// Eq. 17's rotation to the side `side` (+1: ε(V_Py, −V_Px), −1: ε(−V_Py, V_Px)).
Vec2 guidance_on_side_mps(const SvvParams& svv, const Vec2& v_p, int side);

/// The escape sides one parafoil keeps (SvvParams::escape_side `kept`): an
/// obstacle is recognised from step to step by its outward normal (within
/// 60° of the one remembered), not by a peak index, which changes when the
/// nearest point of one region moves from one peak's slope to the next.
struct EscapeMemory {
  static constexpr int kSlots = 4;
  /// The side is taken afresh once the traction direction has turned more
  /// than 45° from the one it was taken for (a loiter circle, a final turn:
  /// the way round that was shorter is no longer).
  static constexpr double kRetakeCos = 0.70710678118654752;
  int n = 0;
  Vec2 normal[kSlots];
  Vec2 r_t[kSlots];       ///< traction direction when the side was taken
  signed char side[kSlots] = {};
};

/// The three fields at one position and their sum (Eq. 21).
struct SvvField {
  Vec2 v_t = Vec2::Zero();
  Vec2 v_p = Vec2::Zero();
  Vec2 v_g = Vec2::Zero();
  Vec2 total() const { return v_t + v_p + v_g; }
};

/// The SVV resultant at p for a given traction direction field value `v_t`
/// (traction toward the aim, or the leader's loiter/approach field), over the
/// obstacles in `obs`. In APF mode V_G is zero. `peak_active`, when non-null,
/// gets 1 for each peak whose V_P is non-zero here. `memory`, when non-null,
/// keeps the escape sides for svv.escape_side `kept`: read and updated (an
/// obstacle that no longer acts is forgotten).
SvvField svv_field(const SvvParams& svv, const Vec2& v_t, const Obstacle* obs, int n_obs,
                   unsigned char* peak_active = nullptr, EscapeMemory* memory = nullptr);

}  // namespace pfmc
