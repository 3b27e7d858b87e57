// The correlated gust field (docs/model.md §9): one run's frozen, isotropic
// Dryden turbulence as random Fourier modes. The Dryden closed forms it has to
// reproduce over realisations (σ = 1, L the length scale, r the separation):
//   longitudinal correlation f(r) = e^{−r/L}, transverse g(r) = (1 − r/2L) e^{−r/L},
// the Fourier pairs of MIL-F-8785C's Φ_u and Φ_v, less the eddies shorter than
// λ_min that pfmc leaves out. For the truncated spectrum the expected
// covariances are integrals over E(k) = (8/π) L (kL)⁴/(1 + (kL)²)³ (isotropic
// kinematics):
//   f(r) = ∫ E(k) 2 (sin x/x³ − cos x/x²) dk,   x = kr,
//   g(r) = ∫ E(k) (sin x/x − sin x/x³ + cos x/x²) dk,
// each computed here by quadrature and checked against the closed forms too.
// Estimates pool 16 base points 3 km apart in each of 1000 realisations; with
// 16000 nearly independent products a correlation has a standard error of
// about 0.01, and the tolerances below are 4–5 of them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/lanes.hpp"
#include "core/random.hpp"
#include "core/step.hpp"
#include "core/wind.hpp"
#include "montecarlo/config.hpp"

namespace {

using pfmc::CorrelatedField;
using pfmc::GustParams;
using pfmc::Vec3;

constexpr double kPi = 3.14159265358979323846;
constexpr int kRealisations = 1000;
constexpr int kBases = 16;

GustParams field_params(double eddy_speed_mps = 0.0) {
  GustParams g;
  g.model = pfmc::GustModelKind::dryden;
  g.field = pfmc::GustField::correlated;
  g.field_eddy_speed_mps = eddy_speed_mps;
  return g;  // 32 modes, L = 533.4 m, λ_min = 50 m
}

CorrelatedField realisation(const GustParams& g, int r) {
  pfmc::Engine e = pfmc::make_engine(20261222, static_cast<std::uint64_t>(r), pfmc::StreamTag::gusts, 0);
  return CorrelatedField(g, e);
}

struct Sample {
  double u, v, w;
};

Sample at(const CorrelatedField& f, const Vec3& p, double t_s = 0.0) {
  Sample s;
  f.sample(pfmc::lanes::kernels(pfmc::lanes::widest_isa()), t_s, 1, &p.x(), &p.y(), &p.z(), &s.u, &s.v, &s.w);
  return s;
}

Vec3 base_point(int b) { return Vec3(3000.0 * (b % 4), 3000.0 * (b / 4), 1500.0); }

/// ∫_0^{k_max} E(k) h(k) dk for unit σ, by the midpoint rule in θ = atan(kL)
/// (E(k) dk = (16/3π)·(3/2) sin⁴θ dθ: smooth, no tail to cut).
template <class H>
double spectrum_integral(double L, double lambda_min, H&& h) {
  const double th_max = std::atan(2.0 * kPi / lambda_min * L);
  const int n = 200000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double th = (i + 0.5) / n * th_max;
    const double s = std::sin(th);
    sum += 16.0 / (3.0 * kPi) * 1.5 * s * s * s * s * h(std::tan(th) / L);
  }
  return sum * th_max / n;
}

double f_expected(double r, const GustParams& g) {
  return spectrum_integral(g.field_length_m, g.field_min_wavelength_m, [&](double k) {
           const double x = k * r;
           return 2.0 * (std::sin(x) / (x * x * x) - std::cos(x) / (x * x));
         });
}

double g_expected(double r, const GustParams& g) {
  return spectrum_integral(g.field_length_m, g.field_min_wavelength_m, [&](double k) {
           const double x = k * r;
           return std::sin(x) / x - std::sin(x) / (x * x * x) + std::cos(x) / (x * x);
         });
}

}  // namespace

