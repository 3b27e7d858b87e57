// core/lanes.hpp: every lane of every instruction-set build gives the bits of
// the scalar code it mirrors (fastmath.hpp; command_from_accel, actuate and
// air_velocity_mps in vehicle.cpp). Inputs cover the fast paths, the selects
// between them and the lane-by-lane fallbacks (NaN, infinities, zeros, huge
// arguments, headings across ±π).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <algorithm>

#include "core/energy.hpp"
#include "core/fastmath.hpp"
#include "core/formation.hpp"
#include "core/lanes.hpp"
#include "core/svv.hpp"
#include "core/terrain.hpp"
#include "core/vehicle.hpp"

namespace {

using pfmc::lanes::Isa;
using pfmc::lanes::Kernels;
using pfmc::lanes::kWidth;

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// Same bits, NaNs included (a NaN's sign shows in the CSV files as "-nan").
::testing::AssertionResult same(double want, double got) {
  if (bits(want) == bits(got)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "want " << want << " (0x" << std::hex << bits(want) << "), got " << got
                                       << " (0x" << bits(got) << ")";
}

/// The sets this processor runs (a set it lacks cannot be tested here: the
/// test says so on its output).
std::vector<const Kernels*> available() {
  std::vector<const Kernels*> out;
  for (Isa isa : {Isa::generic, Isa::avx2, Isa::avx512}) {
    if (const Kernels* k = pfmc::lanes::kernels_for(isa)) out.push_back(k);
    else std::printf("instruction set %s: not on this processor, not tested\n", pfmc::lanes::isa_name(isa));
  }
  return out;
}

/// Arguments for the elementary functions: a dense sweep, random values over
/// many magnitudes, and the special values.
std::vector<double> arguments(double span) {
  std::vector<double> x;
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  for (double s : {0.0, -0.0, inf, -inf, nan, 1e-310, -1e-310, 0.3, -0.3, 0.66, 2.41421356237309504880,
                   0.78539816339744830962, 0.78125, 1.6e6, -1.6e6, 2e6, 707.9, -707.9, 708.0, -708.0, 1e300, -1e300})
    x.push_back(s);
  const int n = 200000;
  for (int k = 0; k <= n; ++k) x.push_back(-span + 2.0 * span * k / n);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> e(-30.0, 7.0), sign(-1.0, 1.0);
  for (int k = 0; k < 100000; ++k) x.push_back((sign(rng) < 0 ? -1.0 : 1.0) * std::pow(10.0, e(rng)));
  while (x.size() % kWidth != 0) x.push_back(0.5);
  return x;
}

}  // namespace

TEST(Lanes, SinCosEveryLaneHasTheScalarBits) {
  const std::vector<double> x = arguments(40.0);
  for (const Kernels* k : available()) {
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    int bad = 0;
    for (std::size_t i = 0; i < x.size(); i += kWidth) {
      double s[kWidth], c[kWidth];
      k->sincos(&x[i], s, c);
      for (int l = 0; l < kWidth && bad < 5; ++l) {
        double ws, wc;
        pfmc::fm::sincos(x[i + l], ws, wc);
        if (!same(ws, s[l]) || !same(wc, c[l])) {
          ++bad;
          ADD_FAILURE() << "x = " << x[i + l] << ": sin " << same(ws, s[l]).message() << "; cos " << same(wc, c[l]).message();
        }
      }
    }
  }
}

TEST(Lanes, AtanAndAtan2EveryLaneHasTheScalarBits) {
  const std::vector<double> x = arguments(10.0);
  std::vector<double> y(x.rbegin(), x.rend());  // pairs every sign and magnitude with others
  for (const Kernels* k : available()) {
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    int bad = 0;
    for (std::size_t i = 0; i < x.size() && bad < 5; i += kWidth) {
      double a[kWidth], a2[kWidth];
      k->atan(&x[i], a);
      k->atan2(&y[i], &x[i], a2);
      for (int l = 0; l < kWidth; ++l) {
        const ::testing::AssertionResult r1 = same(pfmc::fm::atan(x[i + l]), a[l]);
        const ::testing::AssertionResult r2 = same(pfmc::fm::atan2(y[i + l], x[i + l]), a2[l]);
        if (!r1 || !r2) {
          ++bad;
          ADD_FAILURE() << "atan(" << x[i + l] << ") " << r1.message() << "; atan2(" << y[i + l] << ", " << x[i + l]
                        << ") " << r2.message();
        }
      }
    }
  }
}

TEST(Lanes, Atan2OfEverySpecialPairHasTheScalarBits) {
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> sv = {0.0, -0.0, inf, -inf, nan, -nan, 1e-310, -1e-310, 1.0, -1.0, 1e300, -1e300, 2e300};
  std::vector<double> ys, xs;
  for (double y : sv)
    for (double x : sv) {
      ys.push_back(y);
      xs.push_back(x);
    }
  while (ys.size() % kWidth != 0) {
    ys.push_back(1.0);
    xs.push_back(2.0);
  }
  for (const Kernels* k : available()) {
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    for (std::size_t i = 0; i < ys.size(); i += kWidth) {
      double r[kWidth];
      k->atan2(&ys[i], &xs[i], r);
      for (int l = 0; l < kWidth; ++l)
        EXPECT_TRUE(same(pfmc::fm::atan2(ys[i + l], xs[i + l]), r[l])) << "atan2(" << ys[i + l] << ", " << xs[i + l] << ")";
    }
  }
}

TEST(Lanes, ExpEveryLaneHasTheScalarBits) {
  const std::vector<double> x = arguments(720.0);
  for (const Kernels* k : available()) {
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    int bad = 0;
    for (std::size_t i = 0; i < x.size() && bad < 5; i += kWidth) {
      double e[kWidth];
      k->exp(&x[i], e);
      for (int l = 0; l < kWidth; ++l) {
        if (!same(pfmc::fm::exp(x[i + l]), e[l])) {
          ++bad;
          ADD_FAILURE() << "exp(" << x[i + l] << ") " << same(pfmc::fm::exp(x[i + l]), e[l]).message();
        }
      }
    }
  }
}

// The actuation kernel against command_from_accel → actuate → air_velocity_mps,
// on random vehicles, states and commands (some lanes inactive, which must be
// left exactly as they were).
TEST(Lanes, ActuateEveryLaneMatchesTheScalarPipeline_Eq1_Eq3_Eq7_Eq8) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto in = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
  const double dt = 0.1;
  for (const Kernels* k : available()) {
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    std::mt19937_64 rng_k(5);  // the same cases for every set
    rng = rng_k;
    int checked = 0, wrapped = 0;
    for (int trial = 0; trial < 20000; ++trial) {
      pfmc::lanes::ActuateBlock b{};
      std::vector<pfmc::VehicleParams> vp(kWidth);
      std::vector<pfmc::VehicleLimits> limits;
      limits.reserve(kWidth);
      std::vector<pfmc::VehicleState> st(kWidth);
      std::vector<pfmc::Vec2> v(kWidth), u(kWidth), w(kWidth);
      std::vector<double> tg(kWidth);
      for (int l = 0; l < kWidth; ++l) {
        pfmc::VehicleParams& p = vp[l];
        p.response_time_s = in(0.05, 2.0);  // some at or below Δt: reached in one step
        p.min_airspeed_mps = in(6.0, 10.0);
        p.max_airspeed_mps = p.min_airspeed_mps + in(1.0, 10.0);
        p.max_turn_rate_rad_s = in(0.1, 1.0);
        p.max_bank_rad = in(0.2, 0.8);
        p.max_gamma_rate_rad_s = in(0.01, 0.5);
        p.max_airspeed_rate_mps2 = in(0.2, 3.0);
        p.steep_glide_ratio = in(1.0, 2.5);
        p.shallow_glide_ratio = p.steep_glide_ratio + in(0.5, 3.0);
        if (trial % 97 == 0) {  // inverted ranges, which validation refuses: still std::clamp's result
          std::swap(p.min_airspeed_mps, p.max_airspeed_mps);
          std::swap(p.steep_glide_ratio, p.shallow_glide_ratio);
        }
        const pfmc::VehicleLimits& lim = limits.emplace_back(p);
        pfmc::lanes::set_vehicle(b, l, lim);
        b.active[l] = u01(rng) < 0.8 ? -1 : 0;
        // Headings near ±π and commands across the cut exercise the wrap.
        st[l].heading_rad = u01(rng) < 0.3 ? (u01(rng) < 0.5 ? 1.0 : -1.0) * in(3.0, 3.14159265358979) : in(-3.14, 3.14);
        st[l].gamma_rad = in(-0.6, 0.0);
        st[l].airspeed_mps = in(0.0, 18.0);  // 0 exercises the 1e-3 floor
        st[l].turn_rate_rad_s = in(-1.0, 1.0);
        v[l] = pfmc::Vec2(in(-20, 20), in(-20, 20));
        u[l] = u01(rng) < 0.05 ? pfmc::Vec2(0.0, 0.0) : pfmc::Vec2(in(-5, 5), in(-5, 5));
        w[l] = u01(rng) < 0.05 ? pfmc::Vec2(v[l]) : pfmc::Vec2(in(-8, 8), in(-8, 8));  // zero air velocity: hold heading
        tg[l] = in(-1.5, 0.2);
        b.v_x_mps[l] = v[l].x();
        b.v_y_mps[l] = v[l].y();
        b.u_x_mps2[l] = u[l].x();
        b.u_y_mps2[l] = u[l].y();
        b.wind_est_x_mps[l] = w[l].x();
        b.wind_est_y_mps[l] = w[l].y();
        b.tan_gamma_cmd[l] = tg[l];
        b.heading_rad[l] = st[l].heading_rad;
        b.gamma_rad[l] = st[l].gamma_rad;
        b.airspeed_mps[l] = st[l].airspeed_mps;
        b.turn_rate_rad_s[l] = st[l].turn_rate_rad_s;
        b.va_x_mps[l] = b.va_y_mps[l] = b.va_z_mps[l] = b.va_h_mps[l] = -7.0;
        b.max_turn_accel_seen_mps2[l] = in(0.0, 3.0);
      }
      const pfmc::lanes::ActuateBlock before = b;
      k->actuate(b, dt);
      for (int l = 0; l < kWidth; ++l) {
        if (!b.active[l]) {  // every output of an inactive lane keeps its bits
          for (auto field : {&pfmc::lanes::ActuateBlock::heading_rad, &pfmc::lanes::ActuateBlock::gamma_rad,
                             &pfmc::lanes::ActuateBlock::airspeed_mps, &pfmc::lanes::ActuateBlock::turn_rate_rad_s,
                             &pfmc::lanes::ActuateBlock::va_x_mps, &pfmc::lanes::ActuateBlock::va_y_mps,
                             &pfmc::lanes::ActuateBlock::va_z_mps, &pfmc::lanes::ActuateBlock::va_h_mps,
                             &pfmc::lanes::ActuateBlock::max_turn_accel_seen_mps2})
            ASSERT_TRUE(same((before.*field)[l], (b.*field)[l])) << "trial " << trial << " lane " << l;
          continue;
        }
        const pfmc::VehicleLimits lim(vp[l]);
        pfmc::VehicleState s = st[l];
        const pfmc::VehicleCommand cmd =
            pfmc::command_from_accel(lim, v[l], u[l], vp[l].response_time_s, w[l], tg[l], s.heading_rad);
        if (std::fabs(cmd.heading_rad - s.heading_rad) > 3.14159265358979) ++wrapped;
        pfmc::actuate(lim, cmd, dt, s);
        double horizontal;
        const pfmc::Vec3 va = pfmc::air_velocity_mps(s, horizontal);
        ASSERT_TRUE(same(s.heading_rad, b.heading_rad[l])) << "trial " << trial << " lane " << l;
        ASSERT_TRUE(same(s.gamma_rad, b.gamma_rad[l])) << "trial " << trial << " lane " << l;
        ASSERT_TRUE(same(s.airspeed_mps, b.airspeed_mps[l])) << "trial " << trial << " lane " << l;
        ASSERT_TRUE(same(s.turn_rate_rad_s, b.turn_rate_rad_s[l])) << "trial " << trial << " lane " << l;
        ASSERT_TRUE(same(va.x(), b.va_x_mps[l]) && same(va.y(), b.va_y_mps[l]) && same(va.z(), b.va_z_mps[l]));
        ASSERT_TRUE(same(horizontal, b.va_h_mps[l]));
        ASSERT_TRUE(same(std::max(before.max_turn_accel_seen_mps2[l], std::abs(s.turn_rate_rad_s) * s.airspeed_mps),
                         b.max_turn_accel_seen_mps2[l]));
        ++checked;
      }
    }
    EXPECT_GT(checked, 100000);
    EXPECT_GT(wrapped, 1000);  // the wrap's lane-by-lane path was taken
  }
}

