// The vector stages (core/lanes.hpp) are core/stages.hpp's equations
// instantiated once per instruction set. Every instantiation this processor
// runs must give the generic (one double at a time) instantiation's bits, on
// inputs that take every branch: the rare ones (angles to wrap, a zero air
// command, arguments the elementary functions send to <cmath>, stacked
// parafoils) as well as the usual. A set the processor lacks is reported,
// and PFMC_EXPECT_ISAS (set by tests/CMakeLists.txt from /proc/cpuinfo)
// turns a set that should have run but did not into a failure.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/fastmath.hpp"
#include "core/lanes.hpp"
#include "core/vehicle.hpp"

namespace {

using pfmc::lanes::Isa;
using pfmc::lanes::Kernels;
constexpr int kW = pfmc::lanes::kWidth;

const Kernels& generic() { return *pfmc::lanes::kernels_for(Isa::generic); }

/// The vector sets this processor runs; the others are reported.
std::vector<const Kernels*> vector_sets() {
  std::vector<const Kernels*> out;
  for (Isa isa : {Isa::avx2, Isa::avx512}) {
    if (const Kernels* k = pfmc::lanes::kernels_for(isa)) {
      out.push_back(k);
    } else {
      std::cout << "NOTE: " << pfmc::lanes::isa_name(isa) << " not tested: this processor cannot run it\n";
    }
  }
  return out;
}

bool same_bits(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }

#define EXPECT_BITS(a, b, what) \
  EXPECT_TRUE(same_bits((a), (b))) << (what) << ": " << std::hexfloat << (a) << " vs " << (b)

TEST(Lanes, EveryInstructionSetThisProcessorHasRuns) {
  // What the processor reports, read independently of the kernels' own test.
  const char* expect = std::getenv("PFMC_EXPECT_ISAS");
  ASSERT_NE(expect, nullptr) << "PFMC_EXPECT_ISAS is set by tests/CMakeLists.txt";
  std::istringstream in(expect);  // comma-separated
  std::string name;
  int n = 0;
  while (std::getline(in, name, ',')) {
    Isa isa{};
    ASSERT_TRUE(pfmc::lanes::parse_isa(name.c_str(), isa)) << name;
    const Kernels* k = pfmc::lanes::kernels_for(isa);
    ASSERT_NE(k, nullptr) << name << " is in /proc/cpuinfo but its kernels do not run";
    EXPECT_EQ(k->isa, isa);
    EXPECT_EQ(k->lanes, isa == Isa::generic ? 1 : isa == Isa::avx2 ? 4 : 8);
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(Lanes, ElementaryFunctionsHaveTheScalarBitsOnEveryLane) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> wide(-40.0, 40.0), huge(-1e9, 1e9), exp_arg(-800.0, 800.0);
  const double specials[] = {0.0, -0.0, 1e-300, -1e-300, std::numeric_limits<double>::infinity(),
                             -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(),
                             0.78539816339744828, 2.4142135623730950, 0.66, 1e300, -1e300, 708.0, -708.5};
  const auto sets = vector_sets();
  for (int trial = 0; trial < 4000; ++trial) {
    double x[kW], y[kW];
    for (int l = 0; l < kW; ++l) {
      const int kind = static_cast<int>(rng() % 4);
      x[l] = kind == 0 ? specials[rng() % std::size(specials)] : kind == 1 ? huge(rng) : kind == 2 ? exp_arg(rng) : wide(rng);
      y[l] = rng() % 5 == 0 ? specials[rng() % std::size(specials)] : wide(rng);
    }
    double s0[kW], c0[kW], a0[kW], t0[kW], e0[kW];
    generic().sincos(x, s0, c0);
    generic().atan(x, a0);
    generic().atan2(y, x, t0);
    generic().exp(x, e0);
    for (int l = 0; l < kW; ++l) {  // the generic lanes are the scalar routines
      double s, c;
      pfmc::fm::sincos(x[l], s, c);
      EXPECT_BITS(s0[l], s, "sin");
      EXPECT_BITS(c0[l], c, "cos");
      EXPECT_BITS(a0[l], pfmc::fm::atan(x[l]), "atan");
      EXPECT_BITS(t0[l], pfmc::fm::atan2(y[l], x[l]), "atan2");
      EXPECT_BITS(e0[l], pfmc::fm::exp(x[l]), "exp");
    }
    for (const Kernels* k : sets) {
      double s1[kW], c1[kW], a1[kW], t1[kW], e1[kW];
      k->sincos(x, s1, c1);
      k->atan(x, a1);
      k->atan2(y, x, t1);
      k->exp(x, e1);
      for (int l = 0; l < kW; ++l) {
        const std::string at = std::string(pfmc::lanes::isa_name(k->isa)) + " x=" + std::to_string(x[l]);
        EXPECT_BITS(s1[l], s0[l], "sin " + at);
        EXPECT_BITS(c1[l], c0[l], "cos " + at);
        EXPECT_BITS(a1[l], a0[l], "atan " + at);
        EXPECT_BITS(t1[l], t0[l], "atan2 " + at);
        EXPECT_BITS(e1[l], e0[l], "exp " + at);
      }
    }
  }
}

/// The actuation's 26 columns for n parafoils (padded).
struct ActuateCase {
  explicit ActuateCase(int n_) : n(n_), cols(26 * static_cast<std::size_t>(pfmc::lanes::padded(n_))), active(pfmc::lanes::padded(n_)) {
    const std::size_t np = pfmc::lanes::padded(n);
    auto c = [&](int k) { return cols.data() + k * np; };
    io.n_parafoils = n;
    io.active = active.data();
    io.horizon_s = c(0);
    io.inv_response_time_s = c(1);
    io.tan_gamma_steep = c(2);
    io.tan_gamma_shallow = c(3);
    io.min_airspeed_mps = c(4);
    io.max_airspeed_mps = c(5);
    io.max_turn_accel_mps2 = c(6);
    io.max_turn_rate_rad_s = c(7);
    io.max_gamma_rate_rad_s = c(8);
    io.max_airspeed_rate_mps2 = c(9);
    io.v_x_mps = c(10);
    io.v_y_mps = c(11);
    io.u_x_mps2 = c(12);
    io.u_y_mps2 = c(13);
    io.wind_est_x_mps = c(14);
    io.wind_est_y_mps = c(15);
    io.tan_gamma_cmd = c(16);
    io.heading_rad = c(17);
    io.gamma_rad = c(18);
    io.airspeed_mps = c(19);
    io.turn_rate_rad_s = c(20);
    io.va_x_mps = c(21);
    io.va_y_mps = c(22);
    io.va_z_mps = c(23);
    io.va_h_mps = c(24);
    io.max_turn_accel_seen_mps2 = c(25);
  }
  ActuateCase(const ActuateCase& o) : ActuateCase(o.n) {
    cols = o.cols;
    active = o.active;
  }
  double& at(int col, int i) { return cols[col * static_cast<std::size_t>(pfmc::lanes::padded(n)) + i]; }
  int n;
  std::vector<double> cols;
  std::vector<std::int64_t> active;
  pfmc::lanes::ActuateIo io;
};

TEST(Lanes, ActuationOfEveryInstructionSetHasTheGenericBits_Eq1_Eq7_Eq8) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto sets = vector_sets();
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 20);
    ActuateCase base(n);
    for (int i = 0; i < pfmc::lanes::padded(n); ++i) {
      base.active[i] = i < n && rng() % 6 != 0 ? -1 : 0;
      const double tau = rng() % 8 == 0 ? 0.05 : 0.5 + 2.0 * u01(rng);  // Δt ≥ τ takes the other gain
      base.at(0, i) = tau;
      base.at(1, i) = 1.0 / tau;
      base.at(2, i) = -1.0 / (1.2 + u01(rng));
      base.at(3, i) = -1.0 / (2.5 + 2.0 * u01(rng));
      base.at(4, i) = 8.0 + u01(rng);
      base.at(5, i) = 13.0 + 3.0 * u01(rng);
      base.at(6, i) = 3.0 + 6.0 * u01(rng);  // bank- or rate-limited, by airspeed
      base.at(7, i) = 0.2 + 0.3 * u01(rng);
      base.at(8, i) = 0.05 + 0.1 * u01(rng);
      base.at(9, i) = 0.5 + u01(rng);
      for (int k = 10; k < 16; ++k) base.at(k, i) = 30.0 * (u01(rng) - 0.5);
      if (rng() % 10 == 0) {  // zero air command: the heading is held
        base.at(12, i) = base.at(13, i) = 0.0;
        base.at(14, i) = base.at(10, i);
        base.at(15, i) = base.at(11, i);
      }
      base.at(16, i) = -1.5 * u01(rng) + 0.1;                     // slope commands beyond either limit
      base.at(17, i) = rng() % 7 == 0 ? 40.0 * (u01(rng) - 0.5)   // headings to wrap
                                      : 6.2 * (u01(rng) - 0.5);
      base.at(18, i) = -0.6 * u01(rng);
      base.at(19, i) = rng() % 15 == 0 ? 0.0 : 8.0 + 8.0 * u01(rng);
      base.at(25, i) = 2.0 * u01(rng);
    }
    ActuateCase ref(base);
    const double dt = rng() % 5 == 0 ? 0.25 : 0.1;
    for (int step = 0; step < 3; ++step) generic().actuate(ref.io, dt);
    for (const Kernels* k : sets) {
      ActuateCase got(base);
      for (int step = 0; step < 3; ++step) k->actuate(got.io, dt);
      for (int col = 17; col < 26; ++col)
        for (int i = 0; i < n; ++i)
          EXPECT_BITS(got.at(col, i), ref.at(col, i),
                      std::string(pfmc::lanes::isa_name(k->isa)) + " column " + std::to_string(col) + " parafoil " +
                          std::to_string(i) + " of " + std::to_string(n));
    }
    // Inactive parafoils are left alone.
    for (int i = 0; i < n; ++i) {
      if (base.active[i]) continue;
      for (int col = 17; col < 26; ++col) EXPECT_BITS(ref.at(col, i), base.at(col, i), "inactive parafoil changed");
    }
  }
}

