// Point-mass parafoil (Eq. 1), the command pipeline of docs/model.md §2 steps 1–3,
// the rate limits of Eq. 7–8 and the bank angle of Eq. 4. g = 9.80665 m/s².
#include <gtest/gtest.h>

#include <cmath>

#include "core/vehicle.hpp"

namespace {

using pfmc::kGravity_mps2;
using pfmc::kPi;
using pfmc::Vec2;
using pfmc::Vec3;
using pfmc::VehicleCommand;
using pfmc::VehicleParams;
using pfmc::VehicleState;

// Defaults of scenario.hpp: V ∈ [9, 14], L/D 3 and 1.5, φ̇_max 0.35 rad/s, bank 0.70 rad,
// γ̇_max 0.10 rad/s, V̇_max 1.0 m/s².
VehicleParams defaults() { return VehicleParams{}; }

}  // namespace

// ---------------------------------------------------------------------- Eq. 1

TEST(Vehicle, KinematicsHandValue_Eq1) {
  VehicleState s;
  s.heading_rad = kPi / 6.0;  // 30°
  s.gamma_rad = -0.3;
  s.airspeed_mps = 12.0;
  // V cos γ = 12·0.955336489125606 = 11.464037869507273.
  // ẋ = 11.464037869507273·cos 30° + 2 = 9.928148024940132 + 2 = 11.928148024940132
  // ẏ = 11.464037869507273·sin 30° − 1 = 5.732018934753637 − 1 = 4.732018934753635
  // ż = 12·sin(−0.3) + 0.5 = −3.546242479936074 + 0.5 = −3.0462424799360743
  const Vec3 v = pfmc::kinematics_mps(s, Vec3(2.0, -1.0, 0.5));
  EXPECT_NEAR(v.x(), 11.928148024940132, 1e-12);
  EXPECT_NEAR(v.y(), 4.732018934753635, 1e-12);
  EXPECT_NEAR(v.z(), -3.0462424799360743, 1e-12);
}

TEST(Vehicle, KinematicsDueNorthNoWind_Eq1) {
  VehicleState s;
  s.heading_rad = kPi / 2.0;  // heading from +x toward +y: north
  s.gamma_rad = -std::atan(1.0 / 3.0);
  s.airspeed_mps = std::sqrt(10.0);
  // tan γ = −1/3 → cos γ = 3/√10, sin γ = −1/√10: V_h = 3, V_z = −1 (glide ratio 3).
  const Vec3 v = pfmc::kinematics_mps(s, Vec3::Zero());
  EXPECT_NEAR(v.x(), 0.0, 1e-12);
  EXPECT_NEAR(v.y(), 3.0, 1e-12);
  EXPECT_NEAR(v.z(), -1.0, 1e-12);
}

// ------------------------------------------------ command pipeline (docs/model.md §2 steps 1–3)

TEST(Vehicle, CommandFromAccelHandValue_Eq3) {
  const VehicleParams vp = defaults();
  // v⁺ = (10, 2) + (1, −3)·0.5 = (10.5, 0.5); a⁺ = v⁺ − (−1.5, 2.5) = (12, −2).
  // heading = atan2(−2, 12) = −0.16514867741462683.
  // γ_cmd = −0.4 ∈ [γ_steep = −0.5880026035475675, γ_shallow = −0.3217505543966422] → −0.4.
  // |a⁺_xy| = sqrt(148) = 12.165525060596439; a⁺_z = |a⁺_xy| tan γ; |a⁺| = |a⁺_xy|/cos γ
  // = 12.165525060596439/0.9210609940028851 = 13.208164431896822 ∈ [9, 14].
  const VehicleCommand c =
      pfmc::command_from_accel(vp, Vec2(10.0, 2.0), Vec2(1.0, -3.0), 0.5, Vec2(-1.5, 2.5), -0.4, 0.0);
  EXPECT_NEAR(c.heading_rad, -0.16514867741462683, 1e-12);
  EXPECT_NEAR(c.gamma_rad, -0.4, 1e-12);
  EXPECT_NEAR(c.airspeed_mps, 13.208164431896822, 1e-9);
}

