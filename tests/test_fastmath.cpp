// core/fastmath.hpp against the C library (glibc's sin, cos, atan, atan2 and
// exp are correctly rounded or within an ulp). Errors are counted in units in
// the last place of the reference; the bound each test states is what the
// step loop relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include "core/fastmath.hpp"

namespace {

/// Distance in representable doubles between a and b (same sign assumed; a
/// sign change counts both sides' distance to zero).
double ulps(double a, double b) {
  if (a == b) return 0.0;
  auto key = [](double x) {
    std::int64_t i;
    std::memcpy(&i, &x, sizeof i);
    return i < 0 ? std::numeric_limits<std::int64_t>::min() - i : i;
  };
  return std::fabs(static_cast<double>(key(a) - key(b)));  // subtract as integers: exact
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace

TEST(FastMath, SinCosWithinTwoUlpOverEightPi) {
  double worst_s = 0.0, worst_c = 0.0;
  const int n = 400000;
  for (int k = 0; k <= n; ++k) {
    const double x = -4.0 * kPi + 8.0 * kPi * k / n;
    double s, c;
    pfmc::fm::sincos(x, s, c);
    // Near a zero of the function an ulp is tiny; there the absolute error
    // (reduction error ~1e-27 plus rounding) is the honest measure.
    if (std::fabs(std::sin(x)) > 1e-9) worst_s = std::max(worst_s, ulps(s, std::sin(x)));
    else EXPECT_NEAR(s, std::sin(x), 1e-24) << x;
    if (std::fabs(std::cos(x)) > 1e-9) worst_c = std::max(worst_c, ulps(c, std::cos(x)));
    else EXPECT_NEAR(c, std::cos(x), 1e-24) << x;
  }
  std::printf("fm::sin worst %.0f ulp, fm::cos worst %.0f ulp\n", worst_s, worst_c);
  EXPECT_LE(worst_s, 2.0);
  EXPECT_LE(worst_c, 2.0);
}

TEST(FastMath, SinCosHandValuesAndLargeArguments) {
  EXPECT_EQ(pfmc::fm::sin(0.0), 0.0);
  EXPECT_EQ(pfmc::fm::cos(0.0), 1.0);
  EXPECT_NEAR(pfmc::fm::sin(kPi / 6.0), 0.5, 2.3e-16);
  EXPECT_NEAR(pfmc::fm::cos(kPi / 3.0), 0.5, 2.3e-16);
  EXPECT_NEAR(pfmc::fm::sin(kPi), 1.2246467991473532e-16, 1e-30);  // sin of fl(π)
  // Headings wrap to (−π, π], but the function must stay right far out too.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0e5, 1.0e5);
  double worst = 0.0;
  for (int k = 0; k < 100000; ++k) {
    const double x = u(rng);
    if (std::fabs(std::sin(x)) > 1e-9) worst = std::max(worst, ulps(pfmc::fm::sin(x), std::sin(x)));
  }
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(pfmc::fm::sin(1.0e7), std::sin(1.0e7));  // beyond the reduction: the C library's value
  EXPECT_TRUE(std::isnan(pfmc::fm::sin(std::numeric_limits<double>::quiet_NaN())));
  EXPECT_TRUE(std::isnan(pfmc::fm::cos(std::numeric_limits<double>::infinity())));
}

TEST(FastMath, AtanWithinTwoUlp) {
  double worst = 0.0;
  for (int k = -300000; k <= 300000; ++k) {
    const double x = k * 1e-5;  // [−3, 3] covers all three reduction branches
    worst = std::max(worst, ulps(pfmc::fm::atan(x), std::atan(x)));
  }
  for (double x = 1e-300; x < 1e300; x *= 1.001) {
    worst = std::max(worst, ulps(pfmc::fm::atan(x), std::atan(x)));
    worst = std::max(worst, ulps(pfmc::fm::atan(-x), std::atan(-x)));
  }
  std::printf("fm::atan worst %.0f ulp\n", worst);
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(pfmc::fm::atan(0.0), 0.0);
  EXPECT_NEAR(pfmc::fm::atan(1.0), kPi / 4.0, 1e-16);
  EXPECT_NEAR(pfmc::fm::atan(-1.0 / std::sqrt(3.0)), -kPi / 6.0, 2.3e-16);
  EXPECT_EQ(pfmc::fm::atan(std::numeric_limits<double>::infinity()), std::atan(std::numeric_limits<double>::infinity()));
}

TEST(FastMath, Atan2WithinTwoUlpInEveryQuadrant) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-50.0, 50.0);
  double worst = 0.0;
  for (int k = 0; k < 400000; ++k) {
    const double y = u(rng), x = u(rng);
    worst = std::max(worst, ulps(pfmc::fm::atan2(y, x), std::atan2(y, x)));
  }
  std::printf("fm::atan2 worst %.0f ulp\n", worst);
  EXPECT_LE(worst, 2.0);
  // Hand values in each quadrant and on the diagonals.
  EXPECT_NEAR(pfmc::fm::atan2(1.0, 1.0), kPi / 4.0, 1e-16);
  EXPECT_NEAR(pfmc::fm::atan2(1.0, -1.0), 3.0 * kPi / 4.0, 4e-16);
  EXPECT_NEAR(pfmc::fm::atan2(-1.0, -1.0), -3.0 * kPi / 4.0, 4e-16);
  EXPECT_NEAR(pfmc::fm::atan2(-std::sqrt(3.0), 1.0), -kPi / 3.0, 2e-16);
  // The C library's conventions on the axes, at zero and for NaN.
  const double inf = std::numeric_limits<double>::infinity();
  for (double y : {0.0, -0.0, 1.0, -1.0, inf, -inf})
    for (double x : {0.0, -0.0, 1.0, -1.0, inf, -inf}) EXPECT_EQ(pfmc::fm::atan2(y, x), std::atan2(y, x)) << y << " " << x;
  EXPECT_TRUE(std::isnan(pfmc::fm::atan2(std::numeric_limits<double>::quiet_NaN(), 1.0)));
  // Just below π on the negative x axis: the low part of π is carried.
  EXPECT_EQ(pfmc::fm::atan2(1e-20, -1.0), std::atan2(1e-20, -1.0));
}

TEST(FastMath, ExpWithinTwoUlp) {
  double worst = 0.0;
  for (int k = -707000; k <= 707000; k += 7) {
    const double x = k * 1e-3;
    worst = std::max(worst, ulps(pfmc::fm::exp(x), std::exp(x)));
  }
  for (int k = -100000; k <= 100000; ++k) {  // the repulsion weight's range, finely
    const double x = k * 1e-4;
    worst = std::max(worst, ulps(pfmc::fm::exp(x), std::exp(x)));
  }
  std::printf("fm::exp worst %.0f ulp\n", worst);
  EXPECT_LE(worst, 2.0);
  EXPECT_EQ(pfmc::fm::exp(0.0), 1.0);
  EXPECT_NEAR(pfmc::fm::exp(1.0), 2.718281828459045, 5e-16);
  EXPECT_EQ(pfmc::fm::exp(-800.0), std::exp(-800.0));
  EXPECT_EQ(pfmc::fm::exp(800.0), std::exp(800.0));
  EXPECT_TRUE(std::isnan(pfmc::fm::exp(std::numeric_limits<double>::quiet_NaN())));
}
