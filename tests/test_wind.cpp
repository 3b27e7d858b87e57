// Wind (docs/model.md §9): mean wind and log shear, MIL-F-8785C Dryden scales, and
// the `paper` and `dryden` gust generators. 1 ft = 0.3048 m, 1 kt = 0.514444 m/s.
//
// docs/model.md §9 has no paper equation numbers of its own, so the tests carry the
// section ("Sec8"); those of the `paper` gust series also name the paper's
// gust figure ("Fig13", Fig. 13–14).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "core/vehicle.hpp"
#include "core/wind.hpp"

namespace {

/// Where the series models write their (zero) vertical gust.
double unused_z[64];


using pfmc::GustGenerator;
using pfmc::GustParams;
using pfmc::MeanWind;
using pfmc::Vec2;

constexpr double kFt = 0.3048;
constexpr double kW20Light = 15.0 * 0.514444;  // 7.71666 m/s

GustParams dryden(double sigma_high, double w20 = kW20Light) {
  GustParams g;
  g.model = pfmc::GustModelKind::dryden;
  g.field = pfmc::GustField::shared;
  g.dryden_w20_mps = w20;
  g.dryden_sigma_high_mps = sigma_high;
  g.dryden_sweep_speed_mps = 12.0;
  return g;
}

GustParams paper(double mean) {
  GustParams g;
  g.model = pfmc::GustModelKind::paper;
  g.field = pfmc::GustField::shared;
  g.paper_mean_speed_mps = mean;
  g.paper_knot_interval_s = 4.0;
  g.paper_speed_spread = 0.35;
  g.paper_direction_step_rad = 0.8;
  return g;
}

}  // namespace

// ------------------------------------------------------------------ mean wind

TEST(MeanWind, DirectionAndSpeed_Sec8) {
  MeanWind w;
  w.speed_mps = 5.0;
  w.toward_rad = pfmc::kPi / 3.0;  // toward 60° from +x
  // 5·(cos 60°, sin 60°) = (2.5, 4.330127018922193), at any height without shear.
  for (double h : {0.0, 6.0, 500.0}) {
    const Vec2 v = pfmc::mean_wind_mps(w, h);
    EXPECT_NEAR(v.x(), 2.5, 1e-12);
    EXPECT_NEAR(v.y(), 4.330127018922193, 1e-12);
  }
}

TEST(MeanWind, LogShearEqualsReferenceAtReferenceHeight_Sec8) {
  MeanWind w;
  w.speed_mps = 5.0;
  w.toward_rad = 0.0;
  w.shear = pfmc::ShearModel::log;
  w.roughness_m = 0.1;
  w.reference_height_m = 6.0;
  // At 6 m: ln(6/0.1)/ln(6/0.1) = 1 → 5 m/s.
  EXPECT_NEAR(pfmc::mean_wind_mps(w, 6.0).x(), 5.0, 1e-12);
  // At 60 m: 5·ln(600)/ln(60) = 5·6.396929655216146/4.0943445622221 = 5·1.5623818557528477 = 7.811909278764239.
  EXPECT_NEAR(pfmc::mean_wind_mps(w, 60.0).x(), 7.811909278764239, 1e-12);
  // At z0 the log law gives 0.
  EXPECT_NEAR(pfmc::mean_wind_mps(w, 0.1).norm(), 0.0, 1e-12);
  EXPECT_NEAR(pfmc::mean_wind_mps(w, 60.0).y(), 0.0, 1e-12);
}

TEST(MeanWind, FieldObjectMatchesHandValues_Sec8) {
  MeanWind w;
  w.speed_mps = 5.0;
  w.toward_rad = pfmc::kPi / 3.0;
  w.shear = pfmc::ShearModel::log;
  w.roughness_m = 0.1;
  w.reference_height_m = 6.0;
  const pfmc::MeanWindField f(w);
  // At 60 m: 7.811909278764239·(cos 60°, sin 60°) = (3.9059546393821205, 6.765311887469203).
  EXPECT_NEAR(f.at(60.0).x(), 3.9059546393821205, 1e-12);
  EXPECT_NEAR(f.at(60.0).y(), 6.765311887469203, 1e-12);
  // At 6 m: (2.5, 4.330127018922193).
  EXPECT_NEAR(f.at(6.0).x(), 2.5, 1e-12);
  EXPECT_NEAR(f.at(6.0).y(), 4.330127018922193, 1e-12);
}

// --------------------------------------------------------------- Dryden scales

