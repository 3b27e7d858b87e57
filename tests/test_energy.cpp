// Energy management (docs/model.md §8): the final turn point, the loiter vector
// field and the glide-slope command. docs/model.md §8 has no paper equation numbers;
// the tests carry the section, "Sec7".
#include <gtest/gtest.h>

#include <cmath>

#include "core/energy.hpp"
#include "core/vehicle.hpp"

namespace {

using pfmc::EnergyParams;
using pfmc::Vec2;
using pfmc::VehicleParams;

EnergyParams energy() {
  EnergyParams e;
  e.planning_glide_ratio = 2.2;
  e.final_gate_height_m = 100.0;
  e.loiter_upwind_m = 350.0;
  e.calm_wind_mps = 0.5;
  e.final_heading_rad = pfmc::kPi / 2.0;  // north on final when calm
  return e;
}

}  // namespace

TEST(Energy, FinalTurnPointIntoTheWind_Sec7) {
  const EnergyParams e = energy();
  VehicleParams leader;
  leader.trim_airspeed_mps = 12.0;
  const Vec2 aim(100.0, -50.0);
  // Wind (−2.4, 1.8), W = 3 m/s, blowing toward (−0.8, 0.6): into the wind f̂ = (0.8, −0.6).
  // Planning glide ratio 2.2: tan γ = 1/2.2, cos γ = 2.2/sqrt(5.84), sin γ = 1/sqrt(5.84), sqrt(5.84) = 2.41660919;
  // V_h = 12·0.91036648 = 10.924397729551258, V_z = 12·0.41380294 = 4.965635331614208.
  // Final length (V_h − W)·h_FA/V_z = 2.2·100 − 3·100/V_z = 220 − 25·sqrt(5.84) = 220 − 60.41522987
  // = 159.58477013202713.
  // FTP = aim − f̂·159.58477 = (100 − 127.66781611, −50 + 95.75086208) = (−27.66781610562171, 45.750862079216276):
  // downwind of the aim, so that the final leg flies into the wind.
  const pfmc::EnergyPlan p = pfmc::plan_energy(e, leader, aim, Vec2(-2.4, 1.8));
  EXPECT_NEAR(p.final_dir.x(), 0.8, 1e-12);
  EXPECT_NEAR(p.final_dir.y(), -0.6, 1e-12);
  EXPECT_NEAR(p.final_length_m, 159.58477013202713, 1e-9);
  EXPECT_NEAR(p.ftp_m.x(), -27.66781610562171, 1e-9);
  EXPECT_NEAR(p.ftp_m.y(), 45.750862079216276, 1e-9);
  EXPECT_NEAR(p.aim_m.x(), 100.0, 1e-12);
  EXPECT_NEAR(p.aim_m.y(), -50.0, 1e-12);
  // Loiter centre 350 m upwind of the aim: aim + f̂·350 = (100 + 280, −50 − 210) = (380, −260).
  EXPECT_NEAR(p.loiter_centre_m.x(), 380.0, 1e-9);
  EXPECT_NEAR(p.loiter_centre_m.y(), -260.0, 1e-9);
  // Flying the final leg from the FTP at the planned ground speed V_h − W for h_FA/V_z seconds ends at the aim:
  // (10.9243977 − 3)·(100/4.9656353) = 7.9243977·20.1384056 = 159.58477 (the same length, as it must).
}

TEST(Energy, CalmWindUsesFinalHeading_Sec7) {
  const EnergyParams e = energy();
  VehicleParams leader;
  leader.trim_airspeed_mps = 12.0;
  const Vec2 aim(100.0, -50.0);
  // |w| = sqrt(0.3² + 0.2²) = 0.3606 < 0.5: calm → f̂ = (cos 90°, sin 90°) = (0, 1) and W = 0:
  // final length = V_h/V_z·h_FA = 2.2·100 = 220 (independent of the airspeed).
  const pfmc::EnergyPlan p = pfmc::plan_energy(e, leader, aim, Vec2(0.3, 0.2));
  EXPECT_NEAR(p.final_dir.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.final_dir.y(), 1.0, 1e-12);
  EXPECT_NEAR(p.final_length_m, 220.0, 1e-9);
  // FTP = aim − (0, 220) = (100, −270); loiter centre aim + (0, 350) = (100, 300).
  EXPECT_NEAR(p.ftp_m.x(), 100.0, 1e-9);
  EXPECT_NEAR(p.ftp_m.y(), -270.0, 1e-9);
  EXPECT_NEAR(p.loiter_centre_m.x(), 100.0, 1e-9);
  EXPECT_NEAR(p.loiter_centre_m.y(), 300.0, 1e-9);
}

