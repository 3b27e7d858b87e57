// The lane kernels of core/lanes.hpp. This file is compiled once per
// instruction set (core/CMakeLists.txt), with PFMC_LANES_ISA naming the set;
// it includes nothing that defines inline functions other than core/simd.hpp's
// internal ones, so no code built for a wider set can leak into baseline code.
// Each kernel mirrors its scalar original line by line (the comments name it).
#include "core/lanes.hpp"
#include "core/simd.hpp"

#ifndef PFMC_LANES_ISA
#error "PFMC_LANES_ISA must name the instruction set (avx2, avx512)"
#endif

namespace pfmc {
double wrap_angle_rad(double a_rad);  // core/vehicle.cpp
}

namespace pfmc::lanes::PFMC_LANES_ISA {
namespace {

using simd::vd;
using simd::vl;
using simd::load;
using simd::splat;
using simd::select;

constexpr double kPi = 3.14159265358979323846;

/// wrap_angle_rad: the common case is already in (−π, π]; the rest goes lane by lane.
PFMC_SIMD_INLINE vd wrap_angle(vd a) {
  if (const unsigned out = simd::mask_bits((a > kPi) | (a <= -kPi))) [[unlikely]] {
    double as[simd::kLanes];
    simd::store(as, a);
    simd::for_each_lane(out, [&](int l) { as[l] = pfmc::wrap_angle_rad(as[l]); });
    return load(as);
  }
  return a;
}

PFMC_SIMD_INLINE void store_where(double* p, vl m, vd v) { simd::store(p, select(m, v, load(p))); }

PFMC_SIMD_INLINE vl load_mask(const std::int64_t* p) {
  vl m;
  std::memcpy(&m, p, sizeof m);
  return m;
}

/// The inputs of one step for a register of lanes.
struct ActuateInputs {
  vl active;
  vd v_x, v_y, u_x, u_y, w_x, w_y, tan_gamma_cmd;
};

/// One register's worth of lanes of an ActuateBlock, starting at lane c.
PFMC_SIMD_INLINE void actuate_lanes(ActuateBlock& b, int c, const ActuateInputs& in, double dt_s) {
  const vl active = in.active;
  const vd heading = load(b.heading_rad + c), gamma = load(b.gamma_rad + c), airspeed = load(b.airspeed_mps + c);

  // command_from_accel (core/vehicle.cpp).
  const vd horizon = load(b.horizon_s + c);
  const vd a_x = (in.v_x + in.u_x * horizon) - in.w_x;
  const vd a_y = (in.v_y + in.u_y * horizon) - in.w_y;
  const vd a_h2 = a_x * a_x + a_y * a_y;
  const vd heading_cmd = select(a_h2 > 1e-18, simd::atan2(a_y, a_x), heading);
  const vd slope = simd::clamp(in.tan_gamma_cmd, load(b.tan_gamma_steep + c), load(b.tan_gamma_shallow + c));
  const vd gamma_cmd = simd::atan(slope);
  const vd airspeed_cmd = simd::clamp(simd::sqrt(a_h2 * (1.0 + slope * slope)), load(b.min_airspeed_mps + c),
                                      load(b.max_airspeed_mps + c));

  // actuate (core/vehicle.cpp).
  const vd inv_tau = load(b.inv_response_time_s + c);
  const vd lag = simd::min(splat(1.0), dt_s * inv_tau);
  const vd gain_per_s = select(lag < 1.0, inv_tau, splat(1.0 / dt_s));
  const vd v = simd::max(airspeed, splat(1e-3));
  const vd max_accel = load(b.max_turn_accel_mps2 + c), max_turn = load(b.max_turn_rate_rad_s + c);
  const vd max_rate = select(max_accel < max_turn * v, max_accel / v, max_turn);
  const vd rate = simd::clamp(wrap_angle(heading_cmd - heading) * gain_per_s, -max_rate, max_rate);
  const vd heading_new = wrap_angle(heading + rate * dt_s);
  const vd gl = load(b.max_gamma_rate_rad_s + c) * dt_s;
  const vd gamma_new = gamma + simd::clamp((gamma_cmd - gamma) * lag, -gl, gl);
  const vd vlim = load(b.max_airspeed_rate_mps2 + c) * dt_s;
  const vd airspeed_new = airspeed + simd::clamp((airspeed_cmd - airspeed) * lag, -vlim, vlim);

  // air_velocity_mps (core/vehicle.cpp) and the bank-angle statistic of simulate().
  vd sg, cg, sh, ch;
  simd::sincos(gamma_new, sg, cg);
  simd::sincos(heading_new, sh, ch);
  const vd horizontal = airspeed_new * cg;

  store_where(b.heading_rad + c, active, heading_new);
  store_where(b.gamma_rad + c, active, gamma_new);
  store_where(b.airspeed_mps + c, active, airspeed_new);
  store_where(b.turn_rate_rad_s + c, active, rate);
  store_where(b.va_x_mps + c, active, horizontal * ch);
  store_where(b.va_y_mps + c, active, horizontal * sh);
  store_where(b.va_z_mps + c, active, airspeed_new * sg);
  store_where(b.va_h_mps + c, active, horizontal);
  store_where(b.max_turn_accel_seen_mps2 + c, active,
              simd::max(load(b.max_turn_accel_seen_mps2 + c), simd::abs(rate) * airspeed_new));
}

void actuate(ActuateBlock& b, double dt_s) {
  for (int c = 0; c < kWidth; c += simd::kLanes) {
    const ActuateInputs in{load_mask(b.active + c), load(b.v_x_mps + c),        load(b.v_y_mps + c),
                           load(b.u_x_mps2 + c),    load(b.u_y_mps2 + c),       load(b.wind_est_x_mps + c),
                           load(b.wind_est_y_mps + c), load(b.tan_gamma_cmd + c)};
    actuate_lanes(b, c, in, dt_s);
  }
}

#if defined(__AVX512F__)
/// Component c (0: x, 1: y) of n ≤ 8 interleaved 2-D vectors: two loads and
/// one permutation; lanes past n hold `fill`.
PFMC_SIMD_INLINE vd component(const double* base, int n, int c, __m512d fill) {
  const __mmask8 k_lo = static_cast<__mmask8>(n >= 4 ? 0xFF : (1u << (2 * n)) - 1u);
  const __mmask8 k_hi = static_cast<__mmask8>(n <= 4 ? 0 : (1u << (2 * (n - 4))) - 1u);
  const __m512d lo = _mm512_mask_loadu_pd(fill, k_lo, base), hi = _mm512_mask_loadu_pd(fill, k_hi, base + 8);
  const __m512i even = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0);
  const __m512i idx = c == 0 ? even : _mm512_add_epi64(even, _mm512_set1_epi64(1));
  return __builtin_bit_cast(vd, _mm512_maskz_permutex2var_pd(0xFF, lo, idx, hi));
}

/// actuate with this step's inputs read where simulate() keeps them (see
/// control below for why no scalar copy into the block comes first).
void actuate_from(ActuateBlock& b, const ActuateSources& src, double dt_s) {
  const int n = src.n_parafoils;
  const __mmask8 km = static_cast<__mmask8>((1u << n) - 1u);
  unsigned airborne_bits = 0;
  for (int l = 0; l < n; ++l) airborne_bits |= (src.airborne[l] != 0 ? 1u : 0u) << l;
  const __m512d one = _mm512_set1_pd(1.0);
  ActuateInputs in;
  in.active = __builtin_bit_cast(vl, _mm512_movm_epi64(static_cast<__mmask8>(airborne_bits)));
  in.v_x = component(src.v_mps, n, 0, one);
  in.v_y = component(src.v_mps, n, 1, one);
  in.u_x = component(src.u_mps2, n, 0, one);
  in.u_y = component(src.u_mps2, n, 1, one);
  in.w_x = component(src.wind_est_mps, n, 0, one);
  in.w_y = component(src.wind_est_mps, n, 1, one);
  in.tan_gamma_cmd = __builtin_bit_cast(vd, _mm512_mask_loadu_pd(_mm512_set1_pd(-0.1), km, src.tan_gamma_cmd));
  actuate_lanes(b, 0, in, dt_s);
}
#endif

// The separation loop of simulate() as it was written for one pair at a time
// (i < j in order; rep_i += w, rep_j −= w) becomes: the pairs' differences,
// the pairs' pushes in vector lanes, then each parafoil's sums with its
// additions in the scalar loop's order (all subtractions, i ascending, then
// all additions, j ascending).

struct Push {
  vd w_x, w_y;   ///< P_ik (x_i − x_k) where in the cut-off (0 elsewhere)
  vd near_sq;    ///< squared closest approach where in reach, else 1e60
  vl close;      ///< in the cut-off
};

PFMC_SIMD_INLINE Push push(vl m, vd px, vd py, vd pz, vd qx, vd qy, vd qz, const PairParams& prm) {
  const vd cut_sq = splat(prm.cutoff_sq_m2);
  const double reach = 4.0 * prm.cutoff_sq_m2 * prm.lookahead_sq_s2;
  const vd dp2 = (px * px + py * py) + pz * pz, dv2 = (qx * qx + qy * qy) + qz * qz;
  // Out of reach within the look-ahead: |dp| > c + |dv| T, squared twice.
  const vd excess = (dp2 - cut_sq) - dv2 * prm.lookahead_sq_s2;
  m &= ~((excess > 0.0) & (excess * excess > reach * dv2));
  const vd dot = (px * qx + py * qy) + pz * qz;
  const vd tstar = select(dv2 > 1e-12, simd::clamp(-dot / dv2, vd{}, splat(prm.lookahead_s)), vd{});
  const vd sx = px + qx * tstar, sy = py + qy * tstar, sz = pz + qz * tstar;
  const vd d2 = (sx * sx + sy * sy) + sz * sz;
  Push out{vd{}, vd{}, select(m, d2, splat(1e60)), m & ~(d2 > cut_sq)};
  if (!simd::any(out.close)) return out;
  // The horizontal direction of the push: at closest approach, else now,
  // else across the relative velocity, else a fixed one.
  vd hx = sx, hy = sy;
  const vl m1 = (hx * hx + hy * hy) < 0.25;
  hx = select(m1, px, hx);
  hy = select(m1, py, hy);
  const vl m2 = (hx * hx + hy * hy) < 0.25;
  hx = select(m2, -qy, hx);
  hy = select(m2, qx, hy);
  vd h2 = hx * hx + hy * hy;
  const vl m3 = h2 < 1e-12;
  hx = select(m3, splat(1.0), hx);
  hy = select(m3, vd{}, hy);
  h2 = select(m3, splat(1.0), h2);
  const vd d = simd::sqrt(d2);
  const vd weight = kRepulsionScale * simd::exp(d * kRepulsionExponent_per_m);  // repulsion_weight, Eq. 23
  const vd coef = weight * d / simd::sqrt(h2);
  out.w_x = coef * hx;
  out.w_y = coef * hy;
  return out;
}

#if defined(__AVX512F__)
// Up to six parafoils (fifteen pairs, two registers of pair lanes) the whole
// kernel stays in registers: the pairs' inputs are permutations of the
// parafoils' registers, and each parafoil's r-th term is a permutation of the
// pairs' results. The tables are compile-time constants.
constexpr int kMaxRegisterParafoils = 6;
/// Pair s = (i, j), i < j in order, in lane s % 8 of register s / 8.
template <int Registers>
struct PairLanes {
  std::int64_t first[Registers][8]{}, second[Registers][8]{}, exists[Registers][8]{};
};
template <int Registers>
constexpr PairLanes<Registers> pair_lane_tables(int n) {
  PairLanes<Registers> t{};
  int s = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j, ++s) {
      t.first[s / 8][s % 8] = i;
      t.second[s / 8][s % 8] = j;
      t.exists[s / 8][s % 8] = -1;
    }
  }
  return t;
}