TEST(GustField, KeptShareOfTheSpectrumMatchesTheClosedForm_Sec8) {
  // θ = atan(2π·533.4/50) = 1.5558785224495624;
  // (16/3π)(3θ/8 − sin 2θ/4 + sin 4θ/32) = 0.9746785056337259 (python): 2.5 % of σ² left out.
  const double share = pfmc::dryden_spectrum_fraction(2.0 * kPi / 50.0, 533.4);
  EXPECT_NEAR(share, 0.9746785056337259, 1e-12);
  EXPECT_NEAR(pfmc::dryden_spectrum_fraction(1e12, 533.4), 1.0, 1e-9) << "the whole spectrum integrates to σ²";
  EXPECT_NEAR(realisation(field_params(), 0).variance(), share, 1e-12);
  // The quadrature of E(k) agrees: ∫E dk = (3/2)·share.
  const GustParams g = field_params();
  EXPECT_NEAR(spectrum_integral(g.field_length_m, g.field_min_wavelength_m, [](double) { return 1.0; }), 1.5 * share, 1e-9);
}

TEST(GustField, ExpectedCorrelationsAreDrydensLessTheShortEddies_Sec8) {
  // The quadratures reproduce the closed forms: the eddies under 50 m that
  // are left out take 2.5 % of the variance at r = 0 but are decorrelated
  // already 50 m apart, so from there on the covariance is Dryden's.
  const GustParams g = field_params();
  const double L = g.field_length_m;
  for (double r : {266.7, 533.4, 1066.8}) {
    EXPECT_NEAR(f_expected(r, g), std::exp(-r / L), 0.01) << r;
    EXPECT_NEAR(g_expected(r, g), (1.0 - r / (2.0 * L)) * std::exp(-r / L), 0.01) << r;
  }
  EXPECT_NEAR(f_expected(50.0, g), std::exp(-50.0 / L), 0.002);
  EXPECT_NEAR(g_expected(50.0, g), (1.0 - 25.0 / L) * std::exp(-50.0 / L), 0.002);
  const double share = pfmc::dryden_spectrum_fraction(2.0 * kPi / g.field_min_wavelength_m, L);
  EXPECT_NEAR(f_expected(1e-3, g), share, 1e-6) << "at r → 0 the covariance is the variance kept";
}

TEST(GustField, VarianceOverRealisationsIsTheKeptShareOfSigmaSquared_Sec8) {
  const GustParams g = field_params();
  double su = 0.0, sv = 0.0, sw = 0.0, mean_u = 0.0;
  int n = 0;
  for (int r = 0; r < kRealisations; ++r) {
    const CorrelatedField f = realisation(g, r);
    for (int b = 0; b < kBases; ++b) {
      const Sample s = at(f, base_point(b));
      su += s.u * s.u;
      sv += s.v * s.v;
      sw += s.w * s.w;
      mean_u += s.u;
      ++n;
    }
  }
  const double share = pfmc::dryden_spectrum_fraction(2.0 * kPi / g.field_min_wavelength_m, g.field_length_m);
  // Standard error of a mean square of a unit normal over 16000 draws: √(2/16000) = 0.011.
  for (double m : {su / n, sv / n, sw / n}) EXPECT_NEAR(m / share, 1.0, 0.05);
  EXPECT_NEAR(mean_u / n, 0.0, 0.04);
}

TEST(GustField, CorrelationBetweenTwoPointsMatchesDryden_Sec8) {
  // Separation along x: u is the longitudinal component, v and w transverse.
  const GustParams g = field_params();
  for (double r : {50.0, 200.0, 533.4, 1000.0}) {
    double uu = 0.0, vv = 0.0, ww = 0.0;
    int n = 0;
    for (int k = 0; k < kRealisations; ++k) {
      const CorrelatedField f = realisation(g, k);
      for (int b = 0; b < kBases; ++b) {
        const Vec3 p = base_point(b);
        const Sample a = at(f, p), c = at(f, p + Vec3(r, 0.0, 0.0));
        uu += a.u * c.u;
        vv += a.v * c.v;
        ww += a.w * c.w;
        ++n;
      }
    }
    const double fl = uu / n, tr_v = vv / n, tr_w = ww / n;
    std::printf("r = %6.1f m: longitudinal %.4f (expected %.4f), transverse v %.4f w %.4f (expected %.4f)\n", r, fl,
                f_expected(r, g), tr_v, tr_w, g_expected(r, g));
    EXPECT_NEAR(fl, f_expected(r, g), 0.05) << "longitudinal at r = " << r;
    EXPECT_NEAR(tr_v, g_expected(r, g), 0.05) << "transverse (v) at r = " << r;
    EXPECT_NEAR(tr_w, g_expected(r, g), 0.05) << "transverse (w) at r = " << r;
  }
}

