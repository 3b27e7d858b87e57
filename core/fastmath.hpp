#pragma once
// Elementary functions for the step loop: sin/cos, atan, atan2 and exp in
// plain double arithmetic, inlined, within 1–2 ulp of the correctly rounded
// value (pinned by tests/test_fastmath.cpp against the C library).
//
// Why not <cmath>: glibc's versions are correctly rounded but cost 60–150
// instructions a call and sit behind a PLT jump; the step loop calls four of
// them per parafoil-step, which was a quarter of a run's time. These take
// 20–40. They also make the numbers independent of the C library's version:
// the same source and compiler flags give the same bits on any x86-64 Linux.
// No FMA is used (the project builds without -march), so the compiler cannot
// contract them differently from one build to the next.
//
// The constants and their sources (fdlibm, Cephes) are in
// core/kernel_constants.hpp, shared with the SIMD versions in core/simd.hpp.
// Their authors' accuracy claims are theirs; ours are measured in the tests.
//
// Arguments beyond the reduction's range (|x| > 2^20·π/2 for sin/cos, |x| >
// 708 for exp) and non-finite arguments go to <cmath>, so every function is
// total; the step loop never reaches those branches.

#include <cmath>
#include <cstdint>

#include "core/kernel_constants.hpp"

namespace pfmc::fm {

namespace detail {

// sin on [−π/4, π/4]: r + r³ (S1 + r² (S2 + …)), fdlibm k_sin.c.
inline double kernel_sin(double r) {
  using namespace constants::sin_kernel;
  const double z = r * r;
  const double p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return r + z * r * (S1 + z * p);
}

// cos on [−π/4, π/4]: 1 − r²/2 + r⁴ (C1 + …), fdlibm k_cos.c. Above |r| = 0.3
// the subtraction 1 − r²/2 loses a bit; fdlibm splits off a representable
// part qx of r²/2 first so that 1 − qx is exact.
inline double kernel_cos(double r) {
  using namespace constants::cos_kernel;
  const double z = r * r;
  const double p = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double ar = std::fabs(r);
  if (ar < 0.3) return 1.0 - (0.5 * z - p);
  // qx = |r|/4 cut to its high word (so 1 − qx is exact), or 0.28125 above 0.78125.
  double qx;
  if (ar > 0.78125) {
    qx = 0.28125;
  } else {
    std::uint64_t bits;
    __builtin_memcpy(&bits, &ar, sizeof bits);
    bits = ((bits >> 32) - 0x00200000u) << 32;
    __builtin_memcpy(&qx, &bits, sizeof qx);
  }
  return (1.0 - qx) - ((0.5 * z - qx) - p);
}

}  // namespace detail

/// sin x and cos x [x in rad] together.
inline void sincos(double x, double& s, double& c) {
  using namespace constants::pio2;
  if (std::fabs(x) <= kPio4) {  // |x| ≤ π/4 (every flight-path angle): no reduction
    s = detail::kernel_sin(x);
    c = detail::kernel_cos(x);
    return;
  }
  if (!(std::fabs(x) < kMaxReduced)) {  // also NaN and ±inf
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double kd = static_cast<double>(static_cast<std::int64_t>(x * kInvPio2 + (x < 0.0 ? -0.5 : 0.5)));
  const double r = ((x - kd * kPio2_1) - kd * kPio2_2) - kd * kPio2_3;
  const double sr = detail::kernel_sin(r), cr = detail::kernel_cos(r);
  switch (static_cast<std::int64_t>(kd) & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

inline double sin(double x) {
  double s, c;
  sincos(x, s, c);
  return s;
}

inline double cos(double x) {
  double s, c;
  sincos(x, s, c);
  return c;
}

/// atan x [rad], in [−π/2, π/2].
inline double atan(double x) {
  using namespace constants::atan_rational;
  if (std::isnan(x)) return x;
  const bool neg = x < 0.0;
  double t = std::fabs(x), base = 0.0, extra = 0.0;
  if (t > kT3P8) {
    base = kPio2;
    extra = kMoreBits;
    t = -1.0 / t;
  } else if (t > 0.66) {
    base = kPio4;
    extra = 0.5 * kMoreBits;
    t = (t - 1.0) / (t + 1.0);
  }
  const double z = t * t;
  const double p = (((P0 * z + P1) * z + P2) * z + P3) * z + P4;
  const double q = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4;
  const double y = base + (t + t * z * (p / q) + extra);
  return neg ? -y : y;
}

/// atan2(y, x) [rad], in (−π, π], with the C library's result for zeros, infinities and NaN.
inline double atan2(double y, double x) {
  using namespace constants::atan2_quadrants;
  const double ax = std::fabs(x), ay = std::fabs(y);
  if (!(ax > 0.0 && ay > 0.0 && ax < 1e300 && ay < 1e300)) return std::atan2(y, x);
  if (ay <= ax) {
    const double a = atan(y / x);
    if (x > 0.0) return a;
    // Second and third quadrant: π ± a with the low part of π carried.
    return y >= 0.0 ? kPi + (a + kPiLo) : -kPi + (a - kPiLo);
  }
  const double a = atan(x / y);
  return y > 0.0 ? kPio2 - a : -kPio2 - a;
}

/// e^x.
inline double exp(double x) {
  using namespace constants::exp_reduction;
  if (!(std::fabs(x) < kMaxArgument)) return std::exp(x);  // also NaN and ±inf
  const std::int64_t k = static_cast<std::int64_t>(x * kInvLn2 + (x < 0.0 ? -0.5 : 0.5));
  const double kd = static_cast<double>(k);
  const double hi = x - kd * kLn2Hi, lo = kd * kLn2Lo;
  const double r = hi - lo;
  const double z = r * r;
  const double c = r - z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5))));
  const double er = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
  // 2^k by adding k to the exponent field; |k| ≤ 1022 here so the result stays normal.
  std::uint64_t bits;
  __builtin_memcpy(&bits, &er, sizeof bits);
  bits += static_cast<std::uint64_t>(k) << 52;
  double out;
  __builtin_memcpy(&out, &bits, sizeof out);
  return out;
}

}  // namespace pfmc::fm