struct PairTables : PairLanes<2> {
  std::int64_t term[7][8]{}, minus[7][8]{}, plus[7][8]{};  ///< per parafoil: its r-th pair and sign
};
constexpr PairTables pair_tables(int n) {
  PairTables t{};
  static_cast<PairLanes<2>&>(t) = pair_lane_tables<2>(n);
  for (int r = 0; r + 1 < n; ++r) {
    for (int k = 0; k < n; ++k) {
      const bool sub = r < k;  // (r, k), subtracted; else (k, r + 1), added
      const int a = sub ? r : k, b = sub ? k : r + 1;
      t.term[r][k] = a * n - a * (a + 1) / 2 + (b - a - 1);
      (sub ? t.minus : t.plus)[r][k] = -1;
    }
  }
  return t;
}
constexpr PairTables kPairTables[kMaxRegisterParafoils + 1] = {pair_tables(0), pair_tables(1), pair_tables(2),
                                                               pair_tables(3), pair_tables(4), pair_tables(5),
                                                               pair_tables(6)};

void pairs_in_registers(const PairIo& io, const PairParams& prm) {
  const int n = io.n_parafoils;
  const __mmask8 km = static_cast<__mmask8>((1u << n) - 1u);
  auto ld = [km](const double* p) { return __builtin_bit_cast(vd, _mm512_maskz_loadu_pd(km, p)); };
  const vd px = ld(io.p_x_m), py = ld(io.p_y_m), pz = ld(io.p_z_m);
  const vd vx = ld(io.v_x_mps), vy = ld(io.v_y_mps), vz = ld(io.v_z_mps);
  const vl act = __builtin_bit_cast(vl, _mm512_maskz_loadu_epi64(km, io.active));
  const PairTables& t = kPairTables[n];
  Push p[2];
  for (int c = 0; c < 2; ++c) {
    const vl a = load_mask(t.first[c]), b = load_mask(t.second[c]);
    const vl m = load_mask(t.exists[c]) & __builtin_shuffle(act, a) & __builtin_shuffle(act, b);
    p[c] = push(m, __builtin_shuffle(px, a) - __builtin_shuffle(px, b), __builtin_shuffle(py, a) - __builtin_shuffle(py, b),
                __builtin_shuffle(pz, a) - __builtin_shuffle(pz, b), __builtin_shuffle(vx, a) - __builtin_shuffle(vx, b),
                __builtin_shuffle(vy, a) - __builtin_shuffle(vy, b), __builtin_shuffle(vz, a) - __builtin_shuffle(vz, b),
                prm);
  }
  vd rx{}, ry{}, nearest = splat(1e60);
  for (int r = 0; r + 1 < n; ++r) {
    const vl src = load_mask(t.term[r]);
    const vl close = __builtin_shuffle(p[0].close, p[1].close, src);
    const vd tx = __builtin_shuffle(p[0].w_x, p[1].w_x, src), ty = __builtin_shuffle(p[0].w_y, p[1].w_y, src);
    nearest = simd::min(nearest, __builtin_shuffle(p[0].near_sq, p[1].near_sq, src));  // std::min(nearest, d2)
    const vl sub = close & load_mask(t.minus[r]), add = close & load_mask(t.plus[r]);
    rx = select(sub, rx - tx, select(add, rx + tx, rx));
    ry = select(sub, ry - ty, select(add, ry + ty, ry));
  }
  _mm512_mask_storeu_pd(io.rep_x_m, km, __builtin_bit_cast(__m512d, rx));
  _mm512_mask_storeu_pd(io.rep_y_m, km, __builtin_bit_cast(__m512d, ry));
  _mm512_mask_storeu_pd(io.nearest_sq_m2, km, __builtin_bit_cast(__m512d, nearest));
}
#endif

