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
// Each routine is written once, over core/lane.hpp's number types: the
// scalar code calls it with a double, the step loop's vector stages with a
// register of doubles, and both get the same bits. Branches are selects; the
// rare arguments below go to <cmath> lane by lane. The constants and their
// sources (fdlibm, Cephes) are in core/kernel_constants.hpp. Their authors'
// accuracy claims are theirs; ours are measured in the tests.
//
// Arguments beyond the reduction's range (|x| > 2^20·π/2 for sin/cos, |x| >
// 708 for exp) and non-finite arguments go to <cmath>, so every function is
// total; the step loop never reaches those branches.

#include <cmath>
#include <cstdint>

#include "core/kernel_constants.hpp"
#include "core/lane.hpp"

namespace pfmc::fm {
PFMC_ISA_NAMESPACE {

namespace detail {

using lane::select;

// sin on [−π/4, π/4]: r + r³ (S1 + r² (S2 + …)), fdlibm k_sin.c.
template <class V>
PFMC_LANE_INLINE V kernel_sin(V r) {
  using namespace constants::sin_kernel;
  const V z = r * r;
  const V p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return r + z * r * (S1 + z * p);
}

// cos on [−π/4, π/4]: 1 − r²/2 + r⁴ (C1 + …), fdlibm k_cos.c. Above |r| = 0.3
// the subtraction 1 − r²/2 loses a bit; fdlibm splits off a representable
// part qx of r²/2 first so that 1 − qx is exact: |r|/4 cut to its high word,
// or 0.28125 above 0.78125.
template <class V>
PFMC_LANE_INLINE V kernel_cos(V r) {
  using namespace constants::cos_kernel;
  using Bits = typename lane::Traits<V>::bits;
  const V z = r * r;
  const V p = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const V ar = lane::abs(r);
  return lane::choose(
      ar < 0.3, [&] { return V(1.0 - (0.5 * z - p)); },
      [&] {
        const Bits hi = ((lane::as_bits(ar) >> 32) - (Bits{} + 0x00200000u)) << 32;
        const V qx = select(ar > 0.78125, lane::splat<V>(0.28125), lane::from_bits(hi));
        return V((1.0 - qx) - ((0.5 * z - qx) - p));
      });
}

}  // namespace detail

/// sin x and cos x [x in rad] together.
template <class V>
PFMC_LANE_INLINE void sincos(V x, V& s, V& c) {
  using namespace constants::pio2;
  using detail::select;
  using Bits = typename lane::Traits<V>::bits;
  const V ax = lane::abs(x);
  const auto small = ax <= kPio4;  // every flight-path angle: no reduction
  Bits kbits;
  const V kd = lane::trunc_small(x * kInvPio2 + select(x < 0.0, lane::splat<V>(-0.5), lane::splat<V>(0.5)), kbits);
  const V r = lane::choose(small, [&] { return x; }, [&] { return V(((x - kd * kPio2_1) - kd * kPio2_2) - kd * kPio2_3); });
  const Bits q = select(small, Bits{}, kbits & (Bits{} + 3));  // the quadrant
  const V sr = detail::kernel_sin(r), cr = detail::kernel_cos(r);
  const auto swap = (q & (Bits{} + 1)) != Bits{};
  const V s0 = select(swap, cr, sr), c0 = select(swap, sr, cr);
  s = select((q & (Bits{} + 2)) != Bits{}, -s0, s0);
  c = select((q == (Bits{} + 1)) | (q == (Bits{} + 2)), -c0, c0);
  if (const unsigned out = lane::mask_bits(!(ax < kMaxReduced))) [[unlikely]] {  // also NaN and ±inf
    s = lane::per_lane(out, s, x, [](double a) { return std::sin(a); });
    c = lane::per_lane(out, c, x, [](double a) { return std::cos(a); });
  }
}

template <class V>
PFMC_LANE_INLINE V sin(V x) {
  V s, c;
  sincos(x, s, c);
  return s;
}

template <class V>
PFMC_LANE_INLINE V cos(V x) {
  V s, c;
  sincos(x, s, c);
  return c;
}

/// atan x [rad], in [−π/2, π/2].
template <class V>
PFMC_LANE_INLINE V atan(V x) {
  using namespace constants::atan_rational;
  using detail::select;
  const V t0 = lane::abs(x);
  const auto big = t0 > kT3P8;
  const auto mid = (!big) & (t0 > 0.66);
  const V t = lane::choose(
      big, [&] { return V(-1.0 / t0); },
      [&] { return lane::choose(mid, [&] { return V((t0 - 1.0) / (t0 + 1.0)); }, [&] { return t0; }); });
  const V base = select(big, lane::splat<V>(kPio2), select(mid, lane::splat<V>(kPio4), V{}));
  const V extra = select(big, lane::splat<V>(kMoreBits), select(mid, lane::splat<V>(0.5 * kMoreBits), V{}));
  const V z = t * t;
  const V p = (((P0 * z + P1) * z + P2) * z + P3) * z + P4;
  const V q = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4;
  const V y = base + (t + t * z * (p / q) + extra);
  return select(x != x, x, select(x < 0.0, -y, y));
}

/// atan2(y, x) [rad], in (−π, π], with the C library's result for zeros, infinities and NaN.
template <class V>
PFMC_LANE_INLINE V atan2(V y, V x) {
  using namespace constants::atan2_quadrants;
  using detail::select;
  const V ax = lane::abs(x), ay = lane::abs(y);
  const auto flat = ay <= ax;
  const V a = atan(select(flat, y, x) / select(flat, x, y));
  // Second and third quadrant: π ± a with the low part of π carried.
  const V r_flat = select(x > 0.0, a, select(y >= 0.0, kPi + (a + kPiLo), -kPi + (a - kPiLo)));
  const V r_steep = select(y > 0.0, kPio2 - a, -kPio2 - a);
  const V r = select(flat, r_flat, r_steep);
  if (const unsigned special = lane::mask_bits(!((ax > 0.0) & (ay > 0.0) & (ax < 1e300) & (ay < 1e300)))) [[unlikely]] {
    double ys[lane::kWidthOf<V>], xs[lane::kWidthOf<V>], rs[lane::kWidthOf<V>];
    __builtin_memcpy(ys, &y, sizeof y);
    __builtin_memcpy(xs, &x, sizeof x);
    __builtin_memcpy(rs, &r, sizeof r);
    lane::for_each_lane(special, [&](int l) { rs[l] = std::atan2(ys[l], xs[l]); });
    V out;
    __builtin_memcpy(&out, rs, sizeof out);
    return out;
  }
  return r;
}

/// e^x.
template <class V>
PFMC_LANE_INLINE V exp(V x) {
  using namespace constants::exp_reduction;
  using detail::select;
  using Bits = typename lane::Traits<V>::bits;
  Bits kbits;
  const V kd = lane::trunc_small(x * kInvLn2 + select(x < 0.0, lane::splat<V>(-0.5), lane::splat<V>(0.5)), kbits);
  const V hi = x - kd * kLn2Hi, lo = kd * kLn2Lo;
  const V r = hi - lo;
  const V z = r * r;
  const V c = r - z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5))));
  const V er = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
  // 2^k by adding k to the exponent field (|k| ≤ 1022 here: the result stays normal).
  const V res = lane::from_bits(lane::as_bits(er) + (kbits << 52));
  if (const unsigned out = lane::mask_bits(!(lane::abs(x) < kMaxArgument))) [[unlikely]]  // also NaN and ±inf
    return lane::per_lane(out, res, x, [](double a) { return std::exp(a); });
  return res;
}

}  // PFMC_ISA_NAMESPACE
}  // namespace pfmc::fm