TEST(Vehicle, CommandFromAccelClampsGamma_Eq3) {
  const VehicleParams vp = defaults();
  // γ_shallow = −atan(1/3) = −0.3217505543966422, γ_steep = −atan(1/1.5) = −0.5880026035475675.
  EXPECT_NEAR(vp.gamma_shallow_rad(), -0.3217505543966422, 1e-12);
  EXPECT_NEAR(vp.gamma_steep_rad(), -0.5880026035475675, 1e-12);
  // A climb or a too-shallow command is clamped to γ_shallow (a parafoil cannot climb); the airspeed
  // is then |a⁺_xy|/cos γ_shallow = sqrt(148)·sqrt(10)/3 = 12.823589374447563.
  const VehicleCommand a =
      pfmc::command_from_accel(vp, Vec2(10.0, 2.0), Vec2(1.0, -3.0), 0.5, Vec2(-1.5, 2.5), 0.2, 0.0);
  EXPECT_NEAR(a.gamma_rad, -0.3217505543966422, 1e-12);
  EXPECT_NEAR(a.airspeed_mps, 12.823589374447563, 1e-9);
  const VehicleCommand b =
      pfmc::command_from_accel(vp, Vec2(10.0, 2.0), Vec2(1.0, -3.0), 0.5, Vec2(-1.5, 2.5), -0.1, 0.0);
  EXPECT_NEAR(b.gamma_rad, -0.3217505543966422, 1e-12);
  // Too steep a command (−1 rad) is clamped to γ_steep.
  const VehicleCommand c =
      pfmc::command_from_accel(vp, Vec2(10.0, 2.0), Vec2(1.0, -3.0), 0.5, Vec2(-1.5, 2.5), -1.0, 0.0);
  EXPECT_NEAR(c.gamma_rad, -0.5880026035475675, 1e-12);
}

TEST(Vehicle, CommandFromAccelClampsAirspeed_Eq3) {
  const VehicleParams vp = defaults();
  // a⁺ = (3, 0) − 0 → |a⁺| = 3/cos(0.4) = 3.257 < V_min = 9 → 9; heading 0.
  const VehicleCommand lo =
      pfmc::command_from_accel(vp, Vec2(3.0, 0.0), Vec2::Zero(), 0.1, Vec2::Zero(), -0.4, 1.0);
  EXPECT_NEAR(lo.airspeed_mps, 9.0, 1e-12);
  EXPECT_NEAR(lo.heading_rad, 0.0, 1e-12);
  // Headwind: v⁺ = (8, 0) east, ŵ = (−12, 0) (air moving west) → a⁺ = (20, 0):
  // 20/cos 0.4 = 21.71 > V_max = 14 → 14.
  const VehicleCommand hi =
      pfmc::command_from_accel(vp, Vec2(8.0, 0.0), Vec2::Zero(), 0.1, Vec2(-12.0, 0.0), -0.4, 0.0);
  EXPECT_NEAR(hi.airspeed_mps, 14.0, 1e-12);
  // Wind correction: ground velocity north (0, 10), wind toward east (4, 0) → a⁺ = (−4, 10),
  // heading atan2(10, −4) = 1.9513027039072615 (crab into the wind, left of north).
  const VehicleCommand crab =
      pfmc::command_from_accel(vp, Vec2(0.0, 10.0), Vec2::Zero(), 0.1, Vec2(4.0, 0.0), -0.4, 0.0);
  EXPECT_NEAR(crab.heading_rad, 1.9513027039072615, 1e-12);
}

TEST(Vehicle, LimitsAndSlopeOverloadAgree_Eq3_Eq7) {
  const VehicleParams vp = defaults();
  const pfmc::VehicleLimits lim(vp);
  // tan γ_shallow = −1/3, tan γ_steep = −1/1.5 = −0.6666666666666666; g tan(0.7) = 9.80665·0.8422883804630794
  // = 8.260027346268258 m/s².
  EXPECT_NEAR(lim.tan_gamma_shallow, -1.0 / 3.0, 1e-15);
  EXPECT_NEAR(lim.tan_gamma_steep, -0.6666666666666666, 1e-15);
  EXPECT_NEAR(lim.max_turn_accel_mps2, 8.260027346268258, 1e-12);
  // Slope command tan γ = −0.5 (γ = −0.4636476090008061): a⁺ = (12, −2) as in CommandFromAccelHandValue;
  // airspeed |a⁺_xy|·sqrt(1 + 0.25) = 12.165525060596439·1.118033988749895 = 13.601470508735444.
  const VehicleCommand c =
      pfmc::command_from_accel(lim, Vec2(10.0, 2.0), Vec2(1.0, -3.0), 0.5, Vec2(-1.5, 2.5), -0.5, 0.0);
  EXPECT_NEAR(c.heading_rad, -0.16514867741462683, 1e-12);
  EXPECT_NEAR(c.gamma_rad, -0.4636476090008061, 1e-12);
  EXPECT_NEAR(c.airspeed_mps, 13.601470508735444, 1e-9);
  // Slope −2 (steeper than −1/1.5) is clamped to γ_steep = −0.5880026035475675.
  const VehicleCommand d =
      pfmc::command_from_accel(lim, Vec2(10.0, 2.0), Vec2(1.0, -3.0), 0.5, Vec2(-1.5, 2.5), -2.0, 0.0);
  EXPECT_NEAR(d.gamma_rad, -0.5880026035475675, 1e-12);
}