void pairs(const PairIo& io, const PairParams& prm) {
  const int n = io.n_parafoils, lanes = pair_lanes(n);
#if defined(__AVX512F__)
  if (n <= kMaxRegisterParafoils) {
    pairs_in_registers(io, prm);
    return;
  }
#endif
  double* dpx = io.scratch;
  double* dpy = dpx + lanes;
  double* dpz = dpy + lanes;
  double* dvx = dpz + lanes;
  double* dvy = dvx + lanes;
  double* dvz = dvy + lanes;
  double* near_sq = dvz + lanes;
  double* wx = near_sq + lanes;
  double* wy = wx + lanes;
  std::int64_t* valid = io.mask_scratch;
  std::int64_t* close = valid + lanes;

  int s = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j, ++s) {
      valid[s] = io.active[i] & io.active[j];
      dpx[s] = io.p_x_m[i] - io.p_x_m[j];
      dpy[s] = io.p_y_m[i] - io.p_y_m[j];
      dpz[s] = io.p_z_m[i] - io.p_z_m[j];
      dvx[s] = io.v_x_mps[i] - io.v_x_mps[j];
      dvy[s] = io.v_y_mps[i] - io.v_y_mps[j];
      dvz[s] = io.v_z_mps[i] - io.v_z_mps[j];
    }
  }
  for (; s < lanes; ++s) {
    valid[s] = 0;
    dpx[s] = dpy[s] = dpz[s] = dvx[s] = dvy[s] = dvz[s] = 1.0;
  }
  for (int c = 0; c < lanes; c += simd::kLanes) {
    const Push p = push(load_mask(valid + c), load(dpx + c), load(dpy + c), load(dpz + c), load(dvx + c),
                        load(dvy + c), load(dvz + c), prm);
    simd::store(near_sq + c, p.near_sq);
    std::memcpy(close + c, &p.close, sizeof p.close);
    simd::store(wx + c, p.w_x);
    simd::store(wy + c, p.w_y);
  }
  for (int k = 0; k < n; ++k) {
    double rx = 0.0, ry = 0.0, nearest = 1e60;
    for (int i = 0; i < k; ++i) {
      const int t = i * n - i * (i + 1) / 2 + (k - i - 1);
      if (near_sq[t] < nearest) nearest = near_sq[t];  // std::min(nearest, d2)
      if (close[t]) {
        rx -= wx[t];
        ry -= wy[t];
      }
    }
    const int first = k * n - k * (k + 1) / 2;
    for (int t = first; t < first + n - k - 1; ++t) {
      if (near_sq[t] < nearest) nearest = near_sq[t];
      if (close[t]) {
        rx += wx[t];
        ry += wy[t];
      }
    }
    io.rep_x_m[k] = rx;
    io.rep_y_m[k] = ry;
    io.nearest_sq_m2[k] = nearest;
  }
}

