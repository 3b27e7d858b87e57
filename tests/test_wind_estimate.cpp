// The `sensed` wind estimate (docs/model.md §9): each parafoil measures the
// wind as its GPS ground velocity less its air velocity from airspeed and
// heading, every interval_s, and low-passes it with time constant τ:
//   ŵ ← ŵ + g (w_meas − ŵ),  g = 1 − e^{−interval/τ}.
// With white measurement noise of variance s² per axis the filter's
// stationary error variance is s² g/(2 − g) (a first-order recursion
// e_k = (1 − g) e_{k−1} + g n_k). Along the heading s² = σ_gps² + σ_V², across
// it s² = σ_gps² + (V_h σ_ψ)² (small angles); a heading bias b shifts the
// estimate by V_h b to the left of the heading, sign reversed.
// The runs here fly open_ground.json (flat, no gusts) in a steady 5 m/s wind.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "core/step.hpp"
#include "montecarlo/config.hpp"

namespace {

using pfmc::Vec2;

pfmc::Scenario steady_wind_scenario(const pfmc::SensorParams& sensors) {
  pfmc::Scenario sc = pfmc::load_scenario(PFMC_SOURCE_DIR "/configs/open_ground.json");
  sc.gusts.model = pfmc::GustModelKind::none;
  sc.wind_estimate = pfmc::WindEstimate::sensed;
  sc.sensors = sensors;
  return sc;
}

pfmc::SensorParams quiet() {
  pfmc::SensorParams p;
  p.gps_velocity_sd_mps = p.gps_latency_s = p.airspeed_sd_mps = p.heading_sd_rad = p.heading_bias_sd_rad = 0.0;
  return p;
}

/// Flies the run stage by stage; after each sense() calls look(m, s, i) for
/// every airborne parafoil once t ≥ settle_s.
void fly(const pfmc::Scenario& sc, std::uint64_t seed, double settle_s,
         const std::function<void(const pfmc::Model&, const pfmc::State&, int)>& look) {
  pfmc::RunInputs in = pfmc::nominal_inputs(sc, seed);
  in.mean_wind.speed_mps = 5.0;
  in.mean_wind.toward_rad = 0.5;
  const pfmc::Model m = pfmc::compile_model(sc, in);
  pfmc::State s = pfmc::initial_state(m);
  while (pfmc::begin_step(m, s)) {
    pfmc::sense(m, s);
    if (s.t_s >= settle_s)
      for (int i = 0; i < m.n; ++i)
        if (s.airborne[i]) look(m, s, i);
    pfmc::guide(m, s);
    pfmc::separate(m, s);
    pfmc::control(m, s);
    pfmc::actuate(m, s);
    pfmc::integrate(m, s);
    pfmc::events(m, s);
  }
}

}  // namespace

TEST(SensedWind, WithoutNoiseOrLatencyTheEstimateConvergesToTheTruth_Sec8) {
  // The first step's estimate is the mean wind, here the truth already; the
  // measurement is then exact to rounding, and so is the filter.
  double worst = 0.0;
  int n = 0;
  fly(steady_wind_scenario(quiet()), 1, 0.0, [&](const pfmc::Model&, const pfmc::State& s, int i) {
    worst = std::max(worst, (s.wind_est_mps[i] - s.wind_mps[i]).norm());
    ++n;
  });
  EXPECT_GT(n, 10000);
  EXPECT_LT(worst, 1e-9);
}

