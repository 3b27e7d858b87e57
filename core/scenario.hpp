// The plain structs that describe one simulated drop: the immutable scenario
// (vehicles, gains, graph, guidance settings) and the per-run inputs (terrain,
// release states, winds, seeds). Frames and units follow docs/model.md §1: East-North-Up,
// SI units, heading measured from +x toward +y, flight-path angle positive up.
// Names carry their unit: _m, _s, _mps, _mps2, _rad, _rad_s, _deg.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace pfmc {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;

/// Performance and limits of one parafoil (docs/model.md §2). Defaults describe a
/// medium autonomous cargo parafoil; docs/model.md lists the source of each.
struct VehicleParams {
  double trim_airspeed_mps = 12.0;        ///< airspeed flown when nothing asks otherwise
  double min_airspeed_mps = 9.0;          ///< full brake
  double max_airspeed_mps = 14.0;         ///< accelerated (risers)
  double shallow_glide_ratio = 3.0;       ///< best glide at trim; sets γ_shallow = -atan(1/L_D)
  double steep_glide_ratio = 1.5;         ///< deep brake / spiral; sets γ_steep
  double max_turn_rate_rad_s = 0.35;      ///< φ̇_max (Eq. 7), 20 °/s
  double max_bank_rad = 0.70;             ///< bank limit; φ̇ ≤ g tan(bank)/V also applies
  double response_time_s = 1.0;           ///< heading, γ and airspeed follow commands as first-order lags of this time constant
  double max_gamma_rate_rad_s = 0.10;     ///< γ̇_max (Eq. 8)
  double max_airspeed_rate_mps2 = 1.0;    ///< V̇_max (Eq. 8)
  double canopy_span_m = 8.0;             ///< collision distance defaults to this (2 × half-span)

  /// γ_shallow < 0: the shallowest flight-path angle the vehicle can hold [rad].
  double gamma_shallow_rad() const;
  /// γ_steep < γ_shallow: the steepest flight-path angle [rad].
  double gamma_steep_rad() const;
};

/// One Gaussian peak of Eq. 9. Anisotropic peaks have xs ≠ ys.
struct Peak {
  double x_m = 0.0;
  double y_m = 0.0;
  double height_m = 0.0;              ///< h_i, above the terrain base
  double xs_m = 100.0;                ///< slope scale along x
  double ys_m = 100.0;                ///< slope scale along y
  double cylinder_radius_m = 0.0;     ///< only used by the `cylinder` obstacle model
};

/// How the terrain becomes SVV obstacles (docs/model.md §4): regions of the
/// summed terrain, one circle per peak from its own height alone, or a fixed
/// cylinder per peak as the paper draws them.
enum class ObstacleModel { summed, per_peak, cylinder };

/// Terrain of Eq. 9 and the rule that turns its peaks into SVV obstacles (§4).
struct TerrainParams {
  double base_m = 0.0;                ///< h0
  std::vector<Peak> peaks;
  ObstacleModel obstacle_model = ObstacleModel::summed;
  double clearance_margin_m = 50.0;   ///< c: ground higher than z − c is obstacle at altitude z
  double foot_fraction = 0.05;        ///< κ: ground below κ × the highest peak (`summed`; κ·h_i per peak for `per_peak`) is never obstacle
  double strike_height_m = 20.0;      ///< touching ground higher than h0 + this is a terrain strike (landing on a mountain, not the landing area)
};

/// Initial state of one parafoil at release.
struct ReleaseState {
  Vec3 p_m = Vec3::Zero();
  double heading_rad = 0.0;
  double gamma_rad = -0.32;
  double airspeed_mps = 12.0;
};

enum class GustModelKind { none, paper, dryden };
enum class GustField { shared, independent, correlated };
enum class WindEstimate { truth, mean, lowpass, sensed };
enum class ShearModel { none, log };

