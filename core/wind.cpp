#include "core/wind.hpp"

#include <algorithm>
#include <cmath>

#include "core/fastmath.hpp"

#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/vehicle.hpp"

namespace pfmc {
namespace {
constexpr double kFt = 0.3048;
}

MeanWindField::MeanWindField(const MeanWind& w)
    : ref_mps_(w.speed_mps * Vec2(std::cos(w.toward_rad), std::sin(w.toward_rad))),
      shear_(w.shear == ShearModel::log),
      roughness_m_(w.roughness_m),
      inv_log_ref_(1.0 / std::log(w.reference_height_m / w.roughness_m)) {}

Vec2 MeanWindField::at(double height_agl_m) const {
  if (!shear_) return ref_mps_;
  // Log law u(z) = u_ref ln(z/z0)/ln(z_ref/z0); zero at and below the roughness height.
  const double z = std::max(height_agl_m, roughness_m_);
  return ref_mps_ * (std::log(z / roughness_m_) * inv_log_ref_);
}

Vec2 mean_wind_mps(const MeanWind& w, double height_agl_m) { return MeanWindField(w).at(height_agl_m); }

DrydenScales dryden_scales(const GustParams& g, double height_agl_m) {
  auto low = [&](double h_ft) {
    const double k = 0.177 + 0.000823 * h_ft;
    DrydenScales s;
    s.length_u_m = h_ft / std::pow(k, 1.2) * kFt;
    s.sigma_w_mps = 0.1 * g.dryden_w20_mps;
    s.sigma_u_mps = s.sigma_w_mps / std::pow(k, 0.4);
    s.length_w_m = h_ft * kFt;
    return s;
  };
  const double h_ft = std::max(height_agl_m / kFt, 10.0);
  if (h_ft <= 1000.0) return low(h_ft);
  const DrydenScales high{1750.0 * kFt, g.dryden_sigma_high_mps, g.dryden_sigma_high_mps, 1750.0 * kFt};
  if (h_ft >= 2000.0) return high;
  const DrydenScales lo = low(1000.0);
  const double f = (h_ft - 1000.0) / 1000.0;
  return {lo.length_u_m + f * (high.length_u_m - lo.length_u_m),
          lo.sigma_u_mps + f * (high.sigma_u_mps - lo.sigma_u_mps),
          lo.sigma_w_mps + f * (high.sigma_w_mps - lo.sigma_w_mps),
          lo.length_w_m + f * (high.length_w_m - lo.length_w_m)};
}

namespace {
/// The Dryden spectrum's cumulative share as a function of θ = atan(kL).
double dryden_share(double theta) {
  double s2, c2, s4, c4;
  fm::sincos(2.0 * theta, s2, c2);
  fm::sincos(4.0 * theta, s4, c4);
  return 16.0 / (3.0 * kPi) * (0.375 * theta - 0.25 * s2 + s4 / 32.0);
}
}  // namespace

double low_field_share(double length_m, double high_m, double low_m) {
  if (!(high_m > low_m)) return 0.0;
  return std::clamp((high_m - length_m) / (high_m - low_m), 0.0, 1.0);
}

double dryden_spectrum_fraction(double k_max_rad_m, double length_m) {
  return dryden_share(std::atan(k_max_rad_m * length_m));
}

CorrelatedField::CorrelatedField(const GustParams& p, Engine& engine) {
  n_modes_ = p.field_modes;
  n_padded_ = lanes::padded(n_modes_);
  data_.assign(10 * static_cast<std::size_t>(n_padded_), 0.0);
  auto col = [&](int c) { return data_.data() + static_cast<std::size_t>(c) * n_padded_; };
  const double L = p.field_length_m;
  const double theta_max = std::atan(2.0 * kPi / p.field_min_wavelength_m * L);
  const double share_max = dryden_share(theta_max);
  variance_ = share_max;
  // a = c ξ × k̂ has E|a_i|² = 2c²/3 per component; a cosine and a sine per
  // mode and n modes give σ² = (4/3)·n c²/2 = share_max for c² = 3 share_max / (2n).
  const double amp = std::sqrt(1.5 * share_max / n_modes_);
  boost::random::uniform_real_distribution<double> u01(0.0, 1.0);
  boost::random::normal_distribution<double> n01;
  for (int m = 0; m < n_modes_; ++m) {
    // |k| stratified: one mode per n-th of the kept spectrum, the share
    // inverted by safeguarded Newton steps in θ (dF/dθ = (16/3π) sin⁴θ).
    const double target = (m + u01(engine)) / n_modes_ * share_max;
    double lo = 0.0, hi = theta_max, th = 0.5 * (lo + hi);
    for (int it = 0; it < 100; ++it) {
      const double f = dryden_share(th) - target;
      if (std::fabs(f) < 1e-15) break;
      (f < 0.0 ? lo : hi) = th;
      const double sn = fm::sin(th);
      const double slope = 16.0 / (3.0 * kPi) * sn * sn * sn * sn;
      double next = slope > 0.0 ? th - f / slope : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (hi - lo < 1e-15) break;
      th = next;
    }
    double sn, cs;
    fm::sincos(th, sn, cs);
    const double k = sn / cs / L;
    const double mu = 2.0 * u01(engine) - 1.0, phi = 2.0 * kPi * u01(engine);
    double sp, cp;
    fm::sincos(phi, sp, cp);
    const double rho = std::sqrt(std::max(0.0, 1.0 - mu * mu));
    const Vec3 kh(rho * cp, rho * sp, mu);
    const Vec3 xi(n01(engine), n01(engine), n01(engine)), zeta(n01(engine), n01(engine), n01(engine));
    auto cross = [](const Vec3& x, const Vec3& y) {
      return Vec3(x.y() * y.z() - x.z() * y.y(), x.z() * y.x() - x.x() * y.z(), x.x() * y.y() - x.y() * y.x());
    };
    const Vec3 a = amp * cross(xi, kh), b = amp * cross(zeta, kh);
    const double omega = p.field_eddy_speed_mps * k * n01(engine);
    const double v[10] = {k * kh.x(), k * kh.y(), k * kh.z(), omega, a.x(), a.y(), a.z(), b.x(), b.y(), b.z()};
    for (int c = 0; c < 10; ++c) col(c)[m] = v[c];
  }
}

void CorrelatedField::sample(const lanes::Kernels& kernels, double t_s, int n, const double* x_m, const double* y_m,
                             const double* z_m, double* u, double* v, double* w) const {
  const double* d = data_.data();
  const std::size_t np = static_cast<std::size_t>(n_padded_);
  lanes::GustModesIo io;
  io.n_modes = n_padded_;
  io.k_x = d;
  io.k_y = d + np;
  io.k_z = d + 2 * np;
  io.omega = d + 3 * np;
  io.a_x = d + 4 * np;
  io.a_y = d + 5 * np;
  io.a_z = d + 6 * np;
  io.b_x = d + 7 * np;
  io.b_y = d + 8 * np;
  io.b_z = d + 9 * np;
  io.n_points = n;
  io.x_m = x_m;
  io.y_m = y_m;
  io.z_m = z_m;
  io.t_s = t_s;
  io.u_mps = u;
  io.v_mps = v;
  io.w_mps = w;
  kernels.gust_modes(io);
}

GustGenerator::GustGenerator(const GustParams& params, int n_parafoils, std::uint64_t campaign_seed,
                             std::uint64_t run_index, double mean_toward_rad, double dt_s, Vec2 advect_mps,
                             const lanes::Kernels* kernels)
    : p_(params),
      dt_s_(dt_s),
      axis_u_(std::cos(mean_toward_rad), std::sin(mean_toward_rad)),
      axis_v_(-std::sin(mean_toward_rad), std::cos(mean_toward_rad)),
      n_parafoils_(n_parafoils),
      advect_mps_(advect_mps),
      kernels_(kernels ? kernels : &lanes::kernels(lanes::Isa::generic)) {
  if (p_.model == GustModelKind::none) return;
  if (p_.field == GustField::correlated) {
    Engine e = make_engine(campaign_seed, run_index, StreamTag::gusts, 0);
    field_ = CorrelatedField(p_, e);
    GustParams low = p_;
    low.field_length_m = p_.field_low_length_m;
    Engine e_low = make_engine(campaign_seed, run_index, StreamTag::gusts, 1);
    field_low_ = CorrelatedField(low, e_low);
    sample_steps_ = std::max(1, static_cast<int>(std::lround(p_.field_sample_interval_s / dt_s)));
    scratch_.assign(9 * static_cast<std::size_t>(n_parafoils), 0.0);
    sample_prev_.assign(3 * static_cast<std::size_t>(n_parafoils), 0.0);
    sample_next_ = sample_prev_;
    return;
  }
  const int n_streams = p_.field == GustField::shared ? 1 : n_parafoils;
  streams_.reserve(n_streams);
  for (int k = 0; k < n_streams; ++k) {
    Stream s{make_engine(campaign_seed, run_index, StreamTag::gusts, static_cast<std::uint32_t>(k))};
    if (p_.model == GustModelKind::paper) {
      boost::random::uniform_real_distribution<double> u(-kPi, kPi);
      s.knot_direction_rad = u(s.engine);
      s.knot_prev = draw_knot(s);
      s.knot_next = draw_knot(s);
      s.knot_next_time_s = p_.paper_knot_interval_s;
    } else {
      // Start the filters in their stationary distribution (unit output variance).
      boost::random::normal_distribution<double> n01;
      s.x_u = n01(s.engine);
      // Stationary covariance of (z1, z2) for unit white noise: τ/2, τ/4, τ/4
      // (scaled here to τ = 1; the output divides by sqrt(τ)).
      const double a = n01(s.engine), b = n01(s.engine);
      s.z1 = std::sqrt(0.5) * a;
      s.z2 = 0.5 * s.z1 + std::sqrt(0.125) * b;
    }
    streams_.push_back(std::move(s));
  }
}

Vec2 GustGenerator::draw_knot(Stream& s) {
  boost::random::normal_distribution<double> n01;
  const double m = std::abs(1.0 + p_.paper_speed_spread * n01(s.engine));
  s.knot_direction_rad += p_.paper_direction_step_rad * n01(s.engine);
  double sd, cd;
  fm::sincos(s.knot_direction_rad, sd, cd);
  return m * Vec2(cd, sd);
}

Vec2 GustGenerator::step_paper(Stream& s, double t_s) {
  while (t_s >= s.knot_next_time_s) {
    s.knot_prev = s.knot_next;
    s.knot_next = draw_knot(s);
    s.knot_next_time_s += p_.paper_knot_interval_s;
  }
  const double f = 1.0 - (s.knot_next_time_s - t_s) / p_.paper_knot_interval_s;
  const double w = 0.5 * (1.0 - fm::cos(kPi * f));  // smooth (C¹) between knots
  return p_.paper_mean_speed_mps * ((1.0 - w) * s.knot_prev + w * s.knot_next);
}

Vec2 GustGenerator::step_dryden(Stream& s, double height_agl_m) {
  boost::random::normal_distribution<double> n01;
  const DrydenScales sc = dryden_scales(p_, height_agl_m);
  const double tau = sc.length_u_m / p_.dryden_sweep_speed_mps;
  const double x = dt_s_ / tau;
  const double e = fm::exp(-x);
  // Longitudinal: the Dryden u spectrum is exactly first order, so this
  // discretisation keeps unit variance and e^{-Δt/τ} correlation at any Δt.
  s.x_u = e * s.x_u + std::sqrt(1.0 - e * e) * n01(s.engine);
  // Lateral: (1 + √3 τs)/(1 + τs)² as √3/(1+τs) + (1−√3)/(1+τs)², a cascade
  // z1 = 1/(1+τs)·ξ, z2 = 1/(1+τs)·z1, discretised exactly. States are kept in
  // units where τ = 1 (time measured in τ), so the output variance is 1.
  const double ex2 = fm::exp(-2.0 * x);
  const double q11 = 0.5 * (1.0 - ex2);
  const double q12 = 0.25 * (1.0 - ex2 * (1.0 + 2.0 * x));
  const double q22 = 0.125 * (2.0 - ex2 * (2.0 + 4.0 * x + 4.0 * x * x));
  const double l11 = std::sqrt(q11);
  const double l21 = q12 / l11;
  const double l22 = std::sqrt(std::max(0.0, q22 - l21 * l21));
  const double xi1 = n01(s.engine), xi2 = n01(s.engine);
  const double z1 = e * s.z1 + l11 * xi1;
  const double z2 = e * (x * s.z1 + s.z2) + l21 * xi1 + l22 * xi2;
  s.z1 = z1;
  s.z2 = z2;
  const double v = std::sqrt(3.0) * z1 + (1.0 - std::sqrt(3.0)) * z2;
  return sc.sigma_u_mps * (s.x_u * axis_u_ + v * axis_v_);
}

void GustGenerator::sample_field(double t_s, const Vec3* pos_m, const double* height_agl_m) {
  const int n = n_parafoils_;
  double* x = scratch_.data();
  double *y = x + n, *z = y + n, *u = z + n, *v = u + n, *w = v + n, *u2 = w + n, *v2 = u2 + n, *w2 = v2 + n;
  bool low = false;
  for (int i = 0; i < n; ++i) {  // into the frame the field is frozen in
    x[i] = pos_m[i].x() - advect_mps_.x() * t_s;
    y[i] = pos_m[i].y() - advect_mps_.y() * t_s;
    z[i] = pos_m[i].z();
    low = low || height_agl_m[i] < 2000.0 * kFt;
  }
  field_.sample(*kernels_, t_s, n, x, y, z, u, v, w);
  if (low) field_low_.sample(*kernels_, t_s, n, x, y, z, u2, v2, w2);
  sample_prev_.swap(sample_next_);
  double* g = sample_next_.data();
  const double L_high = p_.field_length_m, L_low = p_.field_low_length_m;
  for (int i = 0; i < n; ++i) {
    // MIL-F-8785C's σ and L at this height; aloft the high field alone.
    const DrydenScales sc = dryden_scales(p_, height_agl_m[i]);
    const double su = sc.sigma_u_mps, sw = sc.sigma_w_mps;
    double bu = 0.0, bw = 0.0;
    if (height_agl_m[i] < 2000.0 * kFt) {
      bu = low_field_share(sc.length_u_m, L_high, L_low);
      bw = low_field_share(sc.length_w_m, L_high, L_low);
    }
    const double au = std::sqrt(1.0 - bu), aw = std::sqrt(1.0 - bw), ru = std::sqrt(bu), rw = std::sqrt(bw);
    g[i] = su * (bu > 0.0 ? au * u[i] + ru * u2[i] : u[i]);
    g[n + i] = su * (bu > 0.0 ? au * v[i] + ru * v2[i] : v[i]);
    const double wz = bw > 0.0 ? aw * w[i] + rw * w2[i] : w[i];
    g[2 * n + i] = p_.field_vertical ? sw * wz : 0.0;
  }
  if (calls_ == 0) sample_prev_ = sample_next_;  // the first interval holds the first sample
}

void GustGenerator::advance(double t_s, const Vec3* pos_m, const double* height_agl_m, Vec2* out, double* out_z) {
  for (int i = 0; i < n_parafoils_; ++i) out_z[i] = 0.0;
  if (p_.model == GustModelKind::none) {
    for (int i = 0; i < n_parafoils_; ++i) out[i].setZero();
    return;
  }
  if (p_.field == GustField::correlated) {
    // The field along each path one sample interval late, linearly between samples.
    const int n = n_parafoils_;
    const int phase = static_cast<int>(calls_ % sample_steps_);
    if (phase == 0) sample_field(t_s, pos_m, height_agl_m);
    ++calls_;
    const double f = static_cast<double>(phase) / sample_steps_;
    const double *a = sample_prev_.data(), *b = sample_next_.data();
    for (int i = 0; i < n; ++i) {
      out[i] = Vec2(a[i] + f * (b[i] - a[i]), a[n + i] + f * (b[n + i] - a[n + i]));
      out_z[i] = a[2 * n + i] + f * (b[2 * n + i] - a[2 * n + i]);
    }
    return;
  }
  const bool shared = p_.field == GustField::shared;
  for (int k = 0; k < static_cast<int>(streams_.size()); ++k) {
    const Vec2 g = p_.model == GustModelKind::paper ? step_paper(streams_[k], t_s)
                                                    : step_dryden(streams_[k], height_agl_m[k]);
    if (shared) {
      for (int i = 0; i < n_parafoils_; ++i) out[i] = g;
    } else {
      out[k] = g;
    }
  }
}

}  // namespace pfmc