namespace {

/// The separation loop as simulate() had it before the lanes, one pair at a time.
void pairs_reference(int n, const std::vector<std::int64_t>& active, const std::vector<pfmc::Vec3>& p,
                     const std::vector<pfmc::Vec3>& v, const pfmc::lanes::PairParams& prm, std::vector<pfmc::Vec2>& rep,
                     std::vector<double>& nearest_sq) {
  rep.assign(n, pfmc::Vec2::Zero());
  nearest_sq.assign(n, 1e60);
  const double cut_sq = prm.cutoff_sq_m2, look_sq = prm.lookahead_sq_s2;
  for (int i = 0; i < n; ++i) {
    if (!active[i]) continue;
    for (int j = i + 1; j < n; ++j) {
      if (!active[j]) continue;
      const pfmc::Vec3 dp = p[i] - p[j], dv = v[i] - v[j];
      const double dp2 = dp.squaredNorm(), dv2 = dv.squaredNorm();
      const double excess = dp2 - cut_sq - dv2 * look_sq;
      if (excess > 0.0 && excess * excess > 4.0 * cut_sq * look_sq * dv2) continue;
      const double tstar = dv2 > 1e-12 ? std::clamp(-dp.dot(dv) / dv2, 0.0, prm.lookahead_s) : 0.0;
      const pfmc::Vec3 dstar = dp + dv * tstar;
      const double d2 = dstar.squaredNorm();
      nearest_sq[i] = std::min(nearest_sq[i], d2);
      nearest_sq[j] = std::min(nearest_sq[j], d2);
      if (d2 > cut_sq) continue;
      const double d = std::sqrt(d2);
      pfmc::Vec2 hdir = dstar.head<2>();
      if (hdir.squaredNorm() < 0.25) hdir = dp.head<2>();
      if (hdir.squaredNorm() < 0.25) hdir = pfmc::Vec2(-dv.y(), dv.x());
      double h2 = hdir.squaredNorm();
      if (h2 < 1e-12) {
        hdir = pfmc::Vec2(1.0, 0.0);
        h2 = 1.0;
      }
      const pfmc::Vec2 w = (pfmc::repulsion_weight(d) * d / std::sqrt(h2)) * hdir;
      rep[i] += w;
      rep[j] -= w;
    }
  }
}

}  // namespace