TEST(GustField, APointFlyingThroughTheFieldSeesTheDrydenSpectrum_Sec8) {
  // Flying at V through a frozen field, the gust at lag τ is the field at
  // separation Vτ along the path: its autocorrelation is f(Vτ) for the
  // component along the path and g(Vτ) across it, and those are the inverse
  // transforms of Φ_u(Ω) = σ²(2L/π)/(1 + (LΩ)²) and Φ_v = σ²(L/π)(1 + 3(LΩ)²)/(1 + (LΩ)²)²
  // with Ω = ω/V. The lag-Vτ products are taken every 10 s along a 1200 s
  // series in each realisation (neighbouring ones overlap: the standard error
  // is about 0.015 here, so 0.06 is 4 of them).
  const GustParams g = field_params();
  const double v_mps = 12.0, dt = 1.0;
  const int lags[] = {5, 20, 45, 90};  // Vτ = 60, 240, 540, 1080 m
  double along[4] = {}, across[4] = {};
  int n = 0;
  for (int k = 0; k < kRealisations; ++k) {
    const CorrelatedField f = realisation(g, k);
    std::vector<Sample> series;
    for (int s = 0; s < 1200; ++s) series.push_back(at(f, Vec3(v_mps * dt * s, 0.0, 1500.0)));
    for (int s = 0; s + 90 < 1200; s += 10) {
      for (int l = 0; l < 4; ++l) {
        along[l] += series[s].u * series[s + lags[l]].u;
        across[l] += series[s].v * series[s + lags[l]].v;
      }
      ++n;
    }
  }
  for (int l = 0; l < 4; ++l) {
    const double r = v_mps * dt * lags[l];
    std::printf("lag %2d s (%5.0f m): along %.4f (expected %.4f), across %.4f (expected %.4f)\n", lags[l], r,
                along[l] / n, f_expected(r, g), across[l] / n, g_expected(r, g));
    EXPECT_NEAR(along[l] / n, f_expected(r, g), 0.06) << "along the path, lag " << lags[l] << " s";
    EXPECT_NEAR(across[l] / n, g_expected(r, g), 0.06) << "across the path, lag " << lags[l] << " s";
  }
}

TEST(GustField, EddiesDecorrelateAtTheirSweepRate_Sec8) {
  // Random sweeping: mode k changes at ω = U_e k ν, ν ~ N(0, 1), so at a point
  // fixed in the moving air the correlation at lag τ is
  // ∫ E(k) (2/3) e^{−(U_e k τ)²/2} dk / share (one component).
  const GustParams g = field_params(1.6);
  for (double tau : {60.0, 300.0}) {
    double uu = 0.0;
    int n = 0;
    for (int k = 0; k < kRealisations; ++k) {
      const CorrelatedField f = realisation(g, k);
      for (int b = 0; b < kBases; ++b) {
        uu += at(f, base_point(b), 0.0).u * at(f, base_point(b), tau).u;
        ++n;
      }
    }
    const double expected = spectrum_integral(g.field_length_m, g.field_min_wavelength_m, [&](double k) {
                              return (2.0 / 3.0) * std::exp(-0.5 * (1.6 * k * tau) * (1.6 * k * tau));
                            });
    std::printf("lag %.0f s at a point of the air: %.4f (expected %.4f)\n", tau, uu / n, expected);
    EXPECT_NEAR(uu / n, expected, 0.05) << "lag " << tau << " s";
    EXPECT_LT(expected, 0.9) << "the lag is long enough to show the decay";
  }
  // Frozen (U_e = 0): the same point of the moving air keeps its gust.
  const CorrelatedField frozen = realisation(field_params(0.0), 3);
  const Sample a = at(frozen, base_point(0), 0.0), b = at(frozen, base_point(0), 500.0);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.w, b.w);
}