#if defined(__AVX512F__)
// simulate()'s events loop with the pairs as lanes: (p_i − p_j).squaredNorm()
// is (dx² + dy²) + dz², as Eigen sums a 3-vector.
using EventTables = PairLanes<4>;  // 28 pairs of eight parafoils
constexpr EventTables kEventTables[kWidth + 1] = {
    pair_lane_tables<4>(0), pair_lane_tables<4>(1), pair_lane_tables<4>(2), pair_lane_tables<4>(3), pair_lane_tables<4>(4),
    pair_lane_tables<4>(5), pair_lane_tables<4>(6), pair_lane_tables<4>(7), pair_lane_tables<4>(8)};

void events(EventsIo& io) {
  const int n = io.n_parafoils, registers = (n * (n - 1) / 2 + 7) / 8;
  // The positions were written just now, by scalar stores: scalar loads into
  // registers. (guide() has the same lambda; one shared helper in their place
  // measured 5 % slower per run, a code-layout effect this machine shows.)
  auto strided = [&](int c) {
    double e[kWidth];
    for (int l = 0; l < kWidth; ++l) e[l] = l < n ? io.p_m[l * io.p_stride + c] : 0.0;
    return __builtin_bit_cast(vd, _mm512_set_pd(e[7], e[6], e[5], e[4], e[3], e[2], e[1], e[0]));
  };
  const vd px = strided(0), py = strided(1), pz = strided(2);
  unsigned airborne_bits = 0;
  for (int l = 0; l < n; ++l) airborne_bits |= (io.airborne[l] != 0 ? 1u : 0u) << l;
  const vl up = __builtin_bit_cast(vl, _mm512_movm_epi64(static_cast<__mmask8>(airborne_bits)));
  const EventTables& t = kEventTables[n];
  constexpr double kInf = __builtin_inf();
  vd d2m[4];
  std::uint32_t active = 0, coll = 0, near = 0;
  vd best = splat(kInf);
  for (int r = 0; r < registers; ++r) {
    const vl a = load_mask(t.first[r]), b = load_mask(t.second[r]);
    const vd dx = __builtin_shuffle(px, a) - __builtin_shuffle(px, b);
    const vd dy = __builtin_shuffle(py, a) - __builtin_shuffle(py, b);
    const vd dz = __builtin_shuffle(pz, a) - __builtin_shuffle(pz, b);
    const vd d2 = (dx * dx + dy * dy) + dz * dz;
    const vl m = load_mask(t.exists[r]) & __builtin_shuffle(up, a) & __builtin_shuffle(up, b);
    active |= simd::mask_bits(m) << (8 * r);
    coll |= simd::mask_bits(m & (d2 < io.collision_sq_m2)) << (8 * r);
    near |= simd::mask_bits(m & (d2 < io.near_miss_sq_m2)) << (8 * r);
    d2m[r] = select(m & (d2 < kInf), d2, splat(kInf));  // `d2 < min` never holds for NaN
    best = simd::min(best, d2m[r]);
  }
  io.new_collisions = __builtin_popcount(coll & ~io.in_collision);
  io.new_near_misses = __builtin_popcount(near & ~io.in_near);
  io.in_collision = (io.in_collision & ~active) | coll;
  io.in_near = (io.in_near & ~active) | near;
  double lanes_best[simd::kLanes];
  simd::store(lanes_best, best);
  double m = kInf;  // no NaN is left, so any order of comparisons gives the same minimum
  for (double b : lanes_best) m = b < m ? b : m;
  io.min_sq_m2 = m;
  io.min_pair = -1;
  if (m < kInf) {
    std::uint32_t at = 0;
    for (int r = 0; r < registers; ++r) at |= simd::mask_bits(d2m[r] == m) << (8 * r);
    io.min_pair = __builtin_ctz(at);
  }
}

