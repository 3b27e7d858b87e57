// Single-parafoil behaviour on small scenarios written inline: the glide
// ratio, wind drift, the paper's local-minimum claim (Fig. 3) and run statuses.
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/simulate.hpp"
#include "core/step.hpp"
#include "core/terrain.hpp"
#include "montecarlo/config.hpp"

namespace {

using nlohmann::json;

/// One parafoil gliding east from (−x0, 0, z0) toward a target at the origin.
json glide_scenario(double x0_m, double z0_m) {
  json j = json::parse(R"({
    "name": "glide", "dt_s": 0.1, "time_limit_s": 2000, "target_m": [0, 0, 0],
    "energy": {"mode": "homing"}
  })");
  j["parafoils"] = json::array({json{{"release_m", {-x0_m, 0.0, z0_m}}, {"heading_deg", 0.0}}});
  return j;
}

class Recorder final : public pfmc::StepObserver {
 public:
  void on_step(const pfmc::StepSample& s) override {
    if (!s.touchdown) {
      p.push_back(s.state->p_m);
      vp.push_back(s.svv.v_p);
    }
  }
  std::vector<pfmc::Vec3> p;
  std::vector<pfmc::Vec2> vp;
};

/// These flights test guidance with the wind known exactly (the paper's
/// premise), so an inline scenario that names no estimate gets `truth`
/// rather than a scenario file's default, `sensed`.
pfmc::Scenario parse(json j) {
  if (!j.contains("wind") || !j["wind"].contains("estimate")) j["wind"]["estimate"] = "truth";
  return pfmc::parse_scenario(j, "inline");
}

}  // namespace

TEST(Glide, StraightGlideDistanceOverHeightIsTheGlideRatio_Eq1) {
  // Far target: the homing glide slope asks for more range than the vehicle
  // has, so it flies its shallowest glide, 1 : shallow_glide_ratio.
  const pfmc::Scenario sc = parse(glide_scenario(20000.0, 1500.0));
  Recorder rec;
  pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1), &rec);
  ASSERT_GT(rec.p.size(), 1200u);
  const pfmc::Vec3 a = rec.p[200], b = rec.p[1200];  // after the initial transient
  const double ratio = (b.head<2>() - a.head<2>()).norm() / (a.z() - b.z());
  EXPECT_NEAR(ratio, sc.vehicles[0].shallow_glide_ratio, 0.005 * sc.vehicles[0].shallow_glide_ratio);
}

TEST(Glide, ConstantTailwindShiftsTheGroundTrackByWindTimesTime_Eq1) {
  // Along-track wind: the air-relative motion is unchanged (the airspeed
  // command targets the same air velocity), so x(t) moves by w·t exactly.
  const json base = glide_scenario(20000.0, 1500.0);
  json windy = base;
  windy["wind"] = {{"mean", {{"speed_mps", 4.0}, {"toward_deg", 0.0}}}};
  const pfmc::Scenario s0 = parse(base), s1 = parse(windy);
  Recorder r0, r1;
  pfmc::simulate(s0, pfmc::nominal_inputs(s0, 1), &r0);
  pfmc::simulate(s1, pfmc::nominal_inputs(s1, 1), &r1);
  for (std::size_t k : {100u, 500u, 1000u, 2000u}) {
    const double t = static_cast<double>(k) * s0.dt_s;
    EXPECT_NEAR(r1.p[k].x() - r0.p[k].x(), 4.0 * t, 1e-6) << "t = " << t;
    EXPECT_NEAR(r1.p[k].y(), r0.p[k].y(), 1e-9);
    EXPECT_NEAR(r1.p[k].z(), r0.p[k].z(), 1e-9);
  }
}

namespace {
/// The paper's Fig. 3 set-up: a mountain centred exactly on the straight line
/// from release to target, taller than the release, so c = 0 at the start.
json local_minimum(const char* mode) {
  json j = json::parse(R"({
    "name": "local-minimum", "dt_s": 0.1, "time_limit_s": 900, "target_m": [0, 0, 0],
    "parafoils": [{"release_m": [-2000, 0, 900], "heading_deg": 0}],
    "terrain": {"peaks": [{"x_m": -1000, "y_m": 0, "height_m": 1200, "xs_m": 200, "ys_m": 200}]},
    "energy": {"mode": "homing"}
  })");
  // The paper's fields: no look-ahead of any kind, the paper's glide.
  j["svv"] = {{"mode", mode},
              {"lookahead_s", 0.0},
              {"sink_lookahead_s", 0.0},
              {"closing_lookahead_s", 0.0},
              {"stretch_glide", false},
              {"route", false}};
  return j;
}
}  // namespace

