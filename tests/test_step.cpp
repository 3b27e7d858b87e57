// The step's stages one at a time (core/step.hpp), the State as a value, the
// leader's phase machine, and validate(): each checked against what the
// stage must do by its equation, on scenarios small enough to work by hand.
#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/energy.hpp"
#include "core/step.hpp"
#include "montecarlo/config.hpp"

namespace {

using nlohmann::json;
using pfmc::Vec2;
using pfmc::Vec3;

/// n parafoils in a line abreast 60 m apart, gliding north toward a target
/// far away, over flat ground; wind optional.
json line_scenario(int n, double wind_mps = 0.0, double wind_toward_deg = 0.0) {
  json j = json::parse(R"({"name": "line", "dt_s": 0.1, "time_limit_s": 600, "target_m": [0, 20000, 0],
                           "energy": {"mode": "homing"}})");
  json pf = json::array(), off = json::array(), edges = json::array();
  for (int i = 0; i < n; ++i) {
    pf.push_back({{"release_m", {60.0 * i, 0.0, 1500.0}}, {"heading_deg", 90.0}});
    off.push_back({60.0 * i, 0.0});
    if (i > 0) edges.push_back({{"to", i}, {"from", 0}});
  }
  j["parafoils"] = pf;
  j["formation"] = {{"offsets_m", off}};
  if (n > 1) j["formation"]["edges"] = edges;
  if (wind_mps > 0.0) j["wind"] = {{"mean", {{"speed_mps", wind_mps}, {"toward_deg", wind_toward_deg}}}};
  return j;
}

pfmc::Scenario parse(const json& j) { return pfmc::parse_scenario(j, "inline"); }

void expect_same_record(const pfmc::RunResult& a, const pfmc::RunResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.steps, b.steps);
  ASSERT_EQ(a.touchdown_m.size(), b.touchdown_m.size());
  for (std::size_t i = 0; i < a.touchdown_m.size(); ++i) {
    EXPECT_EQ(a.touchdown_m[i], b.touchdown_m[i]) << "parafoil " << i;  // bit for bit
    EXPECT_EQ(a.touchdown_time_s[i], b.touchdown_time_s[i]);
  }
  EXPECT_EQ(a.min_separation_m, b.min_separation_m);
  EXPECT_EQ(a.formation_rms_error_m, b.formation_rms_error_m);
  EXPECT_EQ(a.max_bank_deg, b.max_bank_deg);
  EXPECT_EQ(a.collision_events, b.collision_events);
  EXPECT_EQ(a.near_miss_events, b.near_miss_events);
}

void step(const pfmc::Model& m, pfmc::State& s) {
  pfmc::sense(m, s);
  pfmc::guide(m, s);
  pfmc::separate(m, s);
  pfmc::control(m, s);
  pfmc::actuate(m, s);
  pfmc::integrate(m, s);
  pfmc::events(m, s);
}

}  // namespace

TEST(Step, TheStagesInOrderAreSimulate) {
  const pfmc::Scenario sc = pfmc::load_scenario("configs/paper.json");
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 3);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  while (pfmc::begin_step(m, s)) step(m, s);
  const pfmc::RunResult by_hand = pfmc::finish(m, s);
  EXPECT_EQ(by_hand.status, pfmc::RunStatus::landed);
  expect_same_record(by_hand, pfmc::simulate(sc, in));
}

TEST(Step, ACopiedStateFliesTheSameRunAsTheOriginal) {
  // The State is the run's only mutable part: a copy taken mid-flight (gust
  // streams, filters and the leader's phase included) continues identically.
  json j = pfmc::read_json_file("configs/paper.json");
  j["wind"]["gusts"] = {{"model", "paper"}, {"level", "strong"}};
  j["wind"]["estimate"] = "lowpass";
  const pfmc::Scenario sc = parse(j);
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 11);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  for (int k = 0; k < 1500 && pfmc::begin_step(m, s); ++k) step(m, s);
  ASSERT_EQ(s.k, 1500);
  ASSERT_NE(s.leader_phase, pfmc::Phase::approach) << "copy after the phase machine has moved";
  pfmc::State copy = s;
  while (pfmc::begin_step(m, s)) step(m, s);
  while (pfmc::begin_step(m, copy)) step(m, copy);
  const pfmc::RunResult a = pfmc::finish(m, s), b = pfmc::finish(m, copy);
  EXPECT_GT(a.steps, 1500);
  expect_same_record(a, b);
  expect_same_record(a, pfmc::simulate(sc, in));
}