// ------------------------------------------------------------------ Eq. 7–8

TEST(Vehicle, TurnRateLimitIsMinOfRateAndBank_Eq7) {
  VehicleParams vp = defaults();
  // Coordinated turn on a descending path: χ̇ = g tan μ / V (γ drops out).
  // g tan(0.70)/12 = 9.80665·0.8422883804630794/12 = 0.6883280 > 0.35 → φ̇_max = 0.35 binds.
  EXPECT_NEAR(pfmc::turn_rate_limit_rad_s(vp, 12.0), 0.35, 1e-12);
  // Bank 0.2: 9.80665·0.2027100355086725/12 = 0.16565886414342693 < 0.35.
  vp.max_bank_rad = 0.2;
  EXPECT_NEAR(pfmc::turn_rate_limit_rad_s(vp, 12.0), 0.16565886414342693, 1e-12);
  // Faster flight turns slower at the same bank: at 14 m/s, 9.80665·0.2027100355086725/14 = 0.14199331212293736.
  EXPECT_NEAR(pfmc::turn_rate_limit_rad_s(vp, 14.0), 0.14199331212293736, 1e-12);
}

TEST(Vehicle, HugeCommandsMoveAtMostRateLimitPerStep_Eq7_Eq8) {
  const VehicleParams vp = defaults();
  const double dt = 0.1;
  VehicleState s;
  s.heading_rad = 0.0;
  s.gamma_rad = -0.32;
  s.airspeed_mps = 12.0;
  VehicleCommand cmd;
  cmd.heading_rad = 3.0;    // 3 rad away: 86 steps at φ̇_max Δt = 0.035
  cmd.gamma_rad = -1.5;     // 1.18 rad away: 118 steps at γ̇_max Δt = 0.01
  cmd.airspeed_mps = 100.0; // 88 m/s away: always saturated at V̇_max Δt = 0.1
  // Per-step limits: |Δφ| ≤ min(φ̇_max, g tan(bank)/V)·Δt ≤ 0.35·0.1 = 0.035 (the bank term is
  // evaluated per step with turn_rate_limit_rad_s), |Δγ| ≤ γ̇_max Δt = 0.01, |ΔV| ≤ V̇_max Δt = 0.1.
  for (int k = 0; k < 300; ++k) {
    const VehicleState before = s;
    const double lim = pfmc::turn_rate_limit_rad_s(vp, before.airspeed_mps);
    EXPECT_LE(lim, 0.35 + 1e-15);
    pfmc::actuate(vp, cmd, dt, s);
    const double dphi = pfmc::wrap_angle_rad(s.heading_rad - before.heading_rad);
    EXPECT_LE(std::abs(dphi), lim * dt + 1e-12) << "step " << k;
    EXPECT_LE(std::abs(dphi), 0.035 + 1e-12) << "step " << k;
    EXPECT_LE(std::abs(s.gamma_rad - before.gamma_rad), 0.01 + 1e-12) << "step " << k;
    EXPECT_NEAR(s.airspeed_mps - before.airspeed_mps, 0.1, 1e-12) << "step " << k;  // always saturated
    if (k == 0) {
      // First step: the lagged rate command 0 + (3.0/0.1 − 0)·0.1 = 3 rad/s is capped at 0.35 → Δφ = 0.035;
      // Δγ = −0.01 and ΔV = +0.1 exactly.
      EXPECT_NEAR(dphi, 0.035, 1e-12);
      EXPECT_NEAR(s.gamma_rad, -0.33, 1e-12);
      EXPECT_NEAR(s.airspeed_mps, 12.1, 1e-12);
    }
  }
  // After 300 steps: heading and γ have reached their commands (the rate limit lets go once the
  // lagged step (cmd − x)·Δt/τ is below it, after ≈ 76 and 108 steps, and the remainder decays as 0.9ⁿ);
  // the airspeed, 88 m/s away, moved 0.1 every step: 12 + 300·0.1 = 42.
  EXPECT_NEAR(s.heading_rad, 3.0, 1e-6);
  EXPECT_NEAR(s.gamma_rad, -1.5, 1e-6);
  EXPECT_NEAR(s.airspeed_mps, 42.0, 1e-9);
}