TEST(Dryden, ScalesAt500ftUseLowAltitudeFormulas_Sec8) {
  const GustParams g = dryden(2.0);
  // h = 500 ft: k = 0.177 + 0.000823·500 = 0.5885; k^1.2 = 0.5292925249500329; k^0.4 = 0.8089069873451897.
  // L = 500/0.5292925249500329 = 944.6572102018667 ft = 287.931517669529 m.
  // σ_w = 0.1·W20 = 0.771666; σ_u = 0.771666/0.8089069873451897 = 0.9539613479327042 m/s.
  const pfmc::DrydenScales s = pfmc::dryden_scales(g, 500.0 * kFt);
  EXPECT_NEAR(s.length_u_m, 287.931517669529, 1e-8);
  EXPECT_NEAR(s.sigma_u_mps, 0.9539613479327042, 1e-10);
}

TEST(Dryden, ScalesAt1000ftAreHAndTenthOfW20_Sec8) {
  const GustParams g = dryden(2.0);
  // h = 1000 ft: k = 0.177 + 0.823 = 1 → L = 1000 ft = 304.8 m, σ_u = 0.1·W20 = 0.771666.
  const pfmc::DrydenScales s = pfmc::dryden_scales(g, 1000.0 * kFt);
  EXPECT_NEAR(s.length_u_m, 304.8, 1e-8);
  EXPECT_NEAR(s.sigma_u_mps, 0.771666, 1e-10);
}

TEST(Dryden, ScalesAbove2000ftAreFixed_Sec8) {
  const GustParams g = dryden(2.0);
  // L = 1750 ft = 533.4 m, σ = sigma_high = 2, at 2000 ft and above.
  for (double h_ft : {2000.0, 3000.0, 8000.0}) {
    const pfmc::DrydenScales s = pfmc::dryden_scales(g, h_ft * kFt);
    EXPECT_NEAR(s.length_u_m, 533.4, 1e-8) << h_ft;
    EXPECT_NEAR(s.sigma_u_mps, 2.0, 1e-12) << h_ft;
  }
}

TEST(Dryden, ScalesBlendLinearlyBetween1000And2000ft_Sec8) {
  const GustParams g = dryden(2.0);
  // 1500 ft, midpoint: L = (1000 + 1750)/2 ft = 1375 ft = 419.1 m; σ = (0.771666 + 2)/2 = 1.385833.
  const pfmc::DrydenScales s = pfmc::dryden_scales(g, 1500.0 * kFt);
  EXPECT_NEAR(s.length_u_m, 419.1, 1e-8);
  EXPECT_NEAR(s.sigma_u_mps, 1.385833, 1e-10);
  // 1250 ft, a quarter: L = 1000 + 0.25·750 = 1187.5 ft = 361.95 m; σ = 0.771666 + 0.25·1.228334 = 1.0787495.
  const pfmc::DrydenScales q = pfmc::dryden_scales(g, 1250.0 * kFt);
  EXPECT_NEAR(q.length_u_m, 361.95, 1e-8);
  EXPECT_NEAR(q.sigma_u_mps, 1.0787495, 1e-10);
}

TEST(Dryden, ScalesBelow10ftUse10ft_Sec8) {
  const GustParams g = dryden(2.0);
  // 10 ft: k = 0.177 + 0.00823 = 0.18523; L = 10/k^1.2 ft = 75.6391 ft = 23.05480061160221 m;
  // σ_u = 0.771666/k^0.4 = 0.771666/0.509434 = 1.5147635104712707.
  for (double h : {0.0, 1.0, 10.0 * kFt}) {
    const pfmc::DrydenScales s = pfmc::dryden_scales(g, h);
    EXPECT_NEAR(s.length_u_m, 23.05480061160221, 1e-8) << h;
    EXPECT_NEAR(s.sigma_u_mps, 1.5147635104712707, 1e-10) << h;
  }
}

// ------------------------------------------------------------------ generators

TEST(Gusts, NoneModelGivesZero_Sec8) {
  GustParams g;
  g.model = pfmc::GustModelKind::none;
  g.paper_mean_speed_mps = 5.0;  // ignored
  GustGenerator gen(g, 3, 1, 0, 0.0, 0.1);
  const double h[3] = {500.0, 500.0, 500.0};
  Vec2 out[3] = {Vec2(1.0, 1.0), Vec2(2.0, 2.0), Vec2(3.0, 3.0)};
  for (int k = 0; k < 100; ++k) {
    gen.advance(k * 0.1, nullptr, h, out, unused_z);
    for (const Vec2& v : out) {
      EXPECT_EQ(v.x(), 0.0);
      EXPECT_EQ(v.y(), 0.0);
    }
  }
}