TEST(SensedWind, NoiseLeavesTheFiltersStationaryErrorAlongAndAcrossTheHeading_Sec8) {
  pfmc::SensorParams p = quiet();
  p.gps_velocity_sd_mps = 0.5;
  p.airspeed_sd_mps = 1.0;
  p.heading_sd_rad = 5.0 * 3.14159265358979324 / 180.0;
  const pfmc::Scenario sc = steady_wind_scenario(p);
  const double g = 1.0 - std::exp(-p.interval_s / sc.wind_estimate_tau_s);
  double along_sq = 0.0, across_sq = 0.0, vh_sq = 0.0;
  int n = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed)
    fly(sc, seed, 30.0, [&](const pfmc::Model&, const pfmc::State& s, int i) {
      const Vec2 e = s.wind_est_mps[i] - s.wind_mps[i];
      const Vec2 h(std::cos(s.heading_rad[i]), std::sin(s.heading_rad[i]));
      along_sq += e.dot(h) * e.dot(h);
      across_sq += (e.x() * h.y() - e.y() * h.x()) * (e.x() * h.y() - e.y() * h.x());
      vh_sq += s.va_h_mps[i] * s.va_h_mps[i];
      ++n;
    });
  const double factor = g / (2.0 - g);
  const double along_expected = std::sqrt((0.25 + 1.0) * factor);
  const double across_expected = std::sqrt((0.25 + vh_sq / n * p.heading_sd_rad * p.heading_sd_rad) * factor);
  // About 6 runs × 6 parafoils × 400 s / 10 s (twice τ) ≈ 1400 independent
  // errors: a standard deviation's standard error is under 2 %; 8 % allowed
  // (the heading turns between measurements in the loiter, which the
  // small-angle figures do not see).
  EXPECT_NEAR(std::sqrt(along_sq / n) / along_expected, 1.0, 0.08);
  EXPECT_NEAR(std::sqrt(across_sq / n) / across_expected, 1.0, 0.08);
}

TEST(SensedWind, AHeadingBiasShiftsTheEstimateToTheSide_Sec8) {
  pfmc::SensorParams p = quiet();
  p.heading_bias_sd_rad = 3.0 * 3.14159265358979324 / 180.0;
  int n = 0;
  double worst_rel = 0.0;
  std::vector<double> last_turn_s(6, 0.0);
  fly(steady_wind_scenario(p), 4, 0.0, [&](const pfmc::Model&, const pfmc::State& s, int i) {
    // After 25 s (5 τ) of straight flight the filter has settled on the biased measurement.
    if (std::fabs(s.turn_rate_rad_s[i]) > 1e-4) last_turn_s[i] = s.t_s;
    if (s.t_s - last_turn_s[i] < 25.0) return;
    const Vec2 e = s.wind_est_mps[i] - s.wind_mps[i];
    const Vec2 left(-std::sin(s.heading_rad[i]), std::cos(s.heading_rad[i]));
    const double b = s.heading_bias_rad[i];
    const double expected = -s.va_h_mps[i] * std::sin(b);  // exact for a constant heading
    if (std::fabs(expected) < 0.05) return;
    worst_rel = std::max(worst_rel, std::fabs(e.dot(left) / expected - 1.0));
    ++n;
  });
  EXPECT_GT(n, 100);
  EXPECT_LT(worst_rel, 0.02) << "the across-heading error against −V_h sin b";
}

TEST(SensedWind, NoiseComesFromTheSensorsStreamAlone_Sec8) {
  // Common random numbers: another gain setting draws the same heading biases
  // and the same first measurements (before the trajectories part).
  const pfmc::Scenario a = steady_wind_scenario(pfmc::SensorParams{});
  pfmc::Scenario b = a;
  b.svv.omega_mps *= 2.0;
  const pfmc::RunInputs in = pfmc::nominal_inputs(a, 9);
  const pfmc::State sa = pfmc::initial_state(pfmc::compile_model(a, in));
  const pfmc::State sb = pfmc::initial_state(pfmc::compile_model(b, in));
  ASSERT_EQ(sa.heading_bias_rad.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(sa.heading_bias_rad[i], sb.heading_bias_rad[i]);
    EXPECT_NE(sa.heading_bias_rad[i], 0.0);
  }
  EXPECT_NE(sa.heading_bias_rad[0], sa.heading_bias_rad[1]) << "each parafoil has its own sensors";
}