// Every formation size up to twelve (the AVX-512 build keeps up to six in
// registers and takes the general path above), parafoils landed at random,
// and clusters tight enough to reach every fallback direction.
TEST(Lanes, PairsMatchTheOnePairAtATimeLoop_Eq22_Eq23) {
  const pfmc::lanes::PairParams prm{150.0 * 150.0, 4.0, 16.0};
  for (const Kernels* k : available()) {
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    int pushes = 0, stacked = 0;
    for (int trial = 0; trial < 6000; ++trial) {
      const int n = trial % 13;  // 0 and 1: no pairs at all
      const double spread = trial % 5 == 0 ? 0.4 : trial % 5 == 1 ? 400.0 : 80.0;
      std::vector<std::int64_t> active(n);
      std::vector<pfmc::Vec3> p(n), v(n);
      for (int i = 0; i < n; ++i) {
        active[i] = u01(rng) < 0.85 ? -1 : 0;
        p[i] = pfmc::Vec3(spread * u01(rng), spread * u01(rng), 1000.0 + 0.1 * spread * u01(rng));
        v[i] = trial % 7 == 0 ? pfmc::Vec3(10.0, 0.0, -4.0)  // all alike: dv = 0
                              : pfmc::Vec3(8.0 + 6.0 * u01(rng), 4.0 * u01(rng) - 2.0, -3.0 - 2.0 * u01(rng));
      }
      if (trial % 11 == 3 && n > 1) p[1] = p[0];  // exactly stacked
      std::vector<double> px(n), py(n), pz(n), vx(n), vy(n), vz(n);
      // Outputs with a guard on each side: the kernel writes n values, no more.
      constexpr double kGuard = -12345.0;
      std::vector<double> rx_g(n + 16, kGuard), ry_g(n + 16, kGuard), near_g(n + 16, kGuard);
      double *rx = rx_g.data() + 8, *ry = ry_g.data() + 8, *near = near_g.data() + 8;
      for (int i = 0; i < n; ++i) {
        px[i] = p[i].x();
        py[i] = p[i].y();
        pz[i] = p[i].z();
        vx[i] = v[i].x();
        vy[i] = v[i].y();
        vz[i] = v[i].z();
      }
      std::vector<double> scratch(9 * static_cast<std::size_t>(pfmc::lanes::pair_lanes(n)));
      std::vector<std::int64_t> masks(2 * static_cast<std::size_t>(pfmc::lanes::pair_lanes(n)));
      pfmc::lanes::PairIo io;
      io.n_parafoils = n;
      io.active = active.data();
      io.p_x_m = px.data();
      io.p_y_m = py.data();
      io.p_z_m = pz.data();
      io.v_x_mps = vx.data();
      io.v_y_mps = vy.data();
      io.v_z_mps = vz.data();
      io.rep_x_m = rx;
      io.rep_y_m = ry;
      io.nearest_sq_m2 = near;
      io.scratch = scratch.data();
      io.mask_scratch = masks.data();
      k->pairs(io, prm);
      for (int g = 0; g < 8; ++g) {
        for (const std::vector<double>* out : {&rx_g, &ry_g, &near_g}) {
          ASSERT_EQ((*out)[g], kGuard) << "trial " << trial << ": written before the first parafoil";
          ASSERT_EQ((*out)[n + 8 + g], kGuard) << "trial " << trial << ": written past the last parafoil";
        }
      }
      std::vector<pfmc::Vec2> rep;
      std::vector<double> nearest;
      pairs_reference(n, active, p, v, prm, rep, nearest);
      for (int i = 0; i < n; ++i) {
        ASSERT_TRUE(same(rep[i].x(), rx[i])) << "trial " << trial << " n " << n << " parafoil " << i;
        ASSERT_TRUE(same(rep[i].y(), ry[i])) << "trial " << trial << " n " << n << " parafoil " << i;
        ASSERT_TRUE(same(nearest[i], near[i])) << "trial " << trial << " n " << n << " parafoil " << i;
        if (rep[i].x() != 0.0) ++pushes;
        if (active[i] && nearest[i] < 0.25) ++stacked;
      }
    }
    EXPECT_GT(pushes, 10000);
    EXPECT_GT(stacked, 500);  // the fallback directions were needed
  }
}