/// Gust settings. Intensity is one scale factor on a unit-intensity process so
/// that the same noise at two levels differs only in scale (docs/model.md §9).
struct GustParams {
  GustModelKind model = GustModelKind::none;
  GustField field = GustField::shared;
  /// `paper`: mean gust speed [m/s] (mild 2, strong 5).
  double paper_mean_speed_mps = 0.0;
  double paper_knot_interval_s = 4.0;     ///< spacing of the smooth gust series' knots
  double paper_speed_spread = 0.35;       ///< relative std of the knot speeds
  double paper_direction_step_rad = 0.8;  ///< std of the knot-to-knot direction change
  /// `dryden`: W20, wind at 20 ft for the low-altitude σ [m/s] (light 7.7, severe 23.2).
  double dryden_w20_mps = 0.0;
  /// `dryden`: σ above 2000 ft from the exceedance table [m/s].
  double dryden_sigma_high_mps = 0.0;
  /// `dryden`: sweep speed for τ = L/V [m/s]; a fixed figure so that the noise
  /// realisation does not depend on how the vehicle flies.
  double dryden_sweep_speed_mps = 12.0;
  // `correlated` field (docs/model.md §9): a frozen isotropic Dryden field of
  // random Fourier modes, advected with the mean wind at release height.
  int field_modes = 32;                    ///< Fourier modes of one run's field
  double field_length_m = 533.4;           ///< L of the field's spectrum (MIL-F-8785C above 2000 ft: 1750 ft)
  double field_min_wavelength_m = 50.0;    ///< shorter eddies are left out (four samples a wavelength at 12 m/s)
  /// Each parafoil samples the field this often [s]; in between its gust is
  /// interpolated linearly, one interval late.
  double field_sample_interval_s = 1.0;
  bool field_vertical = true;  ///< false: the field's vertical component is left out
  /// Random-sweeping decorrelation speed [m/s]: mode k changes at k·this
  /// (0: frozen). A fixed figure, not the level's σ, so that two levels of a
  /// run differ only in scale.
  double field_eddy_speed_mps = 1.6;
  /// L of the second, low-altitude field [m]: below 2000 ft the gust blends
  /// the two so that its integral scale follows MIL-F-8785C's L_u and L_w of
  /// the height, down to this (shorter eddies are not resolved at one sample a
  /// second).
  double field_low_length_m = 100.0;
};

/// What a guidance unit measures to estimate the wind (`sensed`, docs/model.md
/// §9): the wind is its GPS ground velocity less its air velocity from
/// airspeed and heading, low-passed. Noise is drawn from the `sensors`
/// stream; the figures are pfmc's assumptions for a small autonomous
/// parafoil's GPS receiver, pitot probe and magnetometer.
struct SensorParams {
  double interval_s = 0.2;             ///< one measurement every this [s] (5 Hz GPS)
  double gps_velocity_sd_mps = 0.1;    ///< GPS ground-velocity noise per axis [m/s]
  double gps_latency_s = 0.2;          ///< GPS velocity age [s]
  double airspeed_sd_mps = 0.3;        ///< airspeed noise [m/s]
  double heading_sd_rad = 0.0174533;   ///< heading noise [rad] (1°)
  double heading_bias_sd_rad = 0.0349066;  ///< heading bias, one draw per parafoil and run [rad] (2°)
};

/// Mean wind (horizontal), optionally with a logarithmic shear profile.
struct MeanWind {
  double speed_mps = 0.0;        ///< at the reference height (6 m) when shear is on
  double toward_rad = 0.0;       ///< direction the air moves toward, heading convention
  ShearModel shear = ShearModel::none;
  double roughness_m = 0.1;      ///< z0 of the log law
  double reference_height_m = 6.0;
};

enum class GuidanceMode { svv, apf };
enum class EscapeSide { paper, kept };
enum class EnergyMode { homing, loiter_final };