TEST(Vehicle, SmallCommandsFollowFirstOrderLag_Eq7_Eq8) {
  // Within the limits each channel moves by (cmd − x)·Δt/τ, τ = response_time_s = 1 s, Δt = 0.1 s:
  //   heading 0 → 0.02: 0.002 (< 0.035), γ −0.32 → −0.34: −0.002 (< 0.01), V 12 → 12.5: 0.05 (< 0.1).
  const VehicleParams vp = defaults();
  VehicleState s;
  s.heading_rad = 0.0;
  s.gamma_rad = -0.32;
  s.airspeed_mps = 12.0;
  pfmc::actuate(vp, VehicleCommand{0.02, -0.34, 12.5}, 0.1, s);
  EXPECT_NEAR(s.heading_rad, 0.002, 1e-12);
  EXPECT_NEAR(s.gamma_rad, -0.322, 1e-12);
  EXPECT_NEAR(s.airspeed_mps, 12.05, 1e-12);
  EXPECT_NEAR(s.turn_rate_rad_s, 0.02, 1e-12);  // Δφ/Δt
}

TEST(Vehicle, HeadingTakesShortWayAcrossPi_Eq7) {
  const VehicleParams vp = defaults();
  VehicleState s;
  s.heading_rad = 3.0;
  s.gamma_rad = -0.32;
  s.airspeed_mps = 12.0;
  VehicleCommand cmd{-3.0, -0.32, 12.0};
  // −3.0 − 3.0 = −6.0 wraps to +0.28318530717958623: turn left through π (not right by 6 rad).
  // Rate command 0.28318530717958623/0.1 = 2.8318530717958623 rad/s, lagged: 0 + 2.83185·(0.1/1.0)
  // = 0.28318530717958623 rad/s < 0.35 (not capped) → Δφ = 0.028318530717958623, φ = 3.0283185307179586.
  pfmc::actuate(vp, cmd, 0.1, s);
  EXPECT_NEAR(s.heading_rad, 3.0283185307179586, 1e-12);
  EXPECT_NEAR(s.turn_rate_rad_s, 0.28318530717958623, 1e-12);
  for (int k = 0; k < 200; ++k) pfmc::actuate(vp, cmd, 0.1, s);
  EXPECT_NEAR(pfmc::wrap_angle_rad(s.heading_rad - (-3.0)), 0.0, 1e-3);
}

TEST(Vehicle, BankLimitedTurnRatePerStep_Eq7) {
  VehicleParams vp = defaults();
  vp.max_bank_rad = 0.2;
  VehicleState s;
  s.heading_rad = 0.0;
  s.gamma_rad = 0.0;
  s.airspeed_mps = 12.0;
  VehicleCommand cmd{-2.0, 0.0, 12.0};
  // Limit g tan 0.2/12 = 0.16565886414342693 rad/s → Δφ = −0.016565886414342693 per step.
  for (int k = 0; k < 20; ++k) {
    const double before = s.heading_rad;
    pfmc::actuate(vp, cmd, 0.1, s);
    EXPECT_NEAR(s.heading_rad - before, -0.016565886414342693, 1e-12) << "step " << k;
  }
}

// ---------------------------------------------------------------------- Eq. 4