TEST(GustField, EveryInstructionSetGivesTheSameBits_Sec8) {
  const CorrelatedField f = realisation(field_params(1.6), 11);
  for (pfmc::lanes::Isa isa : {pfmc::lanes::Isa::avx2, pfmc::lanes::Isa::avx512}) {
    const pfmc::lanes::Kernels* k = pfmc::lanes::kernels_for(isa);
    if (!k) continue;
    for (int i = 0; i < 50; ++i) {
      const double x = 137.0 * i - 3000.0, y = 71.0 * i, z = 20.0 * i, t = 3.3 * i;
      Sample a, b;
      f.sample(pfmc::lanes::kernels(pfmc::lanes::Isa::generic), t, 1, &x, &y, &z, &a.u, &a.v, &a.w);
      f.sample(*k, t, 1, &x, &y, &z, &b.u, &b.v, &b.w);
      EXPECT_EQ(a.u, b.u) << pfmc::lanes::isa_name(isa);
      EXPECT_EQ(a.v, b.v);
      EXPECT_EQ(a.w, b.w);
    }
  }
}

TEST(GustField, TheGeneratorFeelsTheFieldOneIntervalLateAndScaledByHeight_Sec8) {
  // Above 2000 ft every component has σ = sigma_high; the gust felt at step k
  // is the field sampled at the last two whole seconds, linearly between.
  GustParams g = field_params(1.6);
  pfmc::apply_gust_level(g, "strong");
  const double dt = 0.1;
  const pfmc::Vec2 advect(3.0, -1.0);
  pfmc::GustGenerator gen(g, 2, 20261222, 5, 0.0, dt, advect, &pfmc::lanes::kernels(pfmc::lanes::Isa::generic));
  const CorrelatedField f = realisation(g, 5);
  auto pos = [](int i, int k) { return Vec3(12.0 * 0.1 * k + 100.0 * i, 40.0 * i, 1500.0 - 0.4 * k); };
  std::vector<Sample> samples[2];
  for (int k = 0; k < 60; ++k) {
    const Vec3 p[2] = {pos(0, k), pos(1, k)};
    const double h[2] = {p[0].z(), p[1].z()};
    pfmc::Vec2 out[2];
    double out_z[2];
    gen.advance(k * dt, p, h, out, out_z);
    for (int i = 0; i < 2; ++i) {
      if (k % 10 == 0) {
        const Vec3 q = p[i] - Vec3(advect.x() * k * dt, advect.y() * k * dt, 0.0);
        samples[i].push_back(at(f, q, k * dt));
      }
      const int j = k / 10;
      const Sample& a = samples[i][j > 0 ? j - 1 : 0];
      const Sample& b = samples[i][j];
      const double w = (k % 10) / 10.0;
      EXPECT_NEAR(out[i].x(), 4.0 * (a.u + w * (b.u - a.u)), 1e-12) << k;
      EXPECT_NEAR(out[i].y(), 4.0 * (a.v + w * (b.v - a.v)), 1e-12) << k;
      EXPECT_NEAR(out_z[i], 4.0 * (a.w + w * (b.w - a.w)), 1e-12) << k;
    }
  }
}

TEST(GustField, EveryGainSettingAndLevelOfARunFliesTheSameField_Sec8) {
  // Common random numbers: the field depends on (seed, run) alone. Two gain
  // settings compile to the same modes; mild and strong differ by 1.6/4.0 aloft.
  pfmc::Scenario a = pfmc::load_scenario(PFMC_SOURCE_DIR "/configs/paper.json");
  a.gusts.model = pfmc::GustModelKind::dryden;
  a.gusts.field = pfmc::GustField::correlated;
  pfmc::apply_gust_level(a.gusts, "strong");
  pfmc::Scenario b = a;
  b.svv.omega_mps *= 2.0;
  b.formation.k_v_s *= 0.5;
  pfmc::Scenario c = a;
  pfmc::apply_gust_level(c.gusts, "mild");
  const pfmc::RunInputs in = pfmc::nominal_inputs(a, 42);
  const pfmc::Model ma = pfmc::compile_model(a, in), mb = pfmc::compile_model(b, in), mc = pfmc::compile_model(c, in);
  const pfmc::State sa = pfmc::initial_state(ma), sb = pfmc::initial_state(mb), sc = pfmc::initial_state(mc);
  ASSERT_EQ(sa.gusts.field().modes(), 32);
  for (int i = 0; i < 20; ++i) {
    const Vec3 p(250.0 * i, -90.0 * i, 1800.0);
    const Sample x = at(sa.gusts.field(), p, 7.0 * i), y = at(sb.gusts.field(), p, 7.0 * i),
                 z = at(sc.gusts.field(), p, 7.0 * i);
    EXPECT_EQ(x.u, y.u);
    EXPECT_EQ(x.v, y.v);
    EXPECT_EQ(x.w, y.w);
    EXPECT_EQ(x.u, z.u) << "the unit field is the same at every level; only σ scales it";
  }
  // Another run index is another field.
  const pfmc::RunInputs in2 = pfmc::nominal_inputs(a, 43);
  const pfmc::Model m2 = pfmc::compile_model(a, in2);
  const pfmc::State s2 = pfmc::initial_state(m2);
  EXPECT_NE(at(s2.gusts.field(), Vec3(0.0, 0.0, 1800.0)).u, at(sa.gusts.field(), Vec3(0.0, 0.0, 1800.0)).u);
}