TEST(Gusts, PaperMeanSpeedNearConfiguredMean_Sec8_Fig13) {
  // Knot magnitudes |1 + 0.35 N(0,1)|: E = μ(1 − 2Φ(−μ/σ)) + 2σφ(μ/σ) with μ/σ = 2.857:
  // 1·(1 − 0.00428) + 0.7·0.00673 = 1.0004. Between knots (4 s) the vector is the cosine-blended
  // mix (1 − w)k_prev + w k_next, w = (1 − cos πf)/2, and the direction turns by N(0, 0.8²) per knot,
  // so |mix| < the mixed magnitudes. E|mix| over f ~ U(0,1), the two magnitudes and the turn, by a
  // 2·10⁶-sample quadrature (python): 0.9651 (0.9649 with f on the 40-step grid of dt = 0.1).
  // Expected mean speed = 0.965·2 = 1.930 m/s. Standard error of a 200000-step (5000-knot) mean,
  // from 200 simulated replicas: 0.0050 relative. Bound: ±2.5 % (5 standard errors), which still
  // excludes 2.0 (the mean knot magnitude, +3.6 %) and a missing blend.
  const double mean = 2.0;
  GustGenerator gen(paper(mean), 1, 20240601, 3, 0.0, 0.1);
  const double h[1] = {1000.0};
  Vec2 out[1];
  double sum = 0.0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    gen.advance(k * 0.1, nullptr, h, out, unused_z);
    sum += out[0].norm();
  }
  const double avg = sum / n;
  EXPECT_NEAR(avg / (0.965 * mean), 1.0, 0.025) << "mean gust speed " << avg;
}

TEST(Gusts, PaperGustsScaleExactlyWithMean_Sec8_Fig13) {
  // Common random numbers: same (seed, run) at mean 2 and 5 → gust_5 = 2.5·gust_2 at every step.
  GustGenerator g2(paper(2.0), 1, 77, 11, 0.0, 0.1);
  GustGenerator g5(paper(5.0), 1, 77, 11, 0.0, 0.1);
  const double h[1] = {800.0};
  Vec2 a[1], b[1];
  double max_speed = 0.0;
  for (int k = 0; k < 5000; ++k) {
    g2.advance(k * 0.1, nullptr, h, a, unused_z);
    g5.advance(k * 0.1, nullptr, h, b, unused_z);
    EXPECT_NEAR(b[0].x(), 2.5 * a[0].x(), 1e-12 * (1.0 + std::abs(b[0].x()))) << k;
    EXPECT_NEAR(b[0].y(), 2.5 * a[0].y(), 1e-12 * (1.0 + std::abs(b[0].y()))) << k;
    max_speed = std::max(max_speed, a[0].norm());
  }
  EXPECT_GT(max_speed, 1.0);  // the series is not trivially zero
}

TEST(Gusts, DrydenGustsScaleExactlyWithSigma_Sec8) {
  // Same property for Dryden above 2000 ft: σ = 2 and 5 → ratio 2.5 at every step.
  GustGenerator g2(dryden(2.0), 1, 77, 11, 0.3, 0.1);
  GustGenerator g5(dryden(5.0), 1, 77, 11, 0.3, 0.1);
  const double h[1] = {3000.0 * kFt};
  Vec2 a[1], b[1];
  for (int k = 0; k < 5000; ++k) {
    g2.advance(k * 0.1, nullptr, h, a, unused_z);
    g5.advance(k * 0.1, nullptr, h, b, unused_z);
    EXPECT_NEAR(b[0].x(), 2.5 * a[0].x(), 1e-12 * (1.0 + std::abs(b[0].x()))) << k;
    EXPECT_NEAR(b[0].y(), 2.5 * a[0].y(), 1e-12 * (1.0 + std::abs(b[0].y()))) << k;
  }
  EXPECT_GT(a[0].norm(), 0.0);
}

TEST(Gusts, SharedFieldEqualIndependentFieldDifferent_Sec8) {
  const double h[3] = {900.0, 900.0, 900.0};
  for (const auto model : {pfmc::GustModelKind::paper, pfmc::GustModelKind::dryden}) {
    GustParams gs = model == pfmc::GustModelKind::paper ? paper(2.0) : dryden(2.0);
    GustParams gi = gs;
    gs.field = pfmc::GustField::shared;
    gi.field = pfmc::GustField::independent;
    GustGenerator shared(gs, 3, 5, 2, 0.0, 0.1);
    GustGenerator indep(gi, 3, 5, 2, 0.0, 0.1);
    Vec2 s[3], d[3];
    int differing = 0;
    for (int k = 0; k < 1000; ++k) {
      shared.advance(k * 0.1, nullptr, h, s, unused_z);
      indep.advance(k * 0.1, nullptr, h, d, unused_z);
      EXPECT_EQ(s[0], s[1]);
      EXPECT_EQ(s[0], s[2]);
      if ((d[0] - d[1]).norm() > 1e-6 && (d[0] - d[2]).norm() > 1e-6 && (d[1] - d[2]).norm() > 1e-6) ++differing;
    }
    EXPECT_GT(s[0].norm(), 0.0);
    EXPECT_EQ(differing, 1000);
  }
}