TEST(Step, SenseAddsTheMeanWindToTheAirVelocity_Eq1) {
  // 5 m/s toward north-east, no gusts, guidance told the truth: the ground
  // velocity is the air velocity (Eq. 1 without wind) plus the wind.
  const pfmc::Scenario sc = parse(line_scenario(2, 5.0, 45.0));
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  ASSERT_TRUE(pfmc::begin_step(m, s));
  pfmc::sense(m, s);
  const Vec2 w(5.0 * std::cos(M_PI / 4), 5.0 * std::sin(M_PI / 4));
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR((s.wind_mps[i] - w).norm(), 0.0, 1e-12);
    EXPECT_EQ(s.wind_est_mps[i], s.wind_mps[i]);
    const Vec2 va(s.va_x_mps[i], s.va_y_mps[i]);
    EXPECT_NEAR((s.v_mps[i] - va - w).norm(), 0.0, 1e-12);
    // The release heading is north at trim airspeed on the shallow glide.
    const double gamma = -std::atan(1.0 / sc.vehicles[i].shallow_glide_ratio);
    EXPECT_NEAR(va.x(), 0.0, 1e-9);
    EXPECT_NEAR(va.y(), sc.vehicles[i].trim_airspeed_mps * std::cos(gamma), 1e-9);
    EXPECT_DOUBLE_EQ(s.height_above_aim_m[i], 1500.0);
  }
}

TEST(Step, IntegrateMovesEachParafoilByAirVelocityPlusWindTimesDt_Eq1) {
  const pfmc::Scenario sc = parse(line_scenario(3, 4.0, 0.0));
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  ASSERT_TRUE(pfmc::begin_step(m, s));
  pfmc::sense(m, s);
  pfmc::guide(m, s);
  pfmc::separate(m, s);
  pfmc::control(m, s);
  pfmc::actuate(m, s);
  pfmc::State before = s;
  pfmc::integrate(m, s);
  for (int i = 0; i < 3; ++i) {
    const Vec3 expect = before.pos_m[i] + 0.1 * Vec3(before.va_x_mps[i] + 4.0, before.va_y_mps[i], before.va_z_mps[i]);
    EXPECT_NEAR((s.pos_m[i] - expect).norm(), 0.0, 1e-9) << "parafoil " << i;
  }
  EXPECT_TRUE(s.touched_down.empty());
  EXPECT_EQ(s.n_airborne, 3);
}

TEST(Step, EventsCountEachEntryBelowTheCollisionDistanceOnce) {
  // Two parafoils placed by hand: 5 m apart (inside the 8 m collision and the
  // 20 m near-miss distance) for two steps, then 30 m, then 5 m again.
  const pfmc::Scenario sc = parse(line_scenario(2));
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  auto place = [&](double gap_m) {
    s.pos_m[0] = Vec3(0.0, 0.0, 1000.0);
    s.pos_m[1] = Vec3(gap_m, 0.0, 1000.0);
    pfmc::events(m, s);
  };
  place(5.0);
  EXPECT_EQ(s.r.collision_events, 1);
  EXPECT_EQ(s.r.near_miss_events, 1);
  EXPECT_DOUBLE_EQ(s.r.min_separation_m, 5.0);
  place(5.0);
  EXPECT_EQ(s.r.collision_events, 1) << "still inside: the same entry";
  place(30.0);
  EXPECT_EQ(s.r.collision_events, 1);
  place(5.0);
  EXPECT_EQ(s.r.collision_events, 2);
  EXPECT_EQ(s.r.near_miss_events, 2);
  EXPECT_EQ(s.k, 4) << "events() ends the step";
}