// The formation's guidance (the traction of Run::guide's leader_traction,
// and ObstacleFinder::find's rejections), in the scalar code's operations.
unsigned guide(const GuideIo& io, const GuideParams& p) {
  const int n = io.n_parafoils;
  // The positions were written a step ago (integration): scalar loads into
  // registers, no forwarding hazard; lanes past n hold 1.0.
  auto strided = [&](int c) {
    double e[kWidth];
    for (int l = 0; l < kWidth; ++l) e[l] = l < n ? io.p_m[l * io.p_stride + c] : 1.0;
    return __builtin_bit_cast(vd, _mm512_set_pd(e[7], e[6], e[5], e[4], e[3], e[2], e[1], e[0]));
  };
  const __m512d one = _mm512_set1_pd(1.0);
  const vd x = strided(0), y = strided(1), z = strided(2);
  unsigned airborne_bits = 0;
  for (int l = 0; l < n; ++l) airborne_bits |= (io.airborne[l] != 0 ? 1u : 0u) << l;

  vd tx, ty;
  if (p.mode == TractionMode::loiter) {
    const vd px = x - component(io.land_off_m, n, 0, one), py = y - component(io.land_off_m, n, 1, one);
    const vd rx = px - p.point_x_m, ry = py - p.point_y_m;
    const vd d2 = rx * rx + ry * ry;
    const vd d = simd::sqrt(d2);
    const double r2 = p.radius_m * p.radius_m;
    const vd perp_x = p.counterclockwise ? -ry : ry, perp_y = p.counterclockwise ? rx : -rx;
    const vd k = 1.0 / (d * (d2 + r2)), t = (2.0 * d) * p.radius_m, w = r2 - d2;
    const vl centre = d2 < 1e-18;
    tx = p.omega_mps * select(centre, splat(1.0), (w * rx + t * perp_x) * k);
    ty = p.omega_mps * select(centre, vd{}, (w * ry + t * perp_y) * k);
  } else {
    vd ax, ay;
    if (p.mode == TractionMode::to_offset) {
      ax = p.point_x_m + component(io.land_off_m, n, 0, one);
      ay = p.point_y_m + component(io.land_off_m, n, 1, one);
    } else {
      ax = component(io.aim_m, n, 0, one);
      ay = component(io.aim_m, n, 1, one);
    }
    const vd dx = ax - x, dy = ay - y;
    const vd d = simd::sqrt(dx * dx + dy * dy);
    const vd s = p.omega_mps / d;
    const vl at = d < 1e-9;
    tx = select(at, vd{}, dx * s);
    ty = select(at, vd{}, dy * s);
  }
  simd::store(io.v_t_x_mps, tx);
  simd::store(io.v_t_y_mps, ty);

  // ObstacleFinder::find's two cheap rejections, every peak: a lane that
  // passes both for any peak needs the search.
  const vd level = (z - p.clearance_m) - p.base_m;
  vl near{};
  for (int k = 0; k < io.n_peaks; ++k) {
    const vd u = (x - io.peak_x_m[k]) * io.peak_inv_xs[k], v = (y - io.peak_y_m[k]) * io.peak_inv_ys[k];
    const vd q = u * u + v * v;
    const double s = io.peak_scale_m[k], far = io.peak_widest_m[k] + p.reach_m;
    near |= ~(level >= io.peak_height_m[k]) & ~((s * s) * q > far * far);
  }
  return simd::mask_bits(near) & airborne_bits;
}

