// Wind: mean wind with optional log-law shear, plus `paper` or `dryden` gusts
// (docs/model.md §9). The gust noise comes from its own streams, drawn per time step
// whatever the vehicles do, so that a run's noise is the same for every gain
// setting and gust level.
#pragma once

#include <vector>

#include "core/lanes.hpp"
#include "core/random.hpp"
#include "core/scenario.hpp"

namespace pfmc {

/// Horizontal mean wind at height `height_agl_m` above the terrain base [m/s].
Vec2 mean_wind_mps(const MeanWind& w, double height_agl_m);

/// The same, with the direction and the log-law normaliser computed once.
class MeanWindField {
 public:
  explicit MeanWindField(const MeanWind& w);
  Vec2 at(double height_agl_m) const;

 private:
  Vec2 ref_mps_;
  bool shear_;
  double roughness_m_;
  double inv_log_ref_;
};

/// MIL-F-8785C Dryden length scale and intensity at one height (docs/model.md §9).
struct DrydenScales {
  double length_u_m = 0.0;   ///< L_u = L_v
  double sigma_u_mps = 0.0;  ///< σ_u = σ_v
  double sigma_w_mps = 0.0;  ///< σ_w (vertical)
  double length_w_m = 0.0;   ///< L_w (h below 1000 ft)
};
/// Below 1000 ft the low-altitude formulas (σ_w = 0.1 W20), above 2000 ft
/// L = 1750 ft and the configured σ for every component, linear in between.
/// Heights below 10 ft are treated as 10 ft.
DrydenScales dryden_scales(const GustParams& g, double height_agl_m);

/// The Dryden energy spectrum's share of the variance in wavenumbers below
/// k_max [rad/m] for length scale L [m]: E(k) = (8/π) σ² L (kL)⁴/(1 + (kL)²)³
/// integrates to (16/3π)(3θ/8 − sin 2θ/4 + sin 4θ/32) · (3σ²/2), θ = atan(k_max L).
double dryden_spectrum_fraction(double k_max_rad_m, double length_m);

/// The share b² of the low-altitude field in a gust whose integral length
/// scale should be `length_m` [m], blending fields of scales high_m and low_m
/// with weights a² + b² = 1 (so that the variance is kept): b² L_low + a² L_high
/// = length_m, clamped to [0, 1].
double low_field_share(double length_m, double high_m, double low_m);

/// One run's frozen turbulence (docs/model.md §9): an isotropic,
/// divergence-free field of unit σ per component and the Dryden energy
/// spectrum, as a sum of random Fourier modes (Kraichnan's method): wavenumbers
/// stratified over the spectrum up to 2π/λ_min, directions uniform on the
/// sphere, amplitudes normal and perpendicular to the wavevector. Its
/// covariance over realisations is the Dryden tensor: longitudinal
/// correlation e^{−r/L}, transverse (1 − r/2L) e^{−r/L}, less the eddies
/// shorter than λ_min. Positions are in the frame the field is frozen in.
class CorrelatedField {
 public:
  CorrelatedField() = default;
  CorrelatedField(const GustParams& params, Engine& engine);

  /// The unit-σ velocity (u, v, w) at n points at time t_s [s] (the modes'
  /// own decorrelation), written to u, v, w.
  void sample(const lanes::Kernels& kernels, double t_s, int n, const double* x_m, const double* y_m,
              const double* z_m, double* u, double* v, double* w) const;

  int modes() const { return n_modes_; }
  /// Each component's variance over realisations (the share of the spectrum kept).
  double variance() const { return variance_; }

 private:
  int n_modes_ = 0, n_padded_ = 0;
  double variance_ = 0.0;
  std::vector<double> data_;  ///< ten columns of n_padded_: k_x, k_y, k_z, ω, a_x, a_y, a_z, b_x, b_y, b_z
};

/// Generates the gust of every parafoil, one call per time step.
class GustGenerator {
 public:
  /// @param mean_toward_rad Dryden's longitudinal axis (the mean wind direction).
  /// @param advect_mps the velocity a `correlated` field moves with (the mean wind at release height).
  GustGenerator(const GustParams& params, int n_parafoils, std::uint64_t campaign_seed,
                std::uint64_t run_index, double mean_toward_rad, double dt_s, Vec2 advect_mps = Vec2::Zero(),
                const lanes::Kernels* kernels = nullptr);

  /// Advances to time t_s (called with t = 0, Δt, 2Δt, … in order) and writes
  /// the horizontal gust of each parafoil to `out` [m/s] and the vertical one
  /// to `out_z` [m/s] (zero but for a `correlated` field). `height_agl_m`
  /// gives each parafoil's height (Dryden's scales; a shared series uses
  /// parafoil 0's), `pos_m` its position (a `correlated` field only).
  void advance(double t_s, const Vec3* pos_m, const double* height_agl_m, Vec2* out, double* out_z);

  const CorrelatedField& field() const { return field_; }

 private:
  struct Stream {
    Engine engine;
    // paper
    Vec2 knot_prev = Vec2::Zero();
    Vec2 knot_next = Vec2::Zero();
    double knot_direction_rad = 0.0;
    double knot_next_time_s = 0.0;
    // dryden: longitudinal OU state (unit variance) and lateral two-state filter
    double x_u = 0.0;
    double z1 = 0.0;
    double z2 = 0.0;
  };
  Vec2 draw_knot(Stream& s);
  /// Samples the field at every parafoil into sample_next_ (the old one to sample_prev_).
  void sample_field(double t_s, const Vec3* pos_m, const double* height_agl_m);
  Vec2 step_paper(Stream& s, double t_s);
  Vec2 step_dryden(Stream& s, double height_agl_m);

  GustParams p_;
  double dt_s_;
  Vec2 axis_u_;
  Vec2 axis_v_;
  std::vector<Stream> streams_;
  int n_parafoils_;
  Vec2 advect_mps_ = Vec2::Zero();
  const lanes::Kernels* kernels_ = nullptr;
  CorrelatedField field_;
  CorrelatedField field_low_;  ///< the low-altitude field (length scale field_low_length_m)
  int sample_steps_ = 1;      ///< steps between samples of the field
  std::int64_t calls_ = 0;
  std::vector<double> scratch_;  ///< nine columns of n_parafoils: x, y, z, u, v, w and the low field's u, v, w
  /// The last two samples, three columns (x, y, z gust, scaled) of n_parafoils each.
  std::vector<double> sample_prev_, sample_next_;
};

}  // namespace pfmc