TEST(LocalMinimum, SvvEscapesTheStagnationPointAndLands_Eq16) {
  const pfmc::Scenario sc = parse(local_minimum("svv"));
  Recorder rec;
  const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1), &rec);
  EXPECT_EQ(r.status, pfmc::RunStatus::landed);
  EXPECT_LT(r.landing_error_m[0], 20.0);
  EXPECT_GT(r.min_terrain_clearance_m, 20.0);
  // It went round: c = 0 takes the ε(−V_Py, V_Px) branch, V_P points −x on the
  // axis, so V_G points −y and the parafoil passes south of the peak.
  double y_min = 0.0;
  for (const auto& p : rec.p) y_min = std::min(y_min, p.y());
  EXPECT_LT(y_min, -100.0);
}

TEST(LocalMinimum, ApfStallsOnTheAxisAndStrikesTheMountain_Eq15) {
  const pfmc::Scenario sc = parse(local_minimum("apf"));
  Recorder rec;
  const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1), &rec);
  // What APF does here: V_P is collinear with V_T, so nothing ever turns the
  // parafoil off the axis; it flies on into the contour until V_P cancels V_T
  // (at d = r·sqrt(β)), cannot stop (minimum airspeed) and hits the slope.
  EXPECT_EQ(r.status, pfmc::RunStatus::terrain_strike);
  EXPECT_GT(r.landing_error_m[0], 500.0) << "APF reached the aim point";
  for (const auto& p : rec.p) ASSERT_NEAR(p.y(), 0.0, 1e-6) << "left the axis";
  const pfmc::Vec3 td = r.touchdown_m[0];
  EXPECT_LT((td.head<2>() - pfmc::Vec2(-1000.0, 0.0)).norm(), 400.0) << "struck away from the mountain";
  EXPECT_GT(pfmc::terrain_height_m(sc.terrain, td.x(), td.y()), sc.terrain.strike_height_m);
}

namespace {
/// A 1900 m peak straight ahead on the line to the target and a steady
/// mean wind along that line (toward +x: carrying the parafoil onto the
/// peak; toward −x: away from it).
json peak_in_the_wind(double wind_toward_x_mps, double lookahead_s) {
  json j = json::parse(R"({
    "name": "peak-in-the-wind", "dt_s": 0.1, "time_limit_s": 900, "target_m": [0, 0, 0],
    "parafoils": [{"release_m": [-3000, 30, 1500], "heading_deg": 0}],
    "terrain": {"peaks": [{"x_m": -1500, "y_m": 0, "height_m": 1900, "xs_m": 200, "ys_m": 200}]},
    "energy": {"mode": "homing"}
  })");
  j["wind"] = {{"mean", {{"speed_mps", std::fabs(wind_toward_x_mps)}, {"toward_deg", wind_toward_x_mps < 0 ? 180.0 : 0.0}}}};
  // The wind look-ahead alone: the sink and closing look-aheads, the glide
  // stretch and the route are off in both.
  j["svv"] = {{"lookahead_s", lookahead_s},
              {"sink_lookahead_s", 0.0},
              {"closing_lookahead_s", 0.0},
              {"stretch_glide", false},
              {"route", false}};
  return j;
}

/// The first step with a non-zero V_P, or −1.
int first_avoidance_step(const Recorder& r) {
  for (std::size_t k = 0; k < r.vp.size(); ++k)
    if (r.vp[k].squaredNorm() > 0.0) return static_cast<int>(k);
  return -1;
}
}  // namespace