// simulate()'s control stage while the leader flies, lane by lane in its
// order of operations: v_svv (ground_speed_along), the consensus sums
// (consensus_error_m, consensus_velocity_mps), follower_command, the leader's
// velocity_term_mps2 and glide_slope_command_tan (core/formation.cpp,
// core/energy.cpp). Eigen's 2-D expressions are evaluated component by
// component in the same tree order.
//
// Every input array was written by an earlier stage, not just before the
// call: a wide load spanning several narrow stores still in flight would wait
// for them (a version that staged its inputs in arrays here was 8 % slower
// per run), and gathers and scatters cost more than they save on the
// processors measured (docs/performance.md). The 2-D vectors are split into
// components by one permutation of two loads; a neighbour's values are a
// permutation of the parafoils' registers.
void control_actuate(const ControlIo& io, const ControlParams& p, ActuateBlock& b, double dt_s) {
  const int n = io.n_parafoils;
  const __mmask8 km = static_cast<__mmask8>((1u << n) - 1u);
  const __m512d one = _mm512_set1_pd(1.0);
  // Lanes past the last parafoil hold 1.0: finite, and never stored.
  auto lanes_of = [&](const double* base) {
    return __builtin_bit_cast(vd, _mm512_mask_loadu_pd(one, km, base));
  };
  auto component = [&](const double* base, int c) { return pfmc::lanes::PFMC_LANES_ISA::component(base, n, c, one); };
  unsigned airborne_bits = 0;
  for (int l = 0; l < n; ++l) airborne_bits |= (io.airborne[l] != 0 ? 1u : 0u) << l;
  const unsigned follower_bits = airborne_bits & ~1u;
  const vl fol = __builtin_bit_cast(vl, _mm512_movm_epi64(static_cast<__mmask8>(follower_bits)));
  const __m512i up = _mm512_movm_epi64(static_cast<__mmask8>(airborne_bits));

  const vd xx = component(io.x_m, 0), xy = component(io.x_m, 1);
  const vd vx = component(io.v_mps, 0), vy = component(io.v_mps, 1);
  const vd Vx = component(io.svv_mps, 0), Vy = component(io.svv_mps, 1);
  const vd wx = component(io.wind_est_mps, 0), wy = component(io.wind_est_mps, 1);
  const vd rx = lanes_of(io.rep_x_m), ry = lanes_of(io.rep_y_m);

  // v_svv: V_i's direction at the ground speed the vehicle can fly along it.
  const vd V_sq = Vx * Vx + Vy * Vy;
  const vd inv = 1.0 / simd::sqrt(V_sq);
  vd dx = Vx * inv, dy = Vy * inv;
  if (const unsigned still = simd::mask_bits(fol & ~(V_sq > 1e-18))) [[unlikely]] {
    // V_i vanishes (or is not finite): the heading's direction, as the scalar code.
    double tx[simd::kLanes], ty[simd::kLanes];
    simd::store(tx, dx);
    simd::store(ty, dy);
    simd::for_each_lane(still, [&](int l) {
      tx[l] = std::cos(io.heading_rad[l * io.heading_stride]);
      ty[l] = std::sin(io.heading_rad[l * io.heading_stride]);
    });
    dx = load(tx);
    dy = load(ty);
  }
  const vd trim_h = lanes_of(io.trim_h_mps);
  const vd along = wx * dx + wy * dy;
  const vd cross = wx * dy - wy * dx;
  const vd gsa = simd::max(splat(0.5), along + simd::sqrt(simd::max(vd{}, trim_h * trim_h - cross * cross)));
  const vd svx = dx * gsa, svy = dy * gsa;

  // Consensus sums over the in-edges, in the graph's order; a neighbour's
  // values are a permutation of the registers.
  vd ex{}, ey{}, cx{}, cy{};
  for (int s = 0; s < io.n_in_slots; ++s) {
    const int* from32 = io.in_from + s * kWidth;
    const __m512i from = _mm512_maskz_cvtepi32_epi64(0xFF, _mm256_maskz_loadu_epi32(km, from32));
    const __m512i safe = _mm512_maskz_max_epi64(0xFF, from, _mm512_setzero_si512());  // −1 (no edge) reads lane 0, masked out
    const __mmask8 edge = _mm512_cmpge_epi64_mask(from, _mm512_setzero_si512());
    const __mmask8 up_from = _mm512_test_epi64_mask(_mm512_maskz_permutexvar_epi64(0xFF, safe, up), _mm512_maskz_permutexvar_epi64(0xFF, safe, up));
    const vl has = __builtin_bit_cast(vl, _mm512_movm_epi64(static_cast<__mmask8>(edge & up_from & km)));
    auto at = [&](vd r) { return __builtin_bit_cast(vd, _mm512_maskz_permutexvar_pd(0xFF, safe, __builtin_bit_cast(__m512d, r))); };
    const vd w = load(io.in_weight + s * kWidth);
    const vd tx = w * ((xx - at(xx)) - load(io.in_offset_x_m + s * kWidth));
    const vd ty = w * ((xy - at(xy)) - load(io.in_offset_y_m + s * kWidth));
    ex = select(has, ex + tx, ex);
    ey = select(has, ey + ty, ey);
    const vd ux = w * (vx - at(vx)), uy = w * (vy - at(vy));
    cx = select(has, cx + ux, cx);
    cy = select(has, cy + uy, cy);
  }

  // follower_command.
  const vd nsq = lanes_of(io.nearest_sq_m2);
  const vd nearest = select(nsq < p.separation_full_sq_m2, simd::sqrt(nsq), splat(p.separation_full_m));
  const vd sep = select(nearest >= p.separation_full_m, splat(1.0),
                        select(nearest <= p.separation_zero_m, vd{},
                               (nearest - p.separation_zero_m) / (p.separation_full_m - p.separation_zero_m)));
  const vd a = lanes_of(io.avoid_w);
  const vd keep = (1.0 - a) * sep;
  vd fx = -p.k_position_s2 * ex, fy = -p.k_position_s2 * ey;
  const vd un2 = fx * fx + fy * fy;
  const vl saturated = un2 > p.max_formation_accel_mps2 * p.max_formation_accel_mps2;
  const vd scale = p.max_formation_accel_mps2 / simd::sqrt(un2);
  fx = select(saturated, fx * scale, fx);
  fy = select(saturated, fy * scale, fy);
  const vd refx = (1.0 - a) * p.v_d_x_mps + a * svx, refy = (1.0 - a) * p.v_d_y_mps + a * svy;
  const vd eta = keep * p.eta_s;
  const vd ddx = (1.0 - a) * p.v_d_dot_x_mps2, ddy = (1.0 - a) * p.v_d_dot_y_mps2;
  const vd velx = (ddx - p.lambda_s * (vx - refx)) - eta * cx;  // velocity_term_mps2
  const vd vely = (ddy - p.lambda_s * (vy - refy)) - eta * cy;
  const vd kv = a * p.k_v_s;
  const vd obsx = kv * Vx + p.rho0 * rx, obsy = kv * Vy + p.rho0 * ry;  // obstacle_term_mps2
  const vd ux = (keep * fx + velx) + obsx, uy = (keep * fy + vely) + obsy;
  // The leader: velocity_term_mps2(λ, 0, v, 0, v_d, v̇_d) + obstacle term, as
  // Eigen evaluates it (the η·0 product is a +0 subtracted).
  const vd lead_ux = ((p.v_d_dot_x_mps2 - p.lambda_s * (vx - p.v_d_x_mps)) - 0.0 * 0.0) + obsx;
  const vd lead_uy = ((p.v_d_dot_y_mps2 - p.lambda_s * (vy - p.v_d_y_mps)) - 0.0 * 0.0) + obsy;

  // glide_slope_command_tan: land when the leader lands.
  const vd gs = simd::sqrt(vx * vx + vy * vy);
  const vl leader = __builtin_bit_cast(vl, _mm512_movm_epi64(1));
  // The leader's own distance to go; the followers' at their own ground speed.
  const vd dist = select(leader, simd::max(splat(p.lead_distance_m), splat(1.0)),
                         simd::max((p.lead_distance_m * gs) * p.inv_lead_ground_speed, splat(1.0)));
  const vd h = lanes_of(io.height_m), vh = lanes_of(io.va_h_mps);
  const vd tg = -(simd::max(h, vd{}) * simd::max(gs, splat(0.1))) / (dist * simd::max(vh, splat(0.1)));

  // The commands go to the actuation stage in registers (actuate, then air velocity).
  ActuateInputs ain;
  ain.active = __builtin_bit_cast(vl, _mm512_movm_epi64(static_cast<__mmask8>(airborne_bits)));
  ain.v_x = vx;
  ain.v_y = vy;
  ain.u_x = select(leader, lead_ux, ux);
  ain.u_y = select(leader, lead_uy, uy);
  ain.w_x = wx;
  ain.w_y = wy;
  ain.tan_gamma_cmd = p.leader_slope_fixed ? select(leader, splat(p.leader_tan_gamma_cmd), tg) : tg;
  actuate_lanes(b, 0, ain, dt_s);
}
#endif