TEST(Lanes, GenericActuationIsTheScalarPipeline_Eq1_Eq7_Eq8) {
  // core/vehicle.cpp's functions are the same equations at V = double: one
  // step through them gives the generic kernel's state.
  pfmc::VehicleParams vp;
  vp.response_time_s = 1.3;
  vp.min_airspeed_mps = 9.0;
  vp.max_airspeed_mps = 14.0;
  vp.max_turn_rate_rad_s = 0.35;
  vp.max_bank_rad = 0.7;
  vp.max_gamma_rate_rad_s = 0.1;
  vp.max_airspeed_rate_mps2 = 1.0;
  vp.shallow_glide_ratio = 3.0;
  vp.steep_glide_ratio = 1.5;
  const pfmc::VehicleLimits lim(vp);
  ActuateCase c(1);
  c.active[0] = -1;
  const double col[17] = {vp.response_time_s, lim.inv_response_time_s, lim.tan_gamma_steep, lim.tan_gamma_shallow,
                          vp.min_airspeed_mps, vp.max_airspeed_mps, lim.max_turn_accel_mps2, vp.max_turn_rate_rad_s,
                          vp.max_gamma_rate_rad_s, vp.max_airspeed_rate_mps2, 11.0, -4.0, 0.7, 1.9, 2.0, -1.0, -0.45};
  for (int k = 0; k < 17; ++k) c.at(k, 0) = col[k];
  c.at(17, 0) = 3.0;  // heading near π: the command wraps
  c.at(18, 0) = -0.3;
  c.at(19, 0) = 12.0;
  generic().actuate(c.io, 0.1);

  pfmc::VehicleState s;
  s.heading_rad = 3.0;
  s.gamma_rad = -0.3;
  s.airspeed_mps = 12.0;
  const pfmc::VehicleCommand cmd =
      pfmc::command_from_accel(lim, {11.0, -4.0}, {0.7, 1.9}, vp.response_time_s, {2.0, -1.0}, -0.45, s.heading_rad);
  pfmc::actuate(lim, cmd, 0.1, s);
  double h;
  const pfmc::Vec3 va = pfmc::air_velocity_mps(s, h);
  EXPECT_BITS(c.at(17, 0), s.heading_rad, "heading");
  EXPECT_BITS(c.at(18, 0), s.gamma_rad, "gamma");
  EXPECT_BITS(c.at(19, 0), s.airspeed_mps, "airspeed");
  EXPECT_BITS(c.at(20, 0), s.turn_rate_rad_s, "turn rate");
  EXPECT_BITS(c.at(21, 0), va.x(), "va x");
  EXPECT_BITS(c.at(22, 0), va.y(), "va y");
  EXPECT_BITS(c.at(23, 0), va.z(), "va z");
  EXPECT_BITS(c.at(24, 0), h, "va h");
  // And the physics, by hand: the command turns toward atan2 of the air
  // command, so the heading moves the short way round through π, at the rate limit.
  EXPECT_LT(s.turn_rate_rad_s, 0.0);
  EXPECT_NEAR(std::fabs(s.turn_rate_rad_s), std::min(vp.max_turn_rate_rad_s, lim.max_turn_accel_mps2 / 12.0), 1e-12);
}