// Dryden statistics at 3000 ft (L = 1750 ft = 533.4 m, τ = L/V = 533.4/12 = 44.45 s), σ = 2 m/s,
// mean wind toward 0.6 rad (the longitudinal axis), 4·10⁶ steps of 0.1 s (T = 4·10⁵ s ≈ 9000 τ).
//
// Standard errors (all for a correlated stationary Gaussian process with autocorrelation ρ):
//   sample variance:  SE ≈ σ² sqrt(2 ∫ρ²dt / T), ∫_{−∞}^{∞} ρ² dt = τ (longitudinal, ρ = e^{−|t|/τ})
//                     and 0.625 τ (lateral, ρ = e^{−|t|/τ}(1 − |t|/2τ)); → 0.0596 and 0.0471 m²/s².
//   sample mean:      SE ≈ σ sqrt(∫ρ dt / T), ∫ρ = 2τ (long.), τ (lat.) → 0.0298 and 0.0211 m/s.
//   autocorrelation at lag k (Bartlett): Var ≈ (1/T)∫[ρ(t)² + ρ(t+k)ρ(t−k) − 4ρ(k)ρ(t)ρ(t−k)
//                     + 2ρ(t)²ρ(k)²]dt, integrated numerically at k = 44.5 s: SE 0.0081 (long.),
//                     0.0073 (lat.).
// Bounds are 5 standard errors. The seed is fixed, so the test is deterministic.
TEST(Gusts, DrydenVarianceAndAutocorrelationAt3000ft_Sec8) {
  const double sigma = 2.0;
  const double toward = 0.6;
  const double dt = 0.1;
  const int n = 4000000;
  const int lag = 445;  // 44.5 s
  GustGenerator gen(dryden(sigma), 1, 987654321, 42, toward, dt);
  const double h[1] = {3000.0 * kFt};
  const Vec2 axis_u(std::cos(toward), std::sin(toward));
  const Vec2 axis_v(-std::sin(toward), std::cos(toward));
  struct Acc {
    std::vector<double> ring;
    double s = 0, ss = 0, sl = 0, head = 0, tail = 0;
    void add(long k, int lag_steps, long n_total, double x) {
      const double past = k >= lag_steps ? ring[k % lag_steps] : 0.0;
      if (k >= lag_steps) sl += past * x, tail += x;
      if (k < n_total - lag_steps) head += x;
      ring[k % lag_steps] = x;
      s += x;
      ss += x * x;
    }
  };
  Acc u, v;
  u.ring.assign(lag, 0.0);
  v.ring.assign(lag, 0.0);
  Vec2 out[1];
  for (long k = 0; k < n; ++k) {
    gen.advance(static_cast<double>(k) * dt, nullptr, h, out, unused_z);
    u.add(k, lag, n, out[0].dot(axis_u));
    v.add(k, lag, n, out[0].dot(axis_v));
  }
  auto stats = [&](const Acc& a, double& mean, double& var, double& rho) {
    mean = a.s / n;
    var = a.ss / n - mean * mean;
    const double cov = (a.sl - mean * (a.head + a.tail) + (n - lag) * mean * mean) / (n - lag);
    rho = cov / var;
  };
  double mu_u, var_u, rho_u, mu_v, var_v, rho_v;
  stats(u, mu_u, var_u, rho_u);
  stats(v, mu_v, var_v, rho_v);
  // Means 0 ± 5·0.0298, 0 ± 5·0.0211.
  EXPECT_NEAR(mu_u, 0.0, 0.149);
  EXPECT_NEAR(mu_v, 0.0, 0.106);
  // Variances σ² = 4 ± 5·0.0596 = ±0.298, ± 5·0.0471 = ±0.236.
  EXPECT_NEAR(var_u, 4.0, 0.298);
  EXPECT_NEAR(var_v, 4.0, 0.236);
  // Longitudinal ρ(44.5 s) = e^{−44.5/44.45} = 0.36746586, ± 5·0.0081 = ±0.041.
  EXPECT_NEAR(rho_u, 0.36746586, 0.041);
  // Lateral ρ(t) = e^{−x}(1 − x/2), x = 44.5/44.45 = 1.00112486 → 0.36746586·0.49943757 = 0.18352626,
  // ± 5·0.0073 = ±0.037 (so it is clearly not the longitudinal e^{-1}).
  EXPECT_NEAR(rho_v, 0.18352626, 0.037);
  std::printf("dryden: mean %.4f %.4f var %.4f %.4f rho(44.5 s) %.4f %.4f\n", mu_u, mu_v, var_u, var_v, rho_u,
              rho_v);
}