void sincos8(const double* x, double* s, double* c) {
  for (int k = 0; k < kWidth; k += simd::kLanes) {
    vd vs, vc;
    simd::sincos(load(x + k), vs, vc);
    simd::store(s + k, vs);
    simd::store(c + k, vc);
  }
}
void atan8(const double* x, double* y) {
  for (int k = 0; k < kWidth; k += simd::kLanes) simd::store(y + k, simd::atan(load(x + k)));
}
void atan2_8(const double* y, const double* x, double* r) {
  for (int k = 0; k < kWidth; k += simd::kLanes) simd::store(r + k, simd::atan2(load(y + k), load(x + k)));
}
void exp8(const double* x, double* y) {
  for (int k = 0; k < kWidth; k += simd::kLanes) simd::store(y + k, simd::exp(load(x + k)));
}

}  // namespace

extern const Kernels kKernels;
constinit const Kernels kKernels{Isa::PFMC_LANES_ISA, &actuate, &pairs,
#if defined(__AVX512F__)
                                 &events, &guide, &control_actuate, &actuate_from,
#else
                                 nullptr, nullptr, nullptr, nullptr,
#endif
                                 &sincos8, &atan8, &atan2_8, &exp8};

}  // namespace pfmc::lanes::PFMC_LANES_ISA
