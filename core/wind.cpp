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
    s.sigma_u_mps = 0.1 * g.dryden_w20_mps / std::pow(k, 0.4);
    return s;
  };
  const double h_ft = std::max(height_agl_m / kFt, 10.0);
  if (h_ft <= 1000.0) return low(h_ft);
  const DrydenScales high{1750.0 * kFt, g.dryden_sigma_high_mps};
  if (h_ft >= 2000.0) return high;
  const DrydenScales lo = low(1000.0);
  const double f = (h_ft - 1000.0) / 1000.0;
  return {lo.length_u_m + f * (high.length_u_m - lo.length_u_m),
          lo.sigma_u_mps + f * (high.sigma_u_mps - lo.sigma_u_mps)};
}

GustGenerator::GustGenerator(const GustParams& params, int n_parafoils, std::uint64_t campaign_seed,
                             std::uint64_t run_index, double mean_toward_rad, double dt_s)
    : p_(params),
      dt_s_(dt_s),
      axis_u_(std::cos(mean_toward_rad), std::sin(mean_toward_rad)),
      axis_v_(-std::sin(mean_toward_rad), std::cos(mean_toward_rad)),
      n_parafoils_(n_parafoils) {
  if (p_.model == GustModelKind::none) return;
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

void GustGenerator::advance(double t_s, const double* height_agl_m, Vec2* out) {
  if (p_.model == GustModelKind::none) {
    for (int i = 0; i < n_parafoils_; ++i) out[i].setZero();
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