TEST(Step, ATouchdownIsInterpolatedToTheGroundAndEndsThatParafoilsFlight) {
  const pfmc::Scenario sc = parse(line_scenario(1));
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  s.pos_m[0] = Vec3(0.0, 0.0, 0.3);  // 0.3 m up, sinking at V sin γ ≈ 3.8 m/s: down within the step
  ASSERT_TRUE(pfmc::begin_step(m, s));
  pfmc::sense(m, s);
  const double vz = s.va_z_mps[0];
  ASSERT_LT(vz * 0.1, -0.3);
  pfmc::integrate(m, s);
  ASSERT_EQ(s.touched_down.size(), 1u);
  EXPECT_EQ(s.n_airborne, 0);
  EXPECT_DOUBLE_EQ(s.pos_m[0].z(), 0.0);
  EXPECT_NEAR(s.r.touchdown_time_s[0], 0.3 / -vz, 1e-9);  // flat ground: the crossing is linear
  EXPECT_EQ(s.r.parafoil_status[0], pfmc::RunStatus::landed);
  EXPECT_FALSE(pfmc::begin_step(m, s));
}

TEST(Energy, TheLeaderPhaseMachineFollowsThePlan) {
  pfmc::EnergyParams e;
  pfmc::VehicleParams v;
  const pfmc::EnergyPlan plan = pfmc::plan_energy(e, v, Vec2::Zero(), Vec2(0.0, 3.0));
  EXPECT_EQ(pfmc::first_leader_phase(e), pfmc::Phase::approach);
  const Vec2 far(5000.0, 5000.0), vel(10.0, 0.0);
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::approach, far, vel, 1e5), pfmc::Phase::approach);
  // On the loiter circle, high: loiter.
  const Vec2 on_circle = plan.loiter_centre_m + Vec2(e.loiter_radius_m, 0.0);
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::approach, on_circle, vel, 1e5), pfmc::Phase::loiter);
  // Low enough that the pattern left, each leg at its own ground speed and the
  // planning glide's sink rate, needs all of it: downwind.
  const double h_m = plan.v_z_mps * pfmc::plan_time_to_go_s(plan, pfmc::Phase::downwind, on_circle, true);
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::loiter, on_circle, vel, h_m + 1.0), pfmc::Phase::loiter);
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::loiter, on_circle, vel, h_m - 1.0), pfmc::Phase::downwind);
  // The air-path rule (energy.ground_glide false): the path at the planning glide.
  pfmc::EnergyParams air = e;
  air.ground_glide = false;
  const double h_air = pfmc::plan_distance_to_go_m(plan, pfmc::Phase::downwind, on_circle, true) / e.planning_glide_ratio;
  EXPECT_EQ(pfmc::next_leader_phase(air, plan, pfmc::Phase::loiter, on_circle, vel, h_air + 1.0), pfmc::Phase::loiter);
  EXPECT_EQ(pfmc::next_leader_phase(air, plan, pfmc::Phase::loiter, on_circle, vel, h_air - 1.0), pfmc::Phase::downwind);
  // At the turn's entry: the final turn; past its centre heading along final: final.
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::downwind, plan.turn_entry_m, vel, 50.0),
            pfmc::Phase::final_turn);
  const Vec2 past = plan.turn_centre_m - plan.turn_side * plan.turn_radius_m;
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::final_turn, past, 10.0 * plan.final_dir, 30.0),
            pfmc::Phase::final_leg);
  EXPECT_EQ(pfmc::next_leader_phase(e, plan, pfmc::Phase::final_turn, past, -10.0 * plan.final_dir, 30.0),
            pfmc::Phase::final_turn);
  pfmc::EnergyParams homing = e;
  homing.mode = pfmc::EnergyMode::homing;
  EXPECT_EQ(pfmc::first_leader_phase(homing), pfmc::Phase::homing);
  EXPECT_EQ(pfmc::next_leader_phase(homing, plan, pfmc::Phase::homing, on_circle, vel, 1.0), pfmc::Phase::homing);
}

