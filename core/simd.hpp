#pragma once
// A register of doubles at a time (8 or 4), for core/lanes_kernels.cpp only. One lane is one
// parafoil; every function here does, lane by lane, exactly the IEEE
// operations of its scalar counterpart in the same order (fastmath.hpp,
// std::min/max/clamp), so a lane's bits equal the scalar code's. Branches
// become selects: both sides are computed and the lane takes the one the
// scalar code would have taken. Rare branches that leave the fast path
// (arguments out of range, NaN) are finished lane by lane with the scalar code.
//
// The types are GCC vector extensions of the translation unit's native width
// (a zmm or ymm register). This
// header is included by the kernel translation units alone, which are built
// once per instruction set; everything in it has internal linkage so that
// no inline function compiled for AVX-512 can be shared with baseline code.

#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/kernel_constants.hpp"

#include <immintrin.h>

#define PFMC_SIMD_INLINE static inline __attribute__((always_inline))

namespace pfmc::simd {
namespace {

namespace constants = pfmc::fm::constants;

// The native width: one register. (Wider GCC vectors on a narrower set are
// lowered lane by lane in places, several times slower than scalar code.)
#if defined(__AVX512F__)
constexpr int kLanes = 8;
#elif defined(__AVX2__)
constexpr int kLanes = 4;
#else
#error "core/simd.hpp is for the AVX2 and AVX-512 builds; the generic build is scalar (core/lanes_scalar.cpp)"
#endif
using vd = double __attribute__((vector_size(8 * kLanes)));
using vl = std::int64_t __attribute__((vector_size(8 * kLanes)));  ///< lane masks: −1 true, 0 false

PFMC_SIMD_INLINE vd load(const double* p) {
  vd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
PFMC_SIMD_INLINE void store(double* p, vd v) { std::memcpy(p, &v, sizeof v); }
PFMC_SIMD_INLINE vd splat(double x) { return vd{} + x; }
PFMC_SIMD_INLINE vd select(vl m, vd a, vd b) { return m ? a : b; }
PFMC_SIMD_INLINE vl as_bits(vd x) { return __builtin_bit_cast(vl, x); }
PFMC_SIMD_INLINE vd as_double(vl x) { return __builtin_bit_cast(vd, x); }

// std::min(a, b) is b < a ? b : a, std::max(a, b) is a < b ? b : a, and
// libstdc++'s std::clamp(v, lo, hi) is std::min(std::max(v, lo), hi); the
// NaN behaviour (and the result for hi < lo) follows from the same comparisons.
PFMC_SIMD_INLINE vd min(vd a, vd b) { return b < a ? b : a; }
PFMC_SIMD_INLINE vd max(vd a, vd b) { return a < b ? b : a; }
PFMC_SIMD_INLINE vd clamp(vd v, vd lo, vd hi) { return min(max(v, lo), hi); }
PFMC_SIMD_INLINE vd abs(vd x) { return as_double(as_bits(x) & INT64_MAX); }

/// Bit l set where lane l of m is true. (Lanes are never read by subscript in
/// the hot paths: a subscripted vector lives on the stack, and every use of it
/// then goes through memory.)
PFMC_SIMD_INLINE unsigned mask_bits(vl m) {
#if defined(__AVX512F__)
  const __m512i v = __builtin_bit_cast(__m512i, m);
  return _mm512_test_epi64_mask(v, v);
#else
  return static_cast<unsigned>(_mm256_movemask_pd(__builtin_bit_cast(__m256d, m)));
#endif
}
PFMC_SIMD_INLINE bool any(vl m) { return mask_bits(m) != 0; }

/// Calls f(l) for each set bit l, lowest first.
template <class F>
PFMC_SIMD_INLINE void for_each_lane(unsigned bits, F&& f) {
  for (; bits != 0; bits &= bits - 1) f(__builtin_ctz(bits));
}

PFMC_SIMD_INLINE vd sqrt(vd x) {
#if defined(__AVX512F__)
  // maskz with every lane on: _mm512_sqrt_pd itself trips a GCC 12 false "uninitialised" warning.
  return __builtin_bit_cast(vd, _mm512_maskz_sqrt_pd(0xFF, __builtin_bit_cast(__m512d, x)));
#else
  return __builtin_bit_cast(vd, _mm256_sqrt_pd(__builtin_bit_cast(__m256d, x)));
#endif
}

/// The scalar code's static_cast<int64_t>(y) as a double, for |y| < 2^51:
/// round to nearest by the 1.5·2^52 trick, then step back toward zero where
/// that rounded away from it. `bits` gets y's integer part in its low mantissa bits.
/// (Assumes the default rounding mode, round to nearest, which pfmc never changes.)
constexpr double kRoundMagic = 6755399441055744.0;  // 1.5 · 2^52
PFMC_SIMD_INLINE vd trunc_small(vd y, vl& bits) {
  const vd rn = (y + kRoundMagic) - kRoundMagic;
  vd t = select((y >= 0.0) & (rn > y), rn - 1.0, rn);
  t = select((y < 0.0) & (rn < y), t + 1.0, t);
  bits = as_bits(t + kRoundMagic);  // low bits: t in two's complement
  return t;
}

// ---- fastmath.hpp, lane by lane ---------------------------------------------

PFMC_SIMD_INLINE vd kernel_sin(vd r) {
  using namespace constants::sin_kernel;
  const vd z = r * r;
  const vd p = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  return r + z * r * (S1 + z * p);
}

PFMC_SIMD_INLINE vd kernel_cos(vd r) {
  using namespace constants::cos_kernel;
  const vd z = r * r;
  const vd p = z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const vd ar = abs(r);
  const vd near = 1.0 - (0.5 * z - p);
  // qx: |r|/4 cut to its high word, or 0.28125 above 0.78125 (see fastmath.hpp).
  using vu = std::uint64_t __attribute__((vector_size(8 * kLanes)));
  const vu hi = ((__builtin_bit_cast(vu, ar) >> 32) - 0x00200000u) << 32;
  const vd qx = select(ar > 0.78125, splat(0.28125), __builtin_bit_cast(vd, hi));
  const vd far = (1.0 - qx) - ((0.5 * z - qx) - p);
  return select(ar < 0.3, near, far);
}

PFMC_SIMD_INLINE void sincos(vd x, vd& s, vd& c) {
  using namespace constants::pio2;
  const vd ax = abs(x);
  const vl small = ax <= kPio4;
  vl kbits;
  const vd kd = trunc_small(x * kInvPio2 + select(x < 0.0, splat(-0.5), splat(0.5)), kbits);
  const vd r = select(small, x, ((x - kd * kPio2_1) - kd * kPio2_2) - kd * kPio2_3);
  const vl q = small ? vl{} : (kbits & 3);  // the quadrant, kd & 3
  const vd sr = kernel_sin(r), cr = kernel_cos(r);
  const vl swap = (q & 1) != 0;
  const vd s0 = select(swap, cr, sr), c0 = select(swap, sr, cr);
  s = select((q & 2) != 0, -s0, s0);
  c = select((q == 1) | (q == 2), -c0, c0);
  if (const unsigned out = mask_bits(~(ax < kMaxReduced))) [[unlikely]] {  // also NaN and ±inf
    double xs[kLanes], ss[kLanes], cs[kLanes];
    store(xs, x);
    store(ss, s);
    store(cs, c);
    for_each_lane(out, [&](int l) {
      ss[l] = std::sin(xs[l]);
      cs[l] = std::cos(xs[l]);
    });
    s = load(ss);
    c = load(cs);
  }
}

PFMC_SIMD_INLINE vd atan(vd x) {
  using namespace constants::atan_rational;
  const vd t0 = abs(x);
  const vl big = t0 > kT3P8;
  const vl mid = ~big & (t0 > 0.66);
  const vd t = select(big, -1.0 / t0, select(mid, (t0 - 1.0) / (t0 + 1.0), t0));
  const vd base = select(big, splat(kPio2), select(mid, splat(kPio4), vd{}));
  const vd extra = select(big, splat(kMoreBits), select(mid, splat(0.5 * kMoreBits), vd{}));
  const vd z = t * t;
  const vd p = (((P0 * z + P1) * z + P2) * z + P3) * z + P4;
  const vd q = ((((z + Q0) * z + Q1) * z + Q2) * z + Q3) * z + Q4;
  const vd y = base + (t + t * z * (p / q) + extra);
  return select(x != x, x, select(x < 0.0, -y, y));
}

PFMC_SIMD_INLINE vd atan2(vd y, vd x) {
  using namespace constants::atan2_quadrants;
  const vd ax = abs(x), ay = abs(y);
  const vl flat = ay <= ax;
  const vd a = atan(select(flat, y, x) / select(flat, x, y));
  const vd r_flat = select(x > 0.0, a, select(y >= 0.0, kPi + (a + kPiLo), -kPi + (a - kPiLo)));
  const vd r_steep = select(y > 0.0, kPio2 - a, -kPio2 - a);
  const vd r = select(flat, r_flat, r_steep);
  if (const unsigned special = mask_bits(~((ax > 0.0) & (ay > 0.0) & (ax < 1e300) & (ay < 1e300)))) [[unlikely]] {
    double ys[kLanes], xs[kLanes], rs[kLanes];
    store(ys, y);
    store(xs, x);
    store(rs, r);
    for_each_lane(special, [&](int l) { rs[l] = std::atan2(ys[l], xs[l]); });
    return load(rs);
  }
  return r;
}

PFMC_SIMD_INLINE vd exp(vd x) {
  using namespace constants::exp_reduction;
  vl kbits;
  const vd kd = trunc_small(x * kInvLn2 + select(x < 0.0, splat(-0.5), splat(0.5)), kbits);
  const vd hi = x - kd * kLn2Hi, lo = kd * kLn2Lo;
  const vd r = hi - lo;
  const vd z = r * r;
  const vd c = r - z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5))));
  const vd er = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
  // 2^k through the exponent field, modulo 2^64 as in the scalar code (unsigned: no overflow).
  using vu = std::uint64_t __attribute__((vector_size(8 * kLanes)));
  const vd res = __builtin_bit_cast(vd, __builtin_bit_cast(vu, er) + (__builtin_bit_cast(vu, kbits) << 52));
  if (const unsigned out = mask_bits(~(abs(x) < kMaxArgument))) [[unlikely]] {  // also NaN and ±inf
    double xs[kLanes], rs[kLanes];
    store(xs, x);
    store(rs, res);
    for_each_lane(out, [&](int l) { rs[l] = std::exp(xs[l]); });
    return load(rs);
  }
  return res;
}

}  // namespace
}  // namespace pfmc::simd
