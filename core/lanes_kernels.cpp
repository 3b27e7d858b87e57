// The drivers of core/lanes.hpp's kernels: load a register of parafoils (or
// pairs), run core/stages.hpp's equations on it, store it back. This file is
// built once per instruction set (core/CMakeLists.txt) with PFMC_LANES_ISA
// naming the set; core/lane.hpp gives everything it instantiates internal
// linkage, so no code built for a wider set can leak into baseline code.
#include <algorithm>

#include "core/lanes.hpp"
#include "core/stages.hpp"

#ifndef PFMC_LANES_ISA
#error "PFMC_LANES_ISA must name the instruction set (generic, avx2, avx512)"
#endif

namespace pfmc::lanes::PFMC_LANES_ISA {
namespace {

#if defined(__AVX512F__) || defined(__AVX2__)
using V = lane::Vd;
#else
using V = double;
#endif
constexpr int W = lane::kWidthOf<V>;
static_assert(kWidth % W == 0);

using lane::load_as;

/// One parafoil at a time, stage by stage over a block: each parafoil's
/// command → actuation → air velocity is one long chain of dependent
/// divisions and polynomials, and stage by stage the processor overlaps the
/// chains of different parafoils (a register of lanes does that by itself).
void actuate_scalar(const ActuateIo& io, double dt_s) {
  for (int c0 = 0; c0 < io.n_parafoils; c0 += kWidth) {
    const int end = std::min(io.n_parafoils, c0 + kWidth);
    stages::VehicleConsts<double> k[kWidth];
    stages::Attitude<double> s[kWidth];
    stages::Command<double> cmd[kWidth];
    for (int c = c0; c < end; ++c) {
      if (!io.active[c]) continue;
      stages::VehicleConsts<double>& kc = k[c - c0];
      kc.inv_response_time_s = io.inv_response_time_s[c];
      kc.tan_gamma_steep = io.tan_gamma_steep[c];
      kc.tan_gamma_shallow = io.tan_gamma_shallow[c];
      kc.min_airspeed_mps = io.min_airspeed_mps[c];
      kc.max_airspeed_mps = io.max_airspeed_mps[c];
      kc.max_turn_accel_mps2 = io.max_turn_accel_mps2[c];
      kc.max_turn_rate_rad_s = io.max_turn_rate_rad_s[c];
      kc.max_gamma_rate_rad_s = io.max_gamma_rate_rad_s[c];
      kc.max_airspeed_rate_mps2 = io.max_airspeed_rate_mps2[c];
      s[c - c0] = {io.heading_rad[c], io.gamma_rad[c], io.airspeed_mps[c], io.turn_rate_rad_s[c]};
      cmd[c - c0] = stages::command_from_accel(kc, io.v_x_mps[c], io.v_y_mps[c], io.u_x_mps2[c], io.u_y_mps2[c],
                                               io.horizon_s[c], io.wind_est_x_mps[c], io.wind_est_y_mps[c],
                                               io.tan_gamma_cmd[c], io.heading_rad[c]);
    }
    for (int c = c0; c < end; ++c)
      if (io.active[c]) stages::actuate(k[c - c0], cmd[c - c0], dt_s, s[c - c0]);
    for (int c = c0; c < end; ++c) {
      if (!io.active[c]) continue;
      const stages::Attitude<double>& sc = s[c - c0];
      stages::air_velocity(sc, io.va_x_mps[c], io.va_y_mps[c], io.va_z_mps[c], io.va_h_mps[c]);
      io.heading_rad[c] = sc.heading_rad;
      io.gamma_rad[c] = sc.gamma_rad;
      io.airspeed_mps[c] = sc.airspeed_mps;
      io.turn_rate_rad_s[c] = sc.turn_rate_rad_s;
      io.max_turn_accel_seen_mps2[c] =
          lane::max(io.max_turn_accel_seen_mps2[c], lane::abs(sc.turn_rate_rad_s) * sc.airspeed_mps);
    }
  }
}

void actuate(const ActuateIo& io, double dt_s) {
  if constexpr (W == 1) {
    actuate_scalar(io, dt_s);
    return;
  }
  for (int c = 0; c < io.n_parafoils; c += W) {
    const auto active = lane::load_mask_as<V>(io.active + c);
    if (!lane::any(active)) continue;
    stages::VehicleConsts<V> k;
    k.inv_response_time_s = load_as<V>(io.inv_response_time_s + c);
    k.tan_gamma_steep = load_as<V>(io.tan_gamma_steep + c);
    k.tan_gamma_shallow = load_as<V>(io.tan_gamma_shallow + c);
    k.min_airspeed_mps = load_as<V>(io.min_airspeed_mps + c);
    k.max_airspeed_mps = load_as<V>(io.max_airspeed_mps + c);
    k.max_turn_accel_mps2 = load_as<V>(io.max_turn_accel_mps2 + c);
    k.max_turn_rate_rad_s = load_as<V>(io.max_turn_rate_rad_s + c);
    k.max_gamma_rate_rad_s = load_as<V>(io.max_gamma_rate_rad_s + c);
    k.max_airspeed_rate_mps2 = load_as<V>(io.max_airspeed_rate_mps2 + c);
    stages::Attitude<V> s{load_as<V>(io.heading_rad + c), load_as<V>(io.gamma_rad + c),
                          load_as<V>(io.airspeed_mps + c), load_as<V>(io.turn_rate_rad_s + c)};
    const stages::Command<V> cmd = stages::command_from_accel(
        k, load_as<V>(io.v_x_mps + c), load_as<V>(io.v_y_mps + c), load_as<V>(io.u_x_mps2 + c),
        load_as<V>(io.u_y_mps2 + c), load_as<V>(io.horizon_s + c), load_as<V>(io.wind_est_x_mps + c),
        load_as<V>(io.wind_est_y_mps + c), load_as<V>(io.tan_gamma_cmd + c), s.heading_rad);
    stages::actuate(k, cmd, dt_s, s);
    V vx, vy, vz, vh;
    stages::air_velocity(s, vx, vy, vz, vh);
    lane::store_where(io.heading_rad + c, active, s.heading_rad);
    lane::store_where(io.gamma_rad + c, active, s.gamma_rad);
    lane::store_where(io.airspeed_mps + c, active, s.airspeed_mps);
    lane::store_where(io.turn_rate_rad_s + c, active, s.turn_rate_rad_s);
    lane::store_where(io.va_x_mps + c, active, vx);
    lane::store_where(io.va_y_mps + c, active, vy);
    lane::store_where(io.va_z_mps + c, active, vz);
    lane::store_where(io.va_h_mps + c, active, vh);
    // tan(bank) = V φ̇ / g is monotonic in V|φ̇|: its maximum is kept, atan taken once per run.
    lane::store_where(io.max_turn_accel_seen_mps2 + c, active,
                      lane::max(load_as<V>(io.max_turn_accel_seen_mps2 + c), lane::abs(s.turn_rate_rad_s) * s.airspeed_mps));
  }
}

// The pairs' differences are laid out first, the pushes computed a register
// of pairs at a time, then summed per parafoil in the pairs' order (for each
// parafoil: its pairs with a lower partner, then with a higher one).
void pairs(const PairIo& io, const PairParams& prm) {
  const int n = io.n_parafoils, np = io.n_pairs, lanes = padded(np);
  const stages::PushParams pp{prm.cutoff_sq_m2, prm.lookahead_s, prm.lookahead_sq_s2};
  if constexpr (W == 1) {
    // A pair at a time needs no layout: each push is summed as it is made,
    // in the same order as below.
    for (int k = 0; k < n; ++k) {
      io.rep_x_m[k] = io.rep_y_m[k] = 0.0;
      io.nearest_sq_m2[k] = 1e60;
    }
    for (int s = 0; s < np; ++s) {
      const int i = io.first[s], j = io.second[s];
      const stages::Push<double> p = stages::push<double>(
          (io.active[i] & io.active[j]) != 0, io.p_x_m[i] - io.p_x_m[j], io.p_y_m[i] - io.p_y_m[j],
          io.p_z_m[i] - io.p_z_m[j], io.v_x_mps[i] - io.v_x_mps[j], io.v_y_mps[i] - io.v_y_mps[j],
          io.v_z_mps[i] - io.v_z_mps[j], pp);
      if (p.near_sq < io.nearest_sq_m2[i]) io.nearest_sq_m2[i] = p.near_sq;
      if (p.near_sq < io.nearest_sq_m2[j]) io.nearest_sq_m2[j] = p.near_sq;
      if (!p.close) continue;
      io.rep_x_m[i] += p.w_x;
      io.rep_y_m[i] += p.w_y;
      io.rep_x_m[j] -= p.w_x;
      io.rep_y_m[j] -= p.w_y;
    }
    return;
  }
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
  for (int s = 0; s < np; ++s) {
    const int i = io.first[s], j = io.second[s];
    valid[s] = io.active[i] & io.active[j];
    dpx[s] = io.p_x_m[i] - io.p_x_m[j];
    dpy[s] = io.p_y_m[i] - io.p_y_m[j];
    dpz[s] = io.p_z_m[i] - io.p_z_m[j];
    dvx[s] = io.v_x_mps[i] - io.v_x_mps[j];
    dvy[s] = io.v_y_mps[i] - io.v_y_mps[j];
    dvz[s] = io.v_z_mps[i] - io.v_z_mps[j];
  }
  for (int s = np; s < lanes; ++s) {  // padding: finite, never valid
    valid[s] = 0;
    dpx[s] = dpy[s] = dpz[s] = dvx[s] = dvy[s] = dvz[s] = 1.0;
  }
  for (int c = 0; c < np; c += W) {
    const stages::Push<V> p =
        stages::push<V>(lane::load_mask_as<V>(valid + c), load_as<V>(dpx + c), load_as<V>(dpy + c), load_as<V>(dpz + c),
                        load_as<V>(dvx + c), load_as<V>(dvy + c), load_as<V>(dvz + c), pp);
    lane::store(near_sq + c, p.near_sq);
    lane::store_mask(close + c, p.close);
    lane::store(wx + c, p.w_x);
    lane::store(wy + c, p.w_y);
  }
  for (int k = 0; k < n; ++k) {
    io.rep_x_m[k] = io.rep_y_m[k] = 0.0;
    io.nearest_sq_m2[k] = 1e60;
  }
  for (int s = 0; s < np; ++s) {
    const int i = io.first[s], j = io.second[s];
    if (near_sq[s] < io.nearest_sq_m2[i]) io.nearest_sq_m2[i] = near_sq[s];  // std::min(nearest, d²)
    if (near_sq[s] < io.nearest_sq_m2[j]) io.nearest_sq_m2[j] = near_sq[s];
    if (!close[s]) continue;
    io.rep_x_m[i] += wx[s];
    io.rep_y_m[i] += wy[s];
    io.rep_x_m[j] -= wx[s];
    io.rep_y_m[j] -= wy[s];
  }
}

void gust_modes(const GustModesIo& io) {
  constexpr int kSums = kWidth / W;  // registers of partial sums: slot m mod kWidth for mode m
  for (int p = 0; p < io.n_points; ++p) {
    const V x = lane::splat<V>(io.x_m[p]), y = lane::splat<V>(io.y_m[p]), z = lane::splat<V>(io.z_m[p]);
    const V t = lane::splat<V>(io.t_s);
    V u[kSums], v[kSums], w[kSums];
    for (int s = 0; s < kSums; ++s) u[s] = v[s] = w[s] = lane::splat<V>(0.0);
    for (int m = 0; m < io.n_modes; m += kWidth)
      for (int s = 0; s < kSums; ++s) {
        const int c = m + s * W;
        stages::gust_modes<V>(load_as<V>(io.k_x + c), load_as<V>(io.k_y + c), load_as<V>(io.k_z + c),
                              load_as<V>(io.omega + c), load_as<V>(io.a_x + c), load_as<V>(io.a_y + c),
                              load_as<V>(io.a_z + c), load_as<V>(io.b_x + c), load_as<V>(io.b_y + c),
                              load_as<V>(io.b_z + c), x, y, z, t, u[s], v[s], w[s]);
      }
    double su[kWidth], sv[kWidth], sw[kWidth];
    for (int s = 0; s < kSums; ++s) {
      lane::store(su + s * W, u[s]);
      lane::store(sv + s * W, v[s]);
      lane::store(sw + s * W, w[s]);
    }
    double tu = 0.0, tv = 0.0, tw = 0.0;
    for (int l = 0; l < kWidth; ++l) {
      tu += su[l];
      tv += sv[l];
      tw += sw[l];
    }
    io.u_mps[p] = tu;
    io.v_mps[p] = tv;
    io.w_mps[p] = tw;
  }
}

void sincos_k(const double* x, double* s, double* c) {
  for (int k = 0; k < kWidth; k += W) {
    V vs, vc;
    fm::sincos(load_as<V>(x + k), vs, vc);
    lane::store(s + k, vs);
    lane::store(c + k, vc);
  }
}
void atan_k(const double* x, double* y) {
  for (int k = 0; k < kWidth; k += W) lane::store(y + k, fm::atan(load_as<V>(x + k)));
}
void atan2_k(const double* y, const double* x, double* r) {
  for (int k = 0; k < kWidth; k += W) lane::store(r + k, fm::atan2(load_as<V>(y + k), load_as<V>(x + k)));
}
void exp_k(const double* x, double* y) {
  for (int k = 0; k < kWidth; k += W) lane::store(y + k, fm::exp(load_as<V>(x + k)));
}

}  // namespace

extern const Kernels kKernels;
constinit const Kernels kKernels{Isa::PFMC_LANES_ISA, W, &actuate, &pairs, &gust_modes, &sincos_k, &atan_k, &atan2_k, &exp_k};

}  // namespace pfmc::lanes::PFMC_LANES_ISA