struct PairCase {
  int n;
  std::vector<std::int64_t> active;
  std::vector<double> p, v, out, scratch;
  std::vector<std::int64_t> masks;
  std::vector<std::int32_t> first, second;
  pfmc::lanes::PairIo io;
  explicit PairCase(int n_) : n(n_), active(pfmc::lanes::padded(n_)), p(3 * n_), v(3 * n_), out(3 * n_) {
    const int np = n * (n - 1) / 2;
    scratch.resize(9 * static_cast<std::size_t>(pfmc::lanes::padded(np)));
    masks.resize(2 * static_cast<std::size_t>(pfmc::lanes::padded(np)));
  }
  void all_pairs() {
    first.clear();
    second.clear();
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j) {
        first.push_back(i);
        second.push_back(j);
      }
  }
  void wire() {
    io.n_parafoils = n;
    io.active = active.data();
    io.p_x_m = p.data();
    io.p_y_m = p.data() + n;
    io.p_z_m = p.data() + 2 * n;
    io.v_x_mps = v.data();
    io.v_y_mps = v.data() + n;
    io.v_z_mps = v.data() + 2 * n;
    io.n_pairs = static_cast<int>(first.size());
    io.first = first.data();
    io.second = second.data();
    io.scratch = scratch.data();
    io.mask_scratch = masks.data();
    io.rep_x_m = out.data();
    io.rep_y_m = out.data() + n;
    io.nearest_sq_m2 = out.data() + 2 * n;
  }
};