/// SVV fields (Eq. 10–17).
struct SvvParams {
  GuidanceMode mode = GuidanceMode::svv;
  double omega_mps = 10.0;       ///< ω, traction strength (not given by the paper)
  double alpha = 0.02;           ///< buffer-edge strength ratio
  double beta = 0.9;             ///< obstacle-edge strength ratio: ω_p = β ω
  double buffer_m = 200.0;       ///< ΔR
  double epsilon = 1.0;          ///< ε, guidance-field gain
  double min_distance_m = 1.0;   ///< floor on d_i inside an obstacle
  /// Each obstacle is taken this much drift time nearer: its distance less
  /// this × the believed wind's speed toward it [s], so that wind carrying a
  /// parafoil toward a mountain brings the reaction forward and wind away
  /// from it changes nothing (0: the paper's fields).
  double lookahead_s = 10.0;
  /// En route, and this much sinking time nearer: by how far the boundary
  /// moves out while the level sinks with the parafoil (to the foot at most),
  /// sink rate / slope there × this [s], at most the buffer (0: the level of now).
  double sink_lookahead_s = 10.0;
  /// Eq. 17's escape side: from the sign of c = r_t × r_p every step, as the
  /// paper does (`paper`), or, en route (homing or approach), taken when an
  /// obstacle starts to act and kept while it acts and the traction has not
  /// turned by more than 45° (`kept`). Round a circle the two agree; along a wall c
  /// turns toward the target as the parafoil slides, the paper's rule
  /// reverses it, and it shuttles to and fro in front of the wall until it
  /// strikes (configs/ridge.json).
  EscapeSide escape_side = EscapeSide::kept;
  /// En route, each obstacle is also taken nearer by the parafoil's own air
  /// velocity toward it times this [s]: the wind's drift above plus this
  /// make the point the ground velocity carries it to. Negative: the time
  /// the vehicle needs to turn away, 90° at its turn rate plus its response
  /// time (5.5 s for the paper's vehicle); 0: wind only.
  double closing_lookahead_s = -1.0;
  /// En route, the avoidance priority a also stretches the glide: the
  /// commanded slope moves toward the shallowest by a, so a parafoil that
  /// meets terrain keeps the height it has.
  bool stretch_glide = true;
  /// En route, the traction heads for the waypoints of a route round the
  /// terrain the parafoil cannot clear at the height it will have there
  /// (core/route.hpp), planned when the straight line to its goal does not
  /// clear, keeping route_margin_m [m] from that terrain.
  bool route = true;
  double route_margin_m = 100.0;
};

/// One directed edge of the communication graph: `to` receives from `from`.
struct Edge {
  int to = 0;
  int from = 0;
  double weight = 1.0;           ///< w_ij, dimensionless
};

/// Consensus formation control (Eq. 18–23) and the limits and priorities pfmc
/// puts on it (docs/model.md §6; docs/model.md explains each).
struct FormationParams {
  std::vector<Edge> edges;
  std::vector<Vec2> offsets_m;              ///< h_i from the leader (world frame); [0] = 0
  std::vector<Vec2> landing_offsets_m;      ///< aim point = target + this
  double k_position_s2 = 0.01;              ///< stiffness on Eq. 19 [1/s²]; 1 is the paper's literal form
  double lambda_s = 0.5;                    ///< λ [1/s]
  double eta_s = 0.5;                       ///< η [1/s]
  double k_v_s = 0.5;                       ///< k_V of Eq. 22 [1/s]
  double rho0 = 0.02;                       ///< ρ0 of Eq. 22 [1/s²]
  double max_formation_accel_mps2 = 1.0;    ///< saturation of the summed consensus term
  double max_ref_accel_mps2 = 3.0;          ///< bound on v̇_d
  double ref_turn_rate_rad_s = 0.26;        ///< v_d turns toward the leader's SVV resultant no faster than this (15 °/s)
  double separation_full_m = 40.0;          ///< formation terms at full strength beyond this
  double separation_zero_m = 15.0;          ///< and switched off below this
  double separation_lookahead_s = 4.0;      ///< P_ik at the predicted closest approach within this
  double repulsion_cutoff_m = 150.0;        ///< P_ik beyond this is below 1e-4 and skipped
  double avoidance_lookahead_s = 8.0;       ///< avoidance has full priority when a contour is this close in time
  /// A follower whose avoidance acts drops the part of Eq. 19's pull and of
  /// v_d that points into the obstacle: its slot may lie beyond terrain it
  /// cannot clear, and it must not be pulled into it.
  bool yield_to_terrain = true;
};

/// Leader energy management (docs/model.md §8).
struct EnergyParams {
  EnergyMode mode = EnergyMode::loiter_final;
  double planning_glide_ratio = 2.2;        ///< air-relative glide flown before the final plan
  double final_gate_height_m = 100.0;       ///< h_FA
  double loiter_radius_m = 150.0;
  double loiter_upwind_m = 350.0;           ///< loiter centre distance upwind of the aim
  bool loiter_counterclockwise = true;
  double final_heading_rad = 0.785398;      ///< heading flown on final when the wind is calm
  /// The pattern measures its glide over the ground: the loiter exit and the
  /// pattern's glide slope from each leg's ground speed in the plan's wind,
  /// and the top airspeed into a headwind when short (false: the path at the
  /// planning glide through the air, as before); and a follower's distance
  /// to go is at least its straight line to its own aim.
  bool ground_glide = true;
  double calm_wind_mps = 0.5;               ///< below this the final heading above is used
  double final_turn_radius_m = 60.0;        ///< radius of the half-circle final turn onto the final heading
  double light_wind_mps = 2.0;              ///< below this the final may be flown on any heading clear of terrain
  double final_heading_tolerance_rad = 1.0472;  ///< otherwise at most this far from into-wind (60°)
};