TEST(WindLookAhead, ATailwindOntoAPeakIsOutflownWithTheLookAheadAndNotWithout_Eq12) {
  // 6–11 m/s carrying the parafoil onto the peak, airspeed up to 14 m/s: it can
  // fly out, but with the paper's fields (distance alone) the reaction comes
  // too late and it strikes; taking the obstacle 10 s of drift nearer it turns
  // away in time, and clears the ground by a wide margin.
  for (double w : {6.0, 8.0, 11.0}) {
    const pfmc::Scenario with = parse(peak_in_the_wind(w, 10.0));
    const pfmc::Scenario without = parse(peak_in_the_wind(w, 0.0));
    const pfmc::RunResult a = pfmc::simulate(with, pfmc::nominal_inputs(with, 1));
    const pfmc::RunResult b = pfmc::simulate(without, pfmc::nominal_inputs(without, 1));
    EXPECT_EQ(a.status, pfmc::RunStatus::landed) << w << " m/s";
    EXPECT_GT(a.min_terrain_clearance_m, 200.0) << w << " m/s";
    EXPECT_GT(a.min_contour_distance_m, 20.0) << w << " m/s: never reached the contour";
    // It went on to the target (how well a homing parafoil lands in 11 m/s
    // of wind is the landing's business, not the avoidance's).
    EXPECT_LT(a.landing_error_m[0], 150.0) << w << " m/s";
    EXPECT_EQ(b.status, pfmc::RunStatus::terrain_strike) << w << " m/s without the look-ahead";
    EXPECT_LT(b.min_contour_distance_m, 0.0) << w << " m/s without the look-ahead";
  }
}

TEST(WindLookAhead, ATailwindBringsTheReactionForwardAndAHeadwindDoesNot_Eq12) {
  // The look-ahead moves the obstacle nearer only by the wind's drift toward
  // it: in calm air or with the wind blowing away from the peak the approach
  // is the same step for step until the first reaction; with the wind onto
  // it the reaction comes earlier, farther from the peak.
  auto run = [](double w, double la) {
    const pfmc::Scenario sc = parse(peak_in_the_wind(w, la));
    Recorder r;
    pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1), &r);
    return r;
  };
  for (double w : {0.0, -5.0}) {
    const Recorder a = run(w, 10.0), b = run(w, 0.0);
    const int ka = first_avoidance_step(a), kb = first_avoidance_step(b);
    ASSERT_GT(kb, 0);
    EXPECT_EQ(ka, kb) << w << " m/s";
    for (int k = 0; k <= kb; ++k) ASSERT_EQ(a.p[k], b.p[k]) << w << " m/s, step " << k;
  }
  const Recorder a = run(8.0, 10.0), b = run(8.0, 0.0);
  const int ka = first_avoidance_step(a), kb = first_avoidance_step(b);
  ASSERT_GT(ka, 0);
  ASSERT_GT(kb, 0);
  EXPECT_LT(ka, kb);
  // Both fly the same straight line until then: the reaction starts at least
  // 0.9 × 10 s × 8 m/s farther out.
  const double xa = a.p[ka].x(), xb = b.p[kb].x();
  EXPECT_LT(xa, xb - 0.9 * 10.0 * 8.0);
}

namespace {
/// peak_in_the_wind in calm air with only the closing look-ahead (the vehicle's
/// own, or the given one) and the glide stretch as asked.
pfmc::Scenario peak_ahead_calm(const json& closing_lookahead_s, bool stretch) {
  json j = peak_in_the_wind(0.0, 0.0);
  if (!closing_lookahead_s.is_null())
    j["svv"]["closing_lookahead_s"] = closing_lookahead_s;
  else
    j["svv"].erase("closing_lookahead_s");
  j["svv"]["stretch_glide"] = stretch;
  return parse(j);
}
}  // namespace

TEST(ClosingLookAhead, DefaultIsTheVehiclesTimeToTurnAway_Eq12) {
  // 90° at 0.35 rad/s (about 20 °/s) plus a 1 s response: 5.49 s, and the
  // farthest it flies toward terrain in that time at 14 m/s.
  const pfmc::Scenario sc = peak_ahead_calm(nullptr, false);
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  const pfmc::Model m = pfmc::compile_model(sc, in);
  const double t = 0.5 * 3.14159265358979324 / 0.35 + 1.0;
  EXPECT_NEAR(m.closing_lookahead_s[0], t, 1e-12);
  EXPECT_NEAR(m.closing_reach_m[0], t * 14.0, 1e-12);
  EXPECT_EQ(pfmc::compile_model(peak_ahead_calm(3.0, false), in).closing_lookahead_s[0], 3.0);
}