namespace {

/// simulate()'s scalar events loop, the reference of Kernels::events.
struct ScalarEvents {
  double min_sq = std::numeric_limits<double>::infinity();
  int min_i = -1, min_j = -1, collisions = 0, near_misses = 0;
  std::vector<unsigned char> in_collision, in_near;
  void step(int n, const double* p, int stride, const char* up, double coll_sq, double near_sq) {
    in_collision.resize(static_cast<std::size_t>(n) * n);
    in_near.resize(static_cast<std::size_t>(n) * n);
    for (int i = 0; i < n; ++i) {
      if (!up[i]) continue;
      for (int j = i + 1; j < n; ++j) {
        if (!up[j]) continue;
        const double dx = p[i * stride] - p[j * stride], dy = p[i * stride + 1] - p[j * stride + 1],
                     dz = p[i * stride + 2] - p[j * stride + 2];
        const double d2 = (dx * dx + dy * dy) + dz * dz;
        if (d2 < min_sq) {
          min_sq = d2;
          min_i = i;
          min_j = j;
        }
        const std::size_t ij = static_cast<std::size_t>(i) * n + j;
        const bool coll = d2 < coll_sq, near = d2 < near_sq;
        if (coll && !in_collision[ij]) ++collisions;
        if (near && !in_near[ij]) ++near_misses;
        in_collision[ij] = coll;
        in_near[ij] = near;
      }
    }
  }
};

}  // namespace