TEST(Energy, LoiterDirectionTangentOnCircle_Sec7) {
  const Vec2 c(100.0, 200.0);
  const double r = 150.0;
  // On the circle (d = R) the field is 2dR t̂: the tangent, perpendicular to the radius.
  // At c + (150, 0): r̂ = (1, 0), CCW t̂ = (−r̂_y, r̂_x) = (0, 1); CW t̂ = (0, −1).
  const Vec2 a = pfmc::loiter_direction(c + Vec2(150.0, 0.0), c, r, true);
  EXPECT_NEAR(a.x(), 0.0, 1e-12);
  EXPECT_NEAR(a.y(), 1.0, 1e-12);
  const Vec2 b = pfmc::loiter_direction(c + Vec2(150.0, 0.0), c, r, false);
  EXPECT_NEAR(b.x(), 0.0, 1e-12);
  EXPECT_NEAR(b.y(), -1.0, 1e-12);
  // At c + (0, 150): r̂ = (0, 1), CCW t̂ = (−1, 0).
  const Vec2 n = pfmc::loiter_direction(c + Vec2(0.0, 150.0), c, r, true);
  EXPECT_NEAR(n.x(), -1.0, 1e-12);
  EXPECT_NEAR(n.y(), 0.0, 1e-12);
  // At a diagonal point on the circle: perpendicular to the radius, unit length.
  const Vec2 rel = Vec2(90.0, -120.0);  // |rel| = 150
  const Vec2 d = pfmc::loiter_direction(c + rel, c, r, true);
  EXPECT_NEAR(d.dot(rel), 0.0, 1e-9);
  EXPECT_NEAR(d.norm(), 1.0, 1e-12);
  // CCW: the z component of r̂ × t̂ is +1.
  EXPECT_NEAR((rel.x() * d.y() - rel.y() * d.x()) / 150.0, 1.0, 1e-12);
}