TEST(ClosingLookAhead, FlyingAtAPeakInCalmAirBringsTheReactionForward_Eq12) {
  // In calm air the wind look-ahead does nothing; the closing look-ahead
  // takes the peak nearer by the airspeed toward it × 5.5 s, so the reaction
  // starts about 5.5 s of flight farther out, on the same path until then.
  const pfmc::Scenario with = peak_ahead_calm(nullptr, false), without = peak_ahead_calm(0.0, false);
  Recorder a, b;
  const pfmc::RunResult ra = pfmc::simulate(with, pfmc::nominal_inputs(with, 1), &a);
  const pfmc::RunResult rb = pfmc::simulate(without, pfmc::nominal_inputs(without, 1), &b);
  const int ka = first_avoidance_step(a), kb = first_avoidance_step(b);
  ASSERT_GT(ka, 0);
  ASSERT_GT(kb, ka);
  for (int k = 0; k <= ka; ++k) ASSERT_EQ(a.p[k], b.p[k]) << "step " << k;
  // 5.5 s at the horizontal airspeed (12 m/s × cos 18°), less what the
  // contour grows while the level sinks over those 5 s.
  EXPECT_LT(a.p[ka].x(), b.p[kb].x() - 0.8 * 5.5 * 11.4);
  EXPECT_EQ(ra.status, pfmc::RunStatus::landed);
  EXPECT_EQ(rb.status, pfmc::RunStatus::landed);
}

TEST(StretchGlide, TerrainAheadEnRouteKeepsTheHeight_Eq1) {
  // The same approach with and without the stretch: identical until the peak
  // first acts; then the stretched glide is shallower, so when each passes
  // abeam of the peak (x = −1500 m) it is higher, and never lower on the way.
  const pfmc::Scenario with = peak_ahead_calm(0.0, true), without = peak_ahead_calm(0.0, false);
  Recorder a, b;
  pfmc::simulate(with, pfmc::nominal_inputs(with, 1), &a);
  pfmc::simulate(without, pfmc::nominal_inputs(without, 1), &b);
  const int k0 = first_avoidance_step(a);
  ASSERT_GT(k0, 0);
  ASSERT_EQ(k0, first_avoidance_step(b));
  for (int k = 0; k <= k0; ++k) ASSERT_EQ(a.p[k], b.p[k]) << "step " << k;
  auto abeam = [](const Recorder& r) {
    for (const pfmc::Vec3& p : r.p)
      if (p.x() >= -1500.0) return p.z();
    return -1.0;
  };
  const double za = abeam(a), zb = abeam(b);
  std::cout << "abeam of the peak: " << za << " m stretched, " << zb << " m not\n";
  EXPECT_GT(za, zb + 10.0);
}

namespace {
/// Five 1700 m peaks 300 m apart across the line to the target, 1500 m ahead
/// of a parafoil released at 1900 m: a 1.2 km wall, with the given svv keys.
pfmc::Scenario wall_across_the_path(const json& svv) {
  json j = json::parse(R"({
    "name": "wall", "dt_s": 0.1, "time_limit_s": 900, "target_m": [0, 0, 0],
    "parafoils": [{"release_m": [-3000, 30, 1900], "heading_deg": 0}],
    "energy": {"mode": "homing"}
  })");
  json peaks = json::array();
  for (double y : {-600.0, -300.0, 0.0, 300.0, 600.0})
    peaks.push_back({{"x_m", -1500.0}, {"y_m", y}, {"height_m", 1700.0}, {"xs_m", 180.0}, {"ys_m", 180.0}});
  j["terrain"] = {{"peaks", peaks}};
  j["svv"] = svv;
  return parse(j);
}
}  // namespace

TEST(EscapeSide, AWallAcrossThePathIsFlownRoundWhenTheSideIsKept_Eq17) {
  // Sliding along the wall turns the direction to the target, so c = r_t × r_p
  // changes sign; the paper's rule then reverses the slide, the parafoil
  // shuttles in front of the wall and strikes it. Keeping the side taken at
  // first contact carries it round the end.
  auto wall = [](const char* side) {
    return wall_across_the_path({{"escape_side", side}, {"route", false}});  // the fields alone
  };
  const pfmc::Scenario kept = wall("kept"), paper = wall("paper");
  Recorder rec;
  const pfmc::RunResult a = pfmc::simulate(kept, pfmc::nominal_inputs(kept, 1), &rec);
  const pfmc::RunResult b = pfmc::simulate(paper, pfmc::nominal_inputs(paper, 1));
  EXPECT_EQ(a.status, pfmc::RunStatus::landed);
  EXPECT_LT(a.landing_error_m[0], 20.0);
  double y_max = 0.0, y_min = 0.0;
  for (const auto& p : rec.p) y_max = std::max(y_max, p.y()), y_min = std::min(y_min, p.y());
  EXPECT_GT(std::max(y_max, -y_min), 600.0) << "went round an end of the wall";
  EXPECT_EQ(b.status, pfmc::RunStatus::terrain_strike);
}