// Kernels::events carried over 400 steps of random motion for every
// formation size it takes: the smallest distance, the first pair at it
// (ties are made on purpose) and the collision and near-miss counts equal
// the scalar loop's, with parafoils landing on the way (DESIGN §10).
TEST(Lanes, EventsMatchTheScalarLoopOverManySteps_Sec10) {
  int tested = 0;
  for (const Kernels* k : available()) {
    if (!k->events) continue;
    ++tested;
    for (int n = 2; n <= kWidth; ++n) {
      std::mt19937_64 rng(100 + n);
      std::uniform_real_distribution<double> u(-1.0, 1.0);
      const int stride = 7;  // as simulate() passes &st[0].p_m
      std::vector<double> p(static_cast<std::size_t>(n) * stride, 0.0);
      std::vector<char> up(n, 1);
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) p[i * stride + c] = 30.0 * u(rng);
      ScalarEvents ref;
      pfmc::lanes::EventsIo io;
      io.n_parafoils = n;
      io.p_m = p.data();
      io.p_stride = stride;
      io.airborne = up.data();
      io.collision_sq_m2 = 5.0 * 5.0;
      io.near_miss_sq_m2 = 15.0 * 15.0;
      double min_sq = std::numeric_limits<double>::infinity();
      int min_pair = -1, collisions = 0, near_misses = 0;
      for (int step = 0; step < 400; ++step) {
        for (int i = 0; i < n; ++i)
          for (int c = 0; c < 3; ++c) p[i * stride + c] += 2.0 * u(rng);
        if (step == 5 && n >= 3) {
          // Parafoils 0, 1, 2 in a line at exactly δ = 2⁻¹⁰ m: pairs (0, 1) and
          // (1, 2) tie at a new minimum, and the first of them must be recorded.
          const double delta = 1.0 / 1024.0;
          for (int i = 0; i < 3; ++i) {
            p[i * stride] = 8.0 + i * delta;
            p[i * stride + 1] = 4.0;
            p[i * stride + 2] = 2.0;
          }
        }
        if (step % 60 == 30) {  // parafoil 1 right next to parafoil 0: a collision, then it drifts off
          for (int c = 0; c < 3; ++c) p[stride + c] = p[c] + 1.0;
        }
        if (step == 250 && n > 2) up[n / 2] = 0;  // a landing
        ref.step(n, p.data(), stride, up.data(), io.collision_sq_m2, io.near_miss_sq_m2);
        k->events(io);
        if (io.min_sq_m2 < min_sq) {
          min_sq = io.min_sq_m2;
          min_pair = io.min_pair;
        }
        ASSERT_TRUE(same(ref.min_sq, min_sq)) << pfmc::lanes::isa_name(k->isa) << " n " << n << " step " << step;
        ASSERT_GE(min_pair, 0);
        int s = 0, pi = -1, pj = -1;
        for (int i = 0; i < n; ++i)
          for (int j = i + 1; j < n; ++j, ++s)
            if (s == min_pair) pi = i, pj = j;
        ASSERT_EQ(ref.min_i, pi) << pfmc::lanes::isa_name(k->isa) << " n " << n << " step " << step;
        ASSERT_EQ(ref.min_j, pj);
        if (step == 5 && n >= 3) {
          ASSERT_EQ(pi, 0) << "the tie at δ: the first pair";
          ASSERT_EQ(pj, 1);
        }
        collisions += io.new_collisions;
        near_misses += io.new_near_misses;
        ASSERT_EQ(ref.collisions, collisions) << pfmc::lanes::isa_name(k->isa) << " n " << n << " step " << step;
        ASSERT_EQ(ref.near_misses, near_misses);
      }
      EXPECT_GT(ref.collisions, 0) << "the walk should bring some pair within the collision distance";
    }
  }
  std::printf("events kernel tested on %d instruction set(s)\n", tested);
}