TEST(GustField, TheLowFieldsShareGivesTheIntegralScaleOfTheHeight_Sec8) {
  // b² L_low + (1 − b²) L_high = L, clamped: L_high = 533.4 m, L_low = 100 m.
  EXPECT_EQ(pfmc::low_field_share(533.4, 533.4, 100.0), 0.0);
  EXPECT_EQ(pfmc::low_field_share(600.0, 533.4, 100.0), 0.0);
  EXPECT_EQ(pfmc::low_field_share(100.0, 533.4, 100.0), 1.0);
  EXPECT_EQ(pfmc::low_field_share(30.0, 533.4, 100.0), 1.0);
  // L_u at 100 m (328.084 ft): 328.084/(0.177 + 0.000823·328.084)^1.2 ft = 262.794 m;
  // b² = (533.4 − 262.794)/433.4 = 0.6243790097692702 (python).
  const double b2 = pfmc::low_field_share(262.7941371659983, 533.4, 100.0);
  EXPECT_NEAR(b2, 0.6243790097692702, 1e-12);
  EXPECT_NEAR(b2 * 100.0 + (1.0 - b2) * 533.4, 262.7941371659983, 1e-9);
}

TEST(GustField, BelowTwoThousandFeetTheGustBlendsTheLowField_Sec8) {
  // At 100 m above the base, strong: σ_u = 0.1·W20/k^0.4 with W20 = 45 kt,
  // k = 0.44701312335958; σ_w = 0.1·W20 = 2.3149980 m/s. The horizontal gust
  // is σ_u (√(1 − b²) U_high + b U_low) with b² = 0.6243790097692702 (L_u =
  // 262.8 m); the vertical has L_w = h = 100 m = L_low: the low field alone.
  GustParams g = field_params(1.6);
  pfmc::apply_gust_level(g, "strong");
  pfmc::GustGenerator gen(g, 1, 20261222, 8, 0.0, 0.1, pfmc::Vec2::Zero(), &pfmc::lanes::kernels(pfmc::lanes::Isa::generic));
  const CorrelatedField high = realisation(g, 8);
  GustParams low_p = g;
  low_p.field_length_m = g.field_low_length_m;
  pfmc::Engine e = pfmc::make_engine(20261222, 8, pfmc::StreamTag::gusts, 1);
  const CorrelatedField low(low_p, e);
  const Vec3 p(500.0, -200.0, 100.0);
  const double h = 100.0;
  pfmc::Vec2 out;
  double out_z;
  gen.advance(0.0, &p, &h, &out, &out_z);
  const Sample a = at(high, p), b = at(low, p);
  const double k = 0.44701312335958, sw = 0.1 * 45.0 * 0.514444, su = sw / std::pow(k, 0.4);
  const double b2 = 0.6243790097692702;
  EXPECT_NEAR(out.x(), su * (std::sqrt(1.0 - b2) * a.u + std::sqrt(b2) * b.u), 1e-9);
  EXPECT_NEAR(out.y(), su * (std::sqrt(1.0 - b2) * a.v + std::sqrt(b2) * b.v), 1e-9);
  EXPECT_NEAR(out_z, sw * b.w, 1e-9);
  // The low field is a field of its own: its variance is its own kept share.
  EXPECT_NEAR(low.variance(), pfmc::dryden_spectrum_fraction(2.0 * kPi / 50.0, 100.0), 1e-12);
  EXPECT_LT(low.variance(), 0.9);
}