TEST(Lanes, SeparationOfEveryInstructionSetHasTheGenericBits_Eq22_Eq23) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const auto sets = vector_sets();
  const pfmc::lanes::PairParams prm{60.0 * 60.0, 4.0, 16.0};
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 2 + static_cast<int>(rng() % 30);
    PairCase c(n);
    const double spread = 20.0 + 400.0 * u01(rng);
    for (int i = 0; i < n; ++i) {
      c.active[i] = rng() % 8 == 0 ? 0 : -1;
      for (int d = 0; d < 3; ++d) c.p[d * n + i] = spread * u01(rng);
      c.v[i] = 12.0 + 3.0 * u01(rng);
      c.v[n + i] = 3.0 * (u01(rng) - 0.5);
      c.v[2 * n + i] = -4.0 - u01(rng);
      if (i > 0 && rng() % 6 == 0) {  // stacked on the one before, and on a parallel course: the fallbacks
        c.p[i] = c.p[i - 1];
        c.p[n + i] = c.p[n + i - 1] + (rng() % 2 ? 0.0 : 0.1);
        c.v[i] = c.v[i - 1];
        c.v[n + i] = c.v[n + i - 1];
      }
    }
    c.all_pairs();
    c.wire();
    generic().pairs(c.io, prm);
    double sum_x = 0.0, scale = 0.0;
    for (int i = 0; i < n; ++i) {
      sum_x += c.out[i];
      scale += std::fabs(c.out[i]);
    }
    EXPECT_LE(std::fabs(sum_x), 1e-9 * (1.0 + scale)) << "pushes are equal and opposite";
    for (const Kernels* k : sets) {
      PairCase g = c;
      g.wire();
      std::fill(g.out.begin(), g.out.end(), -7.0);
      k->pairs(g.io, prm);
      for (int i = 0; i < 3 * n; ++i)
        EXPECT_BITS(g.out[i], c.out[i], std::string(pfmc::lanes::isa_name(k->isa)) + " output " + std::to_string(i) +
                                            " of " + std::to_string(n) + " parafoils");
    }
  }
}

TEST(Lanes, SeparationIgnoresPairsOutOfReach_Eq22_Eq23) {
  // Two close parafoils and a third far beyond the cut-off plus the look-ahead:
  // listing the far pairs or not gives the same bits, and the close pair's
  // push is P(d) d along their offset (here d = 30 m on x, no relative velocity).
  PairCase c(3);
  for (int i = 0; i < 3; ++i) c.active[i] = -1;
  const double px[3] = {0.0, 30.0, 5000.0};
  for (int i = 0; i < 3; ++i) {
    c.p[i] = px[i];
    c.p[3 + i] = 0.0;
    c.p[6 + i] = 1000.0;
    c.v[i] = 12.0;
    c.v[3 + i] = 0.0;
    c.v[6 + i] = -5.0;
  }
  const pfmc::lanes::PairParams prm{60.0 * 60.0, 4.0, 16.0};
  c.all_pairs();
  c.wire();
  generic().pairs(c.io, prm);
  PairCase d = c;
  d.first = {0};
  d.second = {1};
  d.wire();
  generic().pairs(d.io, prm);
  for (int i = 0; i < 9; ++i) EXPECT_BITS(d.out[i], c.out[i], "output " + std::to_string(i));
  const double w = 200.0 * std::exp(-1.5 / 13.5 * 30.0) * 30.0;  // Eq. 23's P(d) d
  EXPECT_NEAR(c.out[0], -w, 1e-12 * w);  // parafoil 0 pushed toward −x
  EXPECT_NEAR(c.out[1], w, 1e-12 * w);
  EXPECT_EQ(c.out[2], 0.0);
  EXPECT_EQ(c.out[6], 900.0);  // closest approach 30 m, squared
  EXPECT_EQ(c.out[8], 1e60);   // nobody in reach
}

}  // namespace
