#pragma once
// The arithmetic the step's hot stages are written in, once, for two kinds of
// number: `double` (one parafoil or one pair at a time) and, in the
// translation units built for a vector instruction set, a register of
// doubles (`lane::Vd`, 4 on AVX2, 8 on AVX-512; one parafoil or pair per
// lane). A stage written against this layer is a template over its number
// type V and gives the same bits for every V: each lane does the IEEE
// operations of the scalar instantiation in the same order, and branches are
// selects (both sides computed, the lane keeps the one the scalar code would
// have taken). std::min/max/clamp are spelled out as the comparisons
// libstdc++ makes, so NaN goes where it goes in scalar code.
//
// In the lane kernels' translation units (core/lanes_kernels.cpp, built once
// per instruction set with PFMC_LANES_ISA naming it) everything here has
// internal linkage, so that a template instantiated in a file built with
// -mavx512f can never be the copy the linker keeps for baseline code; the
// rest of pfmc sees it in the inline namespace `baseline`. The project builds without -ffast-math and
// with -ffp-contract=off everywhere: no build fuses or reorders a rounding.

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#if defined(PFMC_LANES_ISA)
#define PFMC_ISA_NAMESPACE namespace
#else
#define PFMC_ISA_NAMESPACE inline namespace baseline
#endif

#define PFMC_LANE_INLINE inline __attribute__((always_inline))