TEST(Energy, LoiterDirectionInwardFarAwayOutwardInside_Sec7) {
  const Vec2 c(100.0, 200.0);
  const double r = 150.0;
  // d = 10000 east of the centre: v ∝ −(10⁸ − 22500)(1, 0) + 2·10⁴·150·(0, 1) = (−99977500, 3·10⁶)
  // → (−0.9995501012272239, 0.029993251518408356): almost straight in.
  const Vec2 f = pfmc::loiter_direction(c + Vec2(10000.0, 0.0), c, r, true);
  EXPECT_NEAR(f.x(), -0.9995501012272239, 1e-12);
  EXPECT_NEAR(f.y(), 0.029993251518408356, 1e-12);
  // d = R(1 + √2): d² − R² = 2R²(1 + √2) = 2dR → v ∝ −r̂ + t̂ → at c + (d, 0): (−1, 1)/√2.
  const double d1 = r * (1.0 + std::sqrt(2.0));
  const Vec2 g = pfmc::loiter_direction(c + Vec2(d1, 0.0), c, r, true);
  EXPECT_NEAR(g.x(), -std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(g.y(), std::sqrt(0.5), 1e-12);
  // d = R(√2 − 1) (inside): d² − R² = −2R²(√2 − 1) = −2dR → v ∝ r̂ + t̂ → (1, 1)/√2: spirals outward.
  const double d2 = r * (std::sqrt(2.0) - 1.0);
  const Vec2 h = pfmc::loiter_direction(c + Vec2(d2, 0.0), c, r, true);
  EXPECT_NEAR(h.x(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(h.y(), std::sqrt(0.5), 1e-12);
}

TEST(Energy, GlideSlopeCommandHandValue_Sec7) {
  // tan γ = −(h/s)(V_g/V_a,h) = −(300/1000)·(8/11) = −0.21818182 → γ = −0.21481540040165858.
  EXPECT_NEAR(pfmc::glide_slope_command_rad(300.0, 1000.0, 8.0, 11.0), -0.21481540040165858, 1e-12);
  // Still air (V_g = V_a,h): the geometric slope, −atan(0.3) = −0.2914567944778671.
  EXPECT_NEAR(pfmc::glide_slope_command_rad(300.0, 1000.0, 11.0, 11.0), -0.2914567944778671, 1e-12);
  // Tailwind V_g = 14: −atan(0.3·14/11) = −0.36473481426441334.
  EXPECT_NEAR(pfmc::glide_slope_command_rad(300.0, 1000.0, 14.0, 11.0), -0.36473481426441334, 1e-12);
  // As a slope: −(300/1000)·(8/11) = −0.2181818181818182.
  EXPECT_NEAR(pfmc::glide_slope_command_tan(300.0, 1000.0, 8.0, 11.0), -0.2181818181818182, 1e-15);
}

TEST(Energy, HeadwindGivesShallowerGlideSlope_Sec7) {
  // Same geometry; 3 m/s headwind (V_g = 8) vs calm (V_g = 11) vs 3 m/s tailwind (V_g = 14).
  const double head = pfmc::glide_slope_command_rad(300.0, 1000.0, 8.0, 11.0);
  const double calm = pfmc::glide_slope_command_rad(300.0, 1000.0, 11.0, 11.0);
  const double tail = pfmc::glide_slope_command_rad(300.0, 1000.0, 14.0, 11.0);
  EXPECT_LT(head, 0.0);
  EXPECT_GT(head, calm);  // −0.2148 > −0.2915: shallower
  EXPECT_GT(calm, tail);  // −0.2915 > −0.3647
  // The air-relative path then reaches the ground exactly at the aim: over the time s/V_g = 125 s the
  // sink V_a,h·|tan γ| = 11·0.21818182 = 2.4 m/s loses 2.4·125 = 300 m = h.
  EXPECT_NEAR(11.0 * std::tan(-head) * (1000.0 / 8.0), 300.0, 1e-9);
}

TEST(Energy, TimeToGoFliesEachLegAtItsOwnGroundSpeed_Sec7) {
  // Wind 3 m/s from the final's heading (a headwind on final, a tailwind
  // downwind), V_h = 10.924397729551258 m/s as above.
  const EnergyParams e = energy();
  VehicleParams leader;
  leader.trim_airspeed_mps = 12.0;
  const Vec2 aim(0.0, 0.0);
  const pfmc::EnergyPlan p = pfmc::plan_energy(e, leader, aim, Vec2(-2.4, 1.8));
  const double v_h = 10.924397729551258;
  ASSERT_NEAR(p.v_h_mps, v_h, 1e-12);
  const double t_final = p.final_length_m / (v_h - 3.0);
  // On final, straight into the wind: the distance left at V_h − W.
  const Vec2 half_way = aim - p.final_dir * (0.5 * p.final_length_m);
  EXPECT_NEAR(pfmc::plan_time_to_go_s(p, pfmc::Phase::final_leg, half_way, true), 0.5 * t_final, 1e-9);
  // Downwind, 400 m before the turn entry on the leg parallel to final: that
  // leg at V_h + W, the half turn between, and the final.
  const Vec2 downwind = p.turn_entry_m + p.final_dir * 400.0;
  const double t_dw = pfmc::plan_time_to_go_s(p, pfmc::Phase::downwind, downwind, true);
  const double t_turn = t_dw - 400.0 / (v_h + 3.0) - t_final;
  // The half turn: from tailwind to headwind through crosswind, so between
  // πR at V_h + W and πR at V_h − W, and longer than in calm air.
  const double arc = pfmc::kPi * p.turn_radius_m;
  EXPECT_GT(t_turn, arc / v_h);
  EXPECT_LT(t_turn, arc / (v_h - 3.0));
  // Calm air: every leg at V_h.
  const pfmc::EnergyPlan calm = pfmc::plan_energy(e, leader, aim, Vec2::Zero());
  const Vec2 d0 = calm.turn_entry_m + calm.final_dir * 400.0;
  EXPECT_NEAR(pfmc::plan_time_to_go_s(calm, pfmc::Phase::downwind, d0, true),
              (400.0 + pfmc::kPi * calm.turn_radius_m + calm.final_length_m) / v_h, 1e-9);
}