TEST(Route, AWallIsFlownRoundOnTheRouteEvenWithThePapersEscapeSide) {
  // The wall above, with the paper's escape side (which alone strikes it):
  // the route leads round an end before the wall's field acts, it lands, and
  // never comes within the clearance margin of the ground.
  const pfmc::Scenario sc = wall_across_the_path({{"escape_side", "paper"}});
  Recorder rec;
  const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1), &rec);
  EXPECT_EQ(r.status, pfmc::RunStatus::landed);
  EXPECT_LT(r.landing_error_m[0], 20.0);
  EXPECT_GT(r.min_terrain_clearance_m, sc.terrain.clearance_margin_m);
  double y_max = 0.0;
  for (const auto& p : rec.p) y_max = std::max(y_max, std::fabs(p.y()));
  EXPECT_GT(y_max, 700.0) << "went round an end of the wall";
}

TEST(Route, NoRouteWhereTheWayIsClear) {
  // The paper's scenario: every parafoil's straight line to its goal clears
  // the terrain, so the route changes no bit of the run.
  json j = json::parse(R"({"name": "x"})");
  std::ifstream f(std::string(PFMC_SOURCE_DIR) + "/configs/paper.json");
  j = json::parse(f);
  const pfmc::Scenario with = parse(j);
  j["svv"]["route"] = false;
  const pfmc::Scenario without = parse(j);
  Recorder a, b;
  pfmc::simulate(with, pfmc::nominal_inputs(with, 1), &a);
  pfmc::simulate(without, pfmc::nominal_inputs(without, 1), &b);
  ASSERT_EQ(a.p.size(), b.p.size());
  for (std::size_t k = 0; k < a.p.size(); ++k) ASSERT_EQ(a.p[k], b.p[k]) << "sample " << k;
}

/// configs/open_ground.json (the paper's formation over flat ground), no
/// gusts, the wind known exactly: 0–5 m/s from eight directions, flown once.
struct WindyLanding {
  double speed_mps, toward_deg;
  pfmc::Scenario sc;
  pfmc::RunResult r;
};
const std::vector<WindyLanding>& windy_landings() {
  static const std::vector<WindyLanding> flights = [] {
    std::ifstream f(std::string(PFMC_SOURCE_DIR) + "/configs/open_ground.json");
    json j = json::parse(f);
    std::vector<WindyLanding> out;
    for (double w : {0.0, 1.0, 2.0, 3.0, 4.0, 5.0})
      for (int k = 0; k < 8; ++k) {
        j["wind"]["mean"] = {{"speed_mps", w}, {"toward_deg", 45.0 * k}};
        const pfmc::Scenario sc = parse(j);
        out.push_back({w, 45.0 * k, sc, pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1))});
      }
    return out;
  }();
  return flights;
}

TEST(LandingInWind, TheLeaderLandsWithin5mInASteadyKnownWindFromAnyDirection_Sec7) {
  double worst = 0.0;
  for (const WindyLanding& f : windy_landings()) {
    ASSERT_EQ(f.r.status, pfmc::RunStatus::landed) << f.speed_mps << " m/s toward " << f.toward_deg << "°";
    EXPECT_LT(f.r.landing_error_m[0], 5.0) << f.speed_mps << " m/s toward " << f.toward_deg << "°";
    worst = std::max(worst, f.r.landing_error_m[0]);
  }
  std::cout << "largest leader landing error: " << worst << " m\n";
}

TEST(LandingInWind, TheFollowersLandAsThePatternInASteadyKnownWindFromAnyDirection_Sec7) {
  // Each follower touches down nearer its own aim point than any other's (the
  // aims are at least 60 m apart, so under 30 m of it). Measured worst:
  // 16.9 m. Before a follower that fell behind its slot held its height for
  // the straight line to its aim, the outer followers landed 16–35 m short at
  // 5 m/s toward 135° (a headwind on the final leg).
  double worst = 0.0;
  for (const WindyLanding& f : windy_landings()) {
    const auto& aims = f.sc.formation.landing_offsets_m;
    for (int i = 1; i < f.sc.n_parafoils; ++i) {
      const pfmc::Vec2 td = f.r.touchdown_m[i].head<2>() - f.sc.target_m.head<2>();
      const double own = (td - aims[i]).norm();
      for (int q = 0; q < f.sc.n_parafoils; ++q)
        if (q != i) EXPECT_LT(own, (td - aims[q]).norm()) << "parafoil " << i << ", " << f.speed_mps << " m/s toward " << f.toward_deg << "°";
      EXPECT_LT(own, 30.0) << "parafoil " << i << ", " << f.speed_mps << " m/s toward " << f.toward_deg << "°";
      worst = std::max(worst, own);
    }
  }
  std::cout << "largest follower landing error: " << worst << " m\n";
}