namespace pfmc::lane {
PFMC_ISA_NAMESPACE {

// ---- the scalar number --------------------------------------------------
PFMC_LANE_INLINE double load(const double* p) { return *p; }
PFMC_LANE_INLINE void store(double* p, double v) { *p = v; }
PFMC_LANE_INLINE bool load_mask(const std::int64_t* p) { return *p != 0; }
PFMC_LANE_INLINE void store_where(double* p, bool m, double v) {
  if (m) *p = v;
}
template <class T>
PFMC_LANE_INLINE T select(bool m, T a, T b) {
  return m ? a : b;
}
PFMC_LANE_INLINE std::uint64_t as_bits(double x) { return __builtin_bit_cast(std::uint64_t, x); }
PFMC_LANE_INLINE double from_bits(std::uint64_t b) { return __builtin_bit_cast(double, b); }
PFMC_LANE_INLINE unsigned mask_bits(bool m) { return m ? 1u : 0u; }
PFMC_LANE_INLINE void store_mask(std::int64_t* p, bool m) { *p = m ? -1 : 0; }
PFMC_LANE_INLINE double sqrt(double x) { return std::sqrt(x); }
PFMC_LANE_INLINE double abs(double x) { return std::fabs(x); }

template <class V>
struct Traits;
template <>
struct Traits<double> {
  static constexpr int width = 1;
  using mask = bool;
  using bits = std::uint64_t;
};

// ---- a register of doubles ----------------------------------------------
#if defined(__AVX512F__) || defined(__AVX2__)
#if defined(__AVX512F__)
inline constexpr int kVecWidth = 8;
#else
inline constexpr int kVecWidth = 4;
#endif
// GCC vector extensions of the native width (wider ones are lowered lane by
// lane on a narrower set, several times slower than scalar code).
using Vd = double __attribute__((vector_size(8 * kVecWidth)));
using Vl = std::int64_t __attribute__((vector_size(8 * kVecWidth)));   ///< lane masks: −1 true, 0 false
using Vu = std::uint64_t __attribute__((vector_size(8 * kVecWidth)));

template <>
struct Traits<Vd> {
  static constexpr int width = kVecWidth;
  using mask = Vl;
  using bits = Vu;
};

PFMC_LANE_INLINE Vd load_vd(const double* p) {
  Vd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
PFMC_LANE_INLINE void store(double* p, Vd v) { std::memcpy(p, &v, sizeof v); }
PFMC_LANE_INLINE Vl load_vmask(const std::int64_t* p) {
  Vl m;
  std::memcpy(&m, p, sizeof m);
  return m;
}
PFMC_LANE_INLINE void store_mask(std::int64_t* p, Vl m) { std::memcpy(p, &m, sizeof m); }
PFMC_LANE_INLINE Vd select(Vl m, Vd a, Vd b) { return m ? a : b; }
PFMC_LANE_INLINE Vu select(Vl m, Vu a, Vu b) { return m ? a : b; }
PFMC_LANE_INLINE void store_where(double* p, Vl m, Vd v) { store(p, select(m, v, load_vd(p))); }
PFMC_LANE_INLINE Vu as_bits(Vd x) { return __builtin_bit_cast(Vu, x); }
PFMC_LANE_INLINE Vd from_bits(Vu b) { return __builtin_bit_cast(Vd, b); }
PFMC_LANE_INLINE Vd abs(Vd x) { return from_bits(as_bits(x) & (Vu{} + 0x7FFFFFFFFFFFFFFFull)); }
/// Bit l set where lane l of m is true.
PFMC_LANE_INLINE unsigned mask_bits(Vl m) {
#if defined(__AVX512F__)
  const __m512i v = __builtin_bit_cast(__m512i, m);
  return _mm512_test_epi64_mask(v, v);
#else
  return static_cast<unsigned>(_mm256_movemask_pd(__builtin_bit_cast(__m256d, m)));
#endif
}
PFMC_LANE_INLINE Vd sqrt(Vd x) {
#if defined(__AVX512F__)
  // maskz with every lane on: _mm512_sqrt_pd itself trips a GCC 12 false "uninitialised" warning.
  return __builtin_bit_cast(Vd, _mm512_maskz_sqrt_pd(0xFF, __builtin_bit_cast(__m512d, x)));
#else
  return __builtin_bit_cast(Vd, _mm256_sqrt_pd(__builtin_bit_cast(__m256d, x)));
#endif
}
#endif

// ---- for both -----------------------------------------------------------
template <class V>
using Mask = typename Traits<V>::mask;
template <class V>
inline constexpr int kWidthOf = Traits<V>::width;

/// Loads one V from p (lanes p[0..width)).
template <class V>
PFMC_LANE_INLINE V load_as(const double* p) {
  if constexpr (kWidthOf<V> == 1) {
    return *p;
#if defined(__AVX512F__) || defined(__AVX2__)
  } else {
    return load_vd(p);
#endif
  }
}
template <class V>
PFMC_LANE_INLINE Mask<V> load_mask_as(const std::int64_t* p) {
  if constexpr (kWidthOf<V> == 1) {
    return *p != 0;
#if defined(__AVX512F__) || defined(__AVX2__)
  } else {
    return load_vmask(p);
#endif
  }
}
template <class V>
PFMC_LANE_INLINE V splat(double x) {
  if constexpr (kWidthOf<V> == 1) {
    return x;
  } else {
#if defined(__AVX512F__)
    return __builtin_bit_cast(V, _mm512_set1_pd(x));
#elif defined(__AVX2__)
    return __builtin_bit_cast(V, _mm256_set1_pd(x));
#endif
  }
}

// std::min(a, b) is b < a ? b : a, std::max(a, b) is a < b ? b : a, and
// libstdc++'s std::clamp(v, lo, hi) is std::min(std::max(v, lo), hi).
template <class V>
PFMC_LANE_INLINE V min(V a, V b) {
  return select(b < a, b, a);
}
template <class V>
PFMC_LANE_INLINE V max(V a, V b) {
  return select(a < b, b, a);
}
template <class V>
PFMC_LANE_INLINE V clamp(V v, V lo, V hi) {
  return min(max(v, lo), hi);
}
template <class V>
PFMC_LANE_INLINE bool any(V m) {
  return mask_bits(m) != 0;
}

/// select(m, a(), b()), with only the chosen side computed where the number
/// is a double: the same operations either way, without the scalar code
/// paying for the side it does not take.
template <class M, class FA, class FB>
PFMC_LANE_INLINE auto choose(M m, FA&& a, FB&& b) {
  if constexpr (std::is_arithmetic_v<M>) {
    return m ? a() : b();
  } else {
    return select(m, a(), b());
  }
}

/// Calls f(l) for each set bit l, lowest first.
template <class F>
PFMC_LANE_INLINE void for_each_lane(unsigned bits, F&& f) {
  for (; bits != 0; bits &= bits - 1) f(__builtin_ctz(bits));
}

/// Lanes `bits` of x replaced by f(x_l), a scalar function: the rare
/// arguments every vector routine here sends to the scalar code.
template <class V, class F>
PFMC_LANE_INLINE V per_lane(unsigned bits, V r, V x, F&& f) {
  double rs[kWidthOf<V>], xs[kWidthOf<V>];
  std::memcpy(rs, &r, sizeof r);
  std::memcpy(xs, &x, sizeof x);
  for_each_lane(bits, [&](int l) { rs[l] = f(xs[l]); });
  std::memcpy(&r, rs, sizeof r);
  return r;
}

/// static_cast<int64_t>(y) as a double, for |y| < 2^51: round to nearest by
/// the 1.5·2^52 trick, then step back toward zero where that rounded away from
/// it. `bits` gets y's integer part in its low mantissa bits (two's complement).
/// (Assumes the default rounding mode, round to nearest, which pfmc never changes.)
inline constexpr double kRoundMagic = 6755399441055744.0;  // 1.5 · 2^52
template <class V>
PFMC_LANE_INLINE V trunc_small(V y, typename Traits<V>::bits& bits) {
  const V rn = (y + kRoundMagic) - kRoundMagic;
  V t = select((y >= 0.0) & (rn > y), rn - 1.0, rn);
  t = select((y < 0.0) & (rn < y), t + 1.0, t);
  bits = as_bits(t + kRoundMagic);
  return t;
}

}  // PFMC_ISA_NAMESPACE
}  // namespace pfmc::lane