/// The name a configuration file and a record use for each value of a
/// choice, in one place: the config reader accepts exactly these names and
/// the record writer writes them. A new gust model, guidance mode or the like
/// is a new enum value and a new row here (docs/extending.md).
template <class E>
struct Named {
  const char* name;
  E value;
};
inline constexpr Named<ObstacleModel> kObstacleModels[] = {
    {"summed", ObstacleModel::summed}, {"per_peak", ObstacleModel::per_peak}, {"cylinder", ObstacleModel::cylinder}};
inline constexpr Named<ShearModel> kShearModels[] = {{"none", ShearModel::none}, {"log", ShearModel::log}};
inline constexpr Named<GustModelKind> kGustModels[] = {
    {"none", GustModelKind::none}, {"paper", GustModelKind::paper}, {"dryden", GustModelKind::dryden}};
inline constexpr Named<GustField> kGustFields[] = {
    {"shared", GustField::shared}, {"independent", GustField::independent}, {"correlated", GustField::correlated}};
inline constexpr Named<WindEstimate> kWindEstimates[] = {
    {"truth", WindEstimate::truth}, {"mean", WindEstimate::mean}, {"lowpass", WindEstimate::lowpass},
    {"sensed", WindEstimate::sensed}};
inline constexpr Named<GuidanceMode> kGuidanceModes[] = {{"svv", GuidanceMode::svv}, {"apf", GuidanceMode::apf}};
inline constexpr Named<EscapeSide> kEscapeSides[] = {{"paper", EscapeSide::paper}, {"kept", EscapeSide::kept}};
inline constexpr Named<EnergyMode> kEnergyModes[] = {{"homing", EnergyMode::homing},
                                                     {"loiter_final", EnergyMode::loiter_final}};

/// The name of `value` in `table` ("?" if it has none).
template <class E, std::size_t N>
constexpr const char* name_of(const Named<E> (&table)[N], E value) {
  for (const Named<E>& row : table)
    if (row.value == value) return row.name;
  return "?";
}

/// Everything about a drop that does not change between Monte Carlo runs.
struct Scenario {
  std::string name = "unnamed";
  int n_parafoils = 1;
  std::vector<VehicleParams> vehicles;      ///< nominal, one per parafoil
  std::vector<ReleaseState> release;        ///< nominal release states
  TerrainParams terrain;                    ///< nominal terrain
  MeanWind mean_wind;                       ///< nominal mean wind
  Vec3 target_m = Vec3::Zero();
  SvvParams svv;
  FormationParams formation;
  EnergyParams energy;
  GustParams gusts;
  WindEstimate wind_estimate = WindEstimate::truth;
  double wind_estimate_tau_s = 5.0;         ///< low-pass time constant for `lowpass` and `sensed`
  SensorParams sensors;
  double dt_s = 0.1;
  double time_limit_s = 1500.0;
  double collision_distance_m = 8.0;
  double near_miss_distance_m = 20.0;
  double formation_error_bound_m = 50.0;    ///< "formed" means RMS slot error below this
};

/// A named random stream (docs/campaign.md §3).
enum class StreamTag : std::uint32_t {
  terrain = 1, initial_state = 2, vehicle = 3, mean_wind = 4, gusts = 5, sensors = 6
};

/// Everything a single run may vary. A run is a pure function of
/// (Scenario, RunInputs).
struct RunInputs {
  TerrainParams terrain;
  std::vector<ReleaseState> release;
  std::vector<VehicleParams> vehicles;
  MeanWind mean_wind;
  std::uint64_t campaign_seed = 0;          ///< gust streams derive from this and run_index
  std::uint64_t run_index = 0;
};

/// The nominal inputs of a scenario: its terrain, release states, vehicles and
/// mean wind, with gust streams keyed by (seed, run 0).
RunInputs nominal_inputs(const Scenario& scenario, std::uint64_t seed);

}  // namespace pfmc