TEST(Energy, LeaderDistanceToGoBeforeDownwindIsHeightTimesPlanningGlideInGroundTerms) {
  pfmc::EnergyParams e;
  const pfmc::EnergyPlan plan = pfmc::plan_energy(e, pfmc::VehicleParams{}, Vec2::Zero(), Vec2::Zero());
  // 1000 m at glide 2.2, 8 m/s over the ground at 10 m/s through the air: 1760 m.
  EXPECT_DOUBLE_EQ(pfmc::leader_distance_to_go_m(e, plan, pfmc::Phase::loiter, Vec2(1.0, 2.0), Vec2::Zero(), 1000.0,
                                                 8.0, 10.0),
                   1000.0 * 2.2 * 8.0 / 10.0);
  EXPECT_DOUBLE_EQ(pfmc::leader_distance_to_go_m(e, plan, pfmc::Phase::homing, Vec2(3.0, 4.0), Vec2::Zero(), 1000.0,
                                                 8.0, 10.0),
                   5.0);
}

namespace {
/// validate()'s message for a scenario broken by `edit` (empty if accepted).
template <class Edit>
std::string rejection(Edit edit) {
  pfmc::Scenario sc = parse(line_scenario(3));
  pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  edit(sc, in);
  try {
    pfmc::validate(sc, in);
  } catch (const std::invalid_argument& e) {
    EXPECT_THROW(pfmc::simulate(sc, in), std::invalid_argument) << "simulate() validates too";
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Validate, AcceptsAScenarioReadFromAFile) {
  EXPECT_EQ(rejection([](pfmc::Scenario&, pfmc::RunInputs&) {}), "");
  const pfmc::Scenario paper = pfmc::load_scenario("configs/paper.json");
  EXPECT_NO_THROW(pfmc::validate(paper, pfmc::nominal_inputs(paper, 1)));
}

TEST(Validate, RejectsWhatWouldIndexOutOfBoundsNamingTheField) {
  EXPECT_NE(rejection([](pfmc::Scenario&, pfmc::RunInputs& in) { in.vehicles.pop_back(); }).find(
                "inputs.vehicles: expected 3 entries (one per parafoil), got 2"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) { sc.formation.offsets_m.resize(5); })
                .find("scenario.formation.offsets_m: expected 3 entries"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) { sc.formation.edges[0].from = 7; })
                .find("scenario.formation.edges[0]: expected two different parafoils in [0, 2], got 7 -> 1"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) { sc.formation.edges.pop_back(); })
                .find("followers 2 unreachable"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) { sc.n_parafoils = 0; }).find("scenario.n_parafoils"),
            std::string::npos);
}

TEST(Validate, RejectsWhatWouldDivideByZeroNamingTheField) {
  EXPECT_NE(rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) { sc.dt_s = 0.0; }).find("scenario.dt_s"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario&, pfmc::RunInputs& in) { in.vehicles[1].response_time_s = 0.0; })
                .find("inputs.vehicles[1].response_time_s: expected a finite number > 0, got 0"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario&, pfmc::RunInputs& in) { in.terrain.peaks.push_back({0, 0, 500, 0.0, 100}); })
                .find("inputs.terrain.peaks[0].xs_m"),
            std::string::npos);
  EXPECT_NE(rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) { sc.energy.planning_glide_ratio = -1.0; })
                .find("scenario.energy.planning_glide_ratio"),
            std::string::npos);
  // Every problem is listed, not just the first.
  const std::string both = rejection([](pfmc::Scenario& sc, pfmc::RunInputs&) {
    sc.dt_s = -1.0;
    sc.time_limit_s = 0.0;
  });
  EXPECT_NE(both.find("scenario.dt_s"), std::string::npos);
  EXPECT_NE(both.find("scenario.time_limit_s"), std::string::npos);
}