// Kernels::guide: the followers' traction has the bits of traction_mps and
// ω·loiter_direction (Eq. 10 and the loiter field of docs/model.md), at the
// aim and at the loiter centre too, and a follower the kernel does not send
// to the scalar search is one ObstacleFinder::find finds nothing for (§4).
TEST(Lanes, GuideMatchesTheTractionAndTheObstacleSearch_Eq10_Sec4) {
  pfmc::TerrainParams terrain;
  terrain.base_m = 0.0;
  terrain.peaks = {{-800.0, 300.0, 900.0, 250.0, 200.0, 0.0}, {200.0, -500.0, 800.0, 180.0, 180.0, 0.0},
                   {1500.0, 1500.0, 300.0, 400.0, 150.0, 0.0}};
  const pfmc::ObstacleFinder finder(terrain);
  pfmc::SvvParams svv;
  const double reach = svv.buffer_m;
  int tested = 0, searched = 0;
  for (const Kernels* k : available()) {
    if (!k->guide) continue;
    ++tested;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const int stride = 7;
    for (int trial = 0; trial < 3000; ++trial) {
      const int n = 2 + trial % (kWidth - 1);
      std::vector<double> p(static_cast<std::size_t>(n) * stride), off(2 * n), aim(2 * n);
      std::vector<char> up(n);
      for (int i = 0; i < n; ++i) {
        p[i * stride] = 2500.0 * u(rng);
        p[i * stride + 1] = 2500.0 * u(rng);
        p[i * stride + 2] = 1000.0 + 1000.0 * u(rng);
        off[2 * i] = 100.0 * u(rng);
        off[2 * i + 1] = 100.0 * u(rng);
        aim[2 * i] = off[2 * i];
        aim[2 * i + 1] = off[2 * i + 1];
        up[i] = u(rng) > -0.8;
      }
      const pfmc::lanes::TractionMode mode = static_cast<pfmc::lanes::TractionMode>(trial % 3);
      pfmc::lanes::GuideParams gp{};
      gp.mode = mode;
      gp.omega_mps = svv.omega_mps;
      gp.point_x_m = 300.0 * u(rng);
      gp.point_y_m = 300.0 * u(rng);
      gp.radius_m = 150.0;
      gp.counterclockwise = trial % 2 == 0;
      gp.clearance_m = terrain.clearance_margin_m;
      gp.base_m = terrain.base_m;
      gp.reach_m = reach;
      if (trial % 50 == 1) {  // follower 1 on the loiter centre, or on the point or aim it is pulled to
        const bool to_aim = mode == pfmc::lanes::TractionMode::to_aim;
        p[stride] = to_aim ? aim[2] : gp.point_x_m + off[2];
        p[stride + 1] = to_aim ? aim[3] : gp.point_y_m + off[3];
      }
      std::vector<double> pc(7 * terrain.peaks.size());
      const int np = static_cast<int>(terrain.peaks.size());
      for (int q = 0; q < np; ++q) {
        pc[q] = terrain.peaks[q].x_m;
        pc[np + q] = terrain.peaks[q].y_m;
        pc[2 * np + q] = finder.inv_xs(q);
        pc[3 * np + q] = finder.inv_ys(q);
        pc[4 * np + q] = terrain.peaks[q].height_m;
        pc[5 * np + q] = finder.scale_m(q);
        pc[6 * np + q] = finder.widest_m(q);
      }
      alignas(64) double tx[kWidth], ty[kWidth];
      pfmc::lanes::GuideIo io;
      io.n_parafoils = n;
      io.airborne = up.data();
      io.p_m = p.data();
      io.p_stride = stride;
      io.land_off_m = off.data();
      io.aim_m = aim.data();
      io.n_peaks = np;
      io.peak_x_m = pc.data();
      io.peak_y_m = pc.data() + np;
      io.peak_inv_xs = pc.data() + 2 * np;
      io.peak_inv_ys = pc.data() + 3 * np;
      io.peak_height_m = pc.data() + 4 * np;
      io.peak_scale_m = pc.data() + 5 * np;
      io.peak_widest_m = pc.data() + 6 * np;
      io.v_t_x_mps = tx;
      io.v_t_y_mps = ty;
      const unsigned search = k->guide(io, gp);
      for (int i = 0; i < n; ++i) {  // the leader is lane 0
        const pfmc::Vec2 x(p[i * stride], p[i * stride + 1]), o(off[2 * i], off[2 * i + 1]);
        pfmc::Vec2 want;
        if (mode == pfmc::lanes::TractionMode::loiter) {
          want = svv.omega_mps * pfmc::loiter_direction(x - o, pfmc::Vec2(gp.point_x_m, gp.point_y_m), gp.radius_m,
                                                        gp.counterclockwise);
        } else if (mode == pfmc::lanes::TractionMode::to_offset) {
          want = pfmc::traction_mps(svv, x, pfmc::Vec2(gp.point_x_m, gp.point_y_m) + o);
        } else {
          want = pfmc::traction_mps(svv, x, pfmc::Vec2(aim[2 * i], aim[2 * i + 1]));
        }
        ASSERT_TRUE(same(want.x(), tx[i])) << pfmc::lanes::isa_name(k->isa) << " trial " << trial << " lane " << i;
        ASSERT_TRUE(same(want.y(), ty[i])) << pfmc::lanes::isa_name(k->isa) << " trial " << trial << " lane " << i;
        pfmc::Obstacle obs[8];
        const int found = finder.find(x, p[i * stride + 2], reach, obs);
        const bool sent = (search >> i & 1u) != 0;
        if (!up[i]) {
          EXPECT_FALSE(sent) << "a landed parafoil is never searched";
        } else if (!sent) {
          ASSERT_EQ(found, 0) << pfmc::lanes::isa_name(k->isa) << " trial " << trial << " lane " << i;
        }
        searched += sent;
      }
    }
  }
  std::printf("guide kernel tested on %d instruction set(s); %d lanes sent to the search\n", tested, searched);
  if (tested > 0) {
    EXPECT_GT(searched, 100) << "the positions should bring followers within reach of a peak";
  }
}

namespace {

/// simulate()'s ground_speed_along (core/simulate.cpp), for the reference below.
double ground_speed_along(const pfmc::Vec2& d, double va_mps, const pfmc::Vec2& w_mps) {
  const double along = w_mps.dot(d);
  const double cross = w_mps.x() * d.y() - w_mps.y() * d.x();
  return std::max(0.5, along + std::sqrt(std::max(0.0, va_mps * va_mps - cross * cross)));
}

}  // namespace