TEST(RunStatus, ARunNotLandedByTheTimeLimitIsATimeout) {
  json j = glide_scenario(20000.0, 1500.0);
  j["time_limit_s"] = 30.0;
  const pfmc::Scenario sc = parse(j);
  const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1));
  EXPECT_EQ(r.status, pfmc::RunStatus::timeout);
  EXPECT_EQ(r.parafoil_status[0], pfmc::RunStatus::timeout);
  EXPECT_TRUE(std::isnan(r.landing_error_m[0]));
  EXPECT_NEAR(r.flight_time_s, 30.0, 1e-9);
}

// The wall-clock watchdog: a limit already passed stops the run as `watchdog`
// at once; a limit never reached leaves every bit of the record as it was.
TEST(RunStatus, AWallClockLimitStopsTheRunAsWatchdogAndOneNotReachedChangesNothing) {
  const pfmc::Scenario sc = parse(glide_scenario(3000.0, 1500.0));
  const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  const pfmc::RunResult free = pfmc::simulate(sc, in);
  ASSERT_EQ(free.status, pfmc::RunStatus::landed);
  ASSERT_GT(free.steps, 1000);
  const pfmc::RunResult cut = pfmc::simulate(sc, in, nullptr, pfmc::lanes::widest_isa(), pfmc::PairSearch::near, 1e-12);
  EXPECT_EQ(cut.status, pfmc::RunStatus::watchdog);
  EXPECT_EQ(cut.parafoil_status[0], pfmc::RunStatus::watchdog);
  EXPECT_STREQ(pfmc::status_name(cut.status), "watchdog");
  EXPECT_LT(cut.steps, 64);  // the clock is read every 64 steps
  EXPECT_TRUE(std::isnan(cut.landing_error_m[0]));
  const pfmc::RunResult loose = pfmc::simulate(sc, in, nullptr, pfmc::lanes::widest_isa(), pfmc::PairSearch::near, 1e6);
  EXPECT_EQ(loose.status, free.status);
  EXPECT_EQ(loose.steps, free.steps);
  EXPECT_EQ(std::memcmp(&loose.landing_error_m[0], &free.landing_error_m[0], sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&loose.touchdown_time_s[0], &free.touchdown_time_s[0], sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&loose.max_bank_deg, &free.max_bank_deg, sizeof(double)), 0);
}

TEST(RunStatus, ANonFiniteStateEndsTheRunAsNumericalFailure) {
  const pfmc::Scenario sc = parse(glide_scenario(2000.0, 500.0));
  pfmc::RunInputs in = pfmc::nominal_inputs(sc, 1);
  in.release[0].airspeed_mps = std::nan("");
  const pfmc::RunResult r = pfmc::simulate(sc, in);
  EXPECT_EQ(r.status, pfmc::RunStatus::numerical_failure);
  EXPECT_EQ(r.parafoil_status[0], pfmc::RunStatus::numerical_failure);
  EXPECT_LE(r.steps, 2);
}

TEST(Homing, PureHomingOverfliesAndCirclesTheAim) {
  // The paper's homing has far more altitude than distance: the parafoil
  // reaches the aim high and circles over it until touchdown (docs/model.md §8).
  const pfmc::Scenario sc = parse(glide_scenario(1000.0, 1500.0));
  Recorder rec;
  const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1), &rec);
  EXPECT_EQ(r.status, pfmc::RunStatus::landed);
  int passes = 0;  // crossings of x = 0 (the aim's meridian) while airborne
  for (std::size_t k = 1; k < rec.p.size(); ++k) passes += (rec.p[k - 1].x() < 0.0) != (rec.p[k].x() < 0.0);
  EXPECT_GE(passes, 6);
  EXPECT_LT(r.landing_error_m[0], 100.0);
}