TEST(Vehicle, BankFromLateralAccel_Eq4) {
  // Course 0 (east), u = (0, g): lateral g → tan μ = 1 → μ = π/4.
  EXPECT_NEAR(pfmc::bank_from_accel_rad(Vec2(0.0, kGravity_mps2), 0.0), kPi / 4.0, 1e-12);
  // Course π/2 (north), u = (g, 0): −g·sin(π/2) + 0 = −g → μ = −π/4 (a right turn).
  EXPECT_NEAR(pfmc::bank_from_accel_rad(Vec2(kGravity_mps2, 0.0), kPi / 2.0), -kPi / 4.0, 1e-12);
  // Course 0.5, u = (1, 2): −sin 0.5 + 2 cos 0.5 = −0.479425538604203 + 1.7551651237807455 = 1.2757395851765425;
  // μ = atan(1.2757395851765425/9.80665) = 0.12936275391151514.
  EXPECT_NEAR(pfmc::bank_from_accel_rad(Vec2(1.0, 2.0), 0.5), 0.12936275391151514, 1e-12);
  // Acceleration along the course needs no bank.
  EXPECT_NEAR(pfmc::bank_from_accel_rad(Vec2(3.0 * std::cos(0.5), 3.0 * std::sin(0.5)), 0.5), 0.0, 1e-12);
}

TEST(Vehicle, BankFromTurnRate_Eq4) {
  // tan μ = V φ̇/g = 12·0.35/9.80665 = 0.4282808094507299 → μ = 0.40464623740209643.
  EXPECT_NEAR(pfmc::bank_from_turn_rate_rad(0.35, 12.0), 0.40464623740209643, 1e-12);
  // At the bank-limited turn rate the bank is exactly the limit: φ̇ = g tan(0.2)/12 → μ = 0.2.
  VehicleParams vp = defaults();
  vp.max_bank_rad = 0.2;
  EXPECT_NEAR(pfmc::bank_from_turn_rate_rad(pfmc::turn_rate_limit_rad_s(vp, 12.0), 12.0), 0.2, 1e-12);
}

TEST(Vehicle, WrapAngle_Eq7) {
  // Range (−π, π].
  EXPECT_NEAR(pfmc::wrap_angle_rad(0.1), 0.1, 1e-15);
  EXPECT_NEAR(pfmc::wrap_angle_rad(kPi), kPi, 1e-15);
  EXPECT_NEAR(pfmc::wrap_angle_rad(-kPi), kPi, 1e-15);        // −π is outside (−π, π]: maps to π
  EXPECT_NEAR(pfmc::wrap_angle_rad(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(pfmc::wrap_angle_rad(2.0 * kPi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(pfmc::wrap_angle_rad(-3.5), 2.7831853071795862, 1e-12);  // −3.5 + 2π
  EXPECT_NEAR(pfmc::wrap_angle_rad(7.0), 0.7168146928204138, 1e-12);   // 7 − 2π
  EXPECT_NEAR(pfmc::wrap_angle_rad(-7.0), -0.7168146928204138, 1e-12); // −7 + 2π
}

TEST(Vehicle, AirVelocityGivesItsHorizontalMagnitude_Eq1) {
  VehicleState s;
  s.heading_rad = 2.5;
  s.gamma_rad = -0.3;
  s.airspeed_mps = 12.0;
  double vh = 0.0;
  const Vec3 va = pfmc::air_velocity_mps(s, vh);
  EXPECT_NEAR(vh, 12.0 * std::cos(-0.3), 1e-14);  // 11.463612065…
  EXPECT_NEAR(vh, std::hypot(va.x(), va.y()), 1e-13);
  const Vec3 plain = pfmc::air_velocity_mps(s);
  EXPECT_EQ(va, plain);
}

TEST(Vehicle, StepAtLeastTheResponseTimeReachesTheCommand_Eq7_Eq8) {
  // Δt = 1.5 s ≥ τ = 1 s: the lag is 1, so a command inside the limits is
  // reached in one step and φ̇ = Δφ/Δt. Heading 0 → 0.3 needs 0.2 rad/s (< 0.35).
  const VehicleParams vp = defaults();
  VehicleState s;
  s.heading_rad = 0.0;
  s.gamma_rad = -0.32;
  s.airspeed_mps = 12.0;
  pfmc::actuate(vp, VehicleCommand{0.3, -0.32, 12.0}, 1.5, s);
  EXPECT_NEAR(s.heading_rad, 0.3, 1e-15);
  EXPECT_NEAR(s.turn_rate_rad_s, 0.2, 1e-15);
  // A command beyond the limit: 0.3 → −1.0 needs 0.8667 rad/s, capped at 0.35 → Δφ = −0.525.
  pfmc::actuate(vp, VehicleCommand{-1.0, -0.32, 12.0}, 1.5, s);
  EXPECT_NEAR(s.heading_rad, 0.3 - 0.525, 1e-12);
  EXPECT_NEAR(s.turn_rate_rad_s, -0.35, 1e-12);
}