// The control kernel against simulate()'s scalar control stage and then the
// scalar actuation: the leader (lane 0) toward v_d, the followers by Eq. 18
// with the limits and priorities, random graphs, landed neighbours, vanishing
// resultants, avoidance and separation priorities on and off.
TEST(Lanes, ControlMatchesTheScalarCommandsAndActuation_Eq18_Eq21_Eq22) {
  int tested = 0;
  for (const Kernels* k : available()) {
    if (!k->control_actuate) continue;
    SCOPED_TRACE(pfmc::lanes::isa_name(k->isa));
    ++tested;
    std::mt19937_64 rng(17);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    auto in = [&](double lo, double hi) { return lo + (hi - lo) * u01(rng); };
    const double dt = 0.1;
    int checked = 0, avoiding = 0, crowded = 0, still = 0;
    for (int trial = 0; trial < 4000; ++trial) {
      const int n = 1 + static_cast<int>(rng() % kWidth);
      pfmc::FormationParams F;
      F.k_position_s2 = in(0.01, 0.2);
      F.max_formation_accel_mps2 = in(0.5, 4.0);
      F.lambda_s = in(0.2, 1.0);
      F.eta_s = in(0.1, 0.6);
      F.k_v_s = in(0.2, 1.0);
      F.rho0 = in(0.01, 0.05);
      for (int i = 0; i < n; ++i) F.offsets_m.emplace_back(i == 0 ? 0.0 : in(-150, 150), i == 0 ? 0.0 : in(-150, 150));
      std::size_t max_in = 0;
      for (int i = 0; i < n; ++i) {
        if (i == 0 && trial % 5 != 0) continue;  // now and then an edge into the leader, which it ignores
        const int m = n == 1 ? 0 : 1 + static_cast<int>(rng() % std::min(3, n - 1));
        std::vector<int> from;
        while (static_cast<int>(from.size()) < m) {
          const int j = static_cast<int>(rng() % n);
          if (j != i && std::find(from.begin(), from.end(), j) == from.end()) from.push_back(j);
        }
        for (int j : from) F.edges.push_back({i, j, in(0.5, 2.0)});
        max_in = std::max(max_in, from.size());
      }
      const pfmc::Graph graph = pfmc::Graph::build(n, F.edges);

      // Per-parafoil inputs as simulate() keeps them; lanes past n hold 1.0 in the kernel.
      std::vector<pfmc::VehicleParams> vp(kWidth);
      std::vector<pfmc::Vec2> x(n), v(n), V(n), w(n);
      std::vector<double> rep_x(kWidth, 0.0), rep_y(kWidth, 0.0), nsq(kWidth, 1e60), aw(n), trim_h(n), h(n), vh(n);
      std::vector<char> up(n);
      std::vector<pfmc::VehicleState> st(n);
      pfmc::lanes::ActuateBlock b{};
      std::vector<pfmc::VehicleLimits> limits;
      limits.reserve(kWidth);
      for (int l = 0; l < kWidth; ++l) {
        pfmc::VehicleParams& p = vp[l];
        p.response_time_s = in(0.5, 2.0);
        p.min_airspeed_mps = in(8.0, 10.0);
        p.max_airspeed_mps = p.min_airspeed_mps + in(2.0, 6.0);
        p.max_turn_rate_rad_s = in(0.2, 0.5);
        p.max_gamma_rate_rad_s = in(0.05, 0.2);
        pfmc::lanes::set_vehicle(b, l, limits.emplace_back(p));
        b.heading_rad[l] = in(-3.1, 3.1);
        b.gamma_rad[l] = in(-0.5, -0.1);
        b.airspeed_mps[l] = in(9.0, 13.0);
      }
      for (int i = 0; i < n; ++i) {
        up[i] = i == 0 || u01(rng) < 0.85;  // the leader flies
        x[i] = pfmc::Vec2(in(-2000, 2000), in(-2000, 2000));
        v[i] = pfmc::Vec2(in(-15, 15), in(-15, 15));
        V[i] = u01(rng) < 0.03 ? pfmc::Vec2(1e-12, -1e-12) : pfmc::Vec2(in(-12, 12), in(-12, 12));
        w[i] = pfmc::Vec2(in(-6, 6), in(-6, 6));
        rep_x[i] = u01(rng) < 0.5 ? 0.0 : in(-30, 30);
        rep_y[i] = rep_x[i] == 0.0 ? 0.0 : in(-30, 30);
        nsq[i] = u01(rng) < 0.3 ? in(0.0, 2000.0) : in(1600.0, 1e6);
        aw[i] = u01(rng) < 0.6 ? 0.0 : u01(rng) < 0.2 ? 1.0 : in(0.0, 1.0);
        trim_h[i] = in(9.0, 12.0);
        h[i] = u01(rng) < 0.05 ? -3.0 : in(0.0, 2000.0);
        vh[i] = u01(rng) < 0.02 ? 0.0 : in(8.0, 13.0);
        st[i].heading_rad = b.heading_rad[i];
        st[i].gamma_rad = b.gamma_rad[i];
        st[i].airspeed_mps = b.airspeed_mps[i];
        still += i > 0 && V[i].squaredNorm() <= 1e-18;
        avoiding += aw[i] > 0.0;
        crowded += nsq[i] < F.separation_full_m * F.separation_full_m;
      }
      // The in-edge slots as simulate()'s constructor lays them out.
      const std::size_t slots = std::max<std::size_t>(max_in, 1) * kWidth;
      std::vector<std::int32_t> in_from(slots, -1);
      std::vector<double> in_weight(slots, 0.0), in_off_x(slots, 0.0), in_off_y(slots, 0.0);
      for (int i = 0; i < n; ++i) {
        for (std::size_t e = 0; e < graph.in[i].size(); ++e) {
          const std::size_t at = e * kWidth + i;
          in_from[at] = graph.in[i][e].from;
          in_weight[at] = graph.in[i][e].weight;
          in_off_x[at] = (F.offsets_m[i] - F.offsets_m[graph.in[i][e].from]).x();
          in_off_y[at] = (F.offsets_m[i] - F.offsets_m[graph.in[i][e].from]).y();
        }
      }
      pfmc::lanes::ControlIo io;
      io.n_parafoils = n;
      io.n_in_slots = static_cast<int>(max_in);
      io.airborne = up.data();
      io.x_m = x.data()->data();
      io.v_mps = v.data()->data();
      io.svv_mps = V.data()->data();
      io.wind_est_mps = w.data()->data();
      io.rep_x_m = rep_x.data();
      io.rep_y_m = rep_y.data();
      io.nearest_sq_m2 = nsq.data();
      io.avoid_w = aw.data();
      io.trim_h_mps = trim_h.data();
      io.height_m = h.data();
      io.va_h_mps = vh.data();
      io.heading_rad = b.heading_rad;
      io.heading_stride = 1;
      io.in_from = in_from.data();
      io.in_weight = in_weight.data();
      io.in_offset_x_m = in_off_x.data();
      io.in_offset_y_m = in_off_y.data();
      pfmc::lanes::ControlParams cp{};
      cp.k_position_s2 = F.k_position_s2;
      cp.max_formation_accel_mps2 = F.max_formation_accel_mps2;
      cp.lambda_s = F.lambda_s;
      cp.eta_s = F.eta_s;
      cp.k_v_s = F.k_v_s;
      cp.rho0 = F.rho0;
      cp.separation_full_m = F.separation_full_m;
      cp.separation_zero_m = F.separation_zero_m;
      cp.separation_full_sq_m2 = F.separation_full_m * F.separation_full_m;
      const pfmc::Vec2 v_d(in(-12, 12), in(-12, 12)), v_d_dot(in(-3, 3), in(-3, 3));
      cp.v_d_x_mps = v_d.x();
      cp.v_d_y_mps = v_d.y();
      cp.v_d_dot_x_mps2 = v_d_dot.x();
      cp.v_d_dot_y_mps2 = v_d_dot.y();
      cp.lead_distance_m = u01(rng) < 0.05 ? 0.3 : in(1.0, 5000.0);
      cp.inv_lead_ground_speed = 1.0 / std::max(v[0].norm(), 0.5);
      cp.leader_slope_fixed = u01(rng) < 0.3;
      cp.leader_tan_gamma_cmd = -1.0 / 2.2;
      for (int l = 0; l < kWidth; ++l) b.active[l] = l < n && up[l] ? -1 : 0;

      const pfmc::lanes::ActuateBlock before = b;
      k->control_actuate(io, cp, b, dt);

      for (int i = 0; i < n; ++i) {
        if (!up[i]) {
          ASSERT_TRUE(same(before.heading_rad[i], b.heading_rad[i])) << "a landed lane is left alone";
          continue;
        }
        // Run::control's scalar code for parafoil i.
        pfmc::Vec2 u_i;
        double tg;
        const double gs = v[i].norm();
        if (i == 0) {
          u_i = pfmc::velocity_term_mps2(F.lambda_s, 0.0, v[0], pfmc::Vec2::Zero(), v_d, v_d_dot) +
                pfmc::obstacle_term_mps2(aw[0] * F.k_v_s, F.rho0, V[0], pfmc::Vec2(rep_x[0], rep_y[0]));
          tg = cp.leader_slope_fixed ? cp.leader_tan_gamma_cmd
                                     : pfmc::glide_slope_command_tan(h[0], cp.lead_distance_m, gs, vh[0]);
        } else {
          const double V_sq = V[i].squaredNorm();
          const pfmc::Vec2 dir = V_sq > 1e-18 ? pfmc::Vec2(V[i] * (1.0 / std::sqrt(V_sq)))
                                              : pfmc::Vec2(std::cos(st[i].heading_rad), std::sin(st[i].heading_rad));
          pfmc::FollowerInputs fi;
          fi.consensus_error_m = pfmc::consensus_error_m(graph, i, x.data(), F.offsets_m.data(), up.data());
          fi.consensus_velocity_mps = pfmc::consensus_velocity_mps(graph, i, v.data(), up.data());
          fi.v_mps = v[i];
          fi.v_d_mps = v_d;
          fi.v_d_dot_mps2 = v_d_dot;
          fi.svv_mps = V[i];
          fi.v_svv_mps = dir * ground_speed_along(dir, trim_h[i], w[i]);
          fi.repulsion_sum_m = pfmc::Vec2(rep_x[i], rep_y[i]);
          fi.avoidance_weight = aw[i];
          fi.nearest_m = nsq[i] < cp.separation_full_sq_m2 ? std::sqrt(nsq[i]) : F.separation_full_m;
          u_i = pfmc::follower_command_mps2(F, fi);
          tg = pfmc::glide_slope_command_tan(h[i], cp.lead_distance_m * gs * cp.inv_lead_ground_speed, gs, vh[i]);
        }
        // Then the actuation stage.
        pfmc::VehicleState s = st[i];
        const pfmc::VehicleCommand cmd =
            pfmc::command_from_accel(limits[i], v[i], u_i, vp[i].response_time_s, w[i], tg, s.heading_rad);
        pfmc::actuate(limits[i], cmd, dt, s);
        double horizontal;
        const pfmc::Vec3 va = pfmc::air_velocity_mps(s, horizontal);
        ASSERT_TRUE(same(s.heading_rad, b.heading_rad[i])) << "trial " << trial << " lane " << i << " of " << n;
        ASSERT_TRUE(same(s.gamma_rad, b.gamma_rad[i])) << "trial " << trial << " lane " << i << " of " << n;
        ASSERT_TRUE(same(s.airspeed_mps, b.airspeed_mps[i])) << "trial " << trial << " lane " << i << " of " << n;
        ASSERT_TRUE(same(va.x(), b.va_x_mps[i]) && same(va.y(), b.va_y_mps[i]) && same(va.z(), b.va_z_mps[i]))
            << "trial " << trial << " lane " << i << " of " << n;
        ASSERT_TRUE(same(horizontal, b.va_h_mps[i])) << "trial " << trial << " lane " << i << " of " << n;
        ++checked;
      }
    }
    EXPECT_GT(checked, 12000);
    EXPECT_GT(still, 100);     // the heading fallback, lane by lane
    EXPECT_GT(avoiding, 5000);  // a_i > 0
    EXPECT_GT(crowded, 3000);   // the separation priority
  }
  std::printf("control kernel tested on %d instruction set(s)\n", tested);
}
