// What is random in a campaign and how (issue 3, docs/campaign.md §3). Every run draws
// all of its dispersions up front, in a fixed order, from streams keyed by
// (campaign seed, run, stream tag, sub-index); the case never enters a seed,
// so run k of every case sees the same draws (common random numbers).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/random.hpp"
#include "core/scenario.hpp"
#include "montecarlo/config.hpp"

namespace pfmc {

/// A scalar distribution. Truncated normals are truncated by resampling.
struct Distribution {
  enum class Kind { fixed, uniform, normal, truncated_normal, choice };
  Kind kind = Kind::fixed;
  double value = 0.0;               ///< fixed
  double min = 0.0, max = 0.0;      ///< uniform; truncated_normal bounds
  double mean = 0.0, stddev = 0.0;  ///< normal, truncated_normal
  std::vector<double> values;       ///< choice
  std::vector<double> weights;      ///< choice (empty: equal)

  /// One draw. Each kind consumes a fixed number of engine outputs except the
  /// truncated normal, which resamples (its own stream keeps that harmless).
  double sample(Engine& e) const;
  static Distribution constant(double v);
  /// Smallest and largest value a draw can take (±inf for a normal).
  std::pair<double, double> support() const;
};

/// Peaks added at random, uniform over a region or, with probability
/// corridor_probability, along the release-to-target corridor.
struct RandomPeaks {
  Distribution count = Distribution::constant(0.0);  ///< rounded to an integer ≥ 0
  Distribution height_m = Distribution::constant(600.0);
  Distribution scale_m = Distribution::constant(180.0);  ///< xs = ys
  double region_min_m[2] = {-2000.0, -2000.0};
  double region_max_m[2] = {2000.0, 2000.0};
  double corridor_probability = 0.0;
  double corridor_half_width_m = 300.0;
};

/// Where a terrain family puts its peaks, relative to the line from the
/// centroid of the release points (A) to the target (B) (docs/campaign.md §2).
enum class FamilyKind { on_path, beside, across, wall_gap, ridge };
inline constexpr Named<FamilyKind> kFamilyKinds[] = {{"on_path", FamilyKind::on_path},
                                                     {"beside", FamilyKind::beside},
                                                     {"across", FamilyKind::across},
                                                     {"wall_gap", FamilyKind::wall_gap},
                                                     {"ridge", FamilyKind::ridge}};

/// Peaks in the way: one family instance per terrain sample, drawn after every
/// other terrain draw of the sample. Every field is shared by the kinds.
struct TerrainFamily {
  bool enabled = false;
  std::vector<FamilyKind> kinds;  ///< `kind` (one) or `kinds` (a choice)
  std::vector<double> weights;    ///< with `kinds`; empty: equal
  Distribution count = Distribution::constant(1.0);  ///< peaks (per wall for wall_gap), rounded, [1, 10]
  Distribution along = [] {                           ///< fraction of |AB| from A
    Distribution d;
    d.kind = Distribution::Kind::uniform;
    d.min = 0.35;
    d.max = 0.75;
    return d;
  }();
  Distribution lateral_m = Distribution::constant(0.0);   ///< sideways offset, sign drawn 50/50
  Distribution spacing_m = Distribution::constant(250.0);  ///< between neighbouring peaks of a row or chain
  Distribution gap_m = Distribution::constant(200.0);      ///< wall_gap: innermost centres' distance − their two scales
  Distribution angle_deg = Distribution::constant(90.0);   ///< ridge: 0 along the path, 90 across (to the left)
  Distribution height_m = Distribution::constant(1500.0);  ///< per peak
  Distribution scale_m = Distribution::constant(200.0);    ///< per peak: xs = ys = cylinder radius
};

/// One family instance: the kind drawn and its peaks. `a`, `b`: the line's ends
/// (release centroid, target), |b − a| > 0. `forced_kind` ≥ 0 replaces the
/// drawn kind (index into f.kinds), for the load-time trial; the draws are the same.
struct FamilyDraw {
  FamilyKind kind = FamilyKind::on_path;
  std::vector<Peak> peaks;
};
FamilyDraw draw_family(const TerrainFamily& f, const Vec2& a, const Vec2& b, Engine& e, int forced_kind = -1);

struct Dispersions {
  // Mean wind (absolute values replacing the scenario's).
  bool wind_speed_set = false, wind_toward_set = false;
  Distribution wind_speed_mps, wind_toward_deg;
  // Terrain: jitter of the scenario's peaks, then random extra peaks.
  Distribution peak_height_scale = Distribution::constant(1.0);
  Distribution peak_scale_scale = Distribution::constant(1.0);
  Distribution peak_position_m = Distribution::constant(0.0);  ///< added to x and to y
  RandomPeaks random_peaks;
  TerrainFamily family;                ///< /dispersions/terrain/family: drawn after the random peaks
  bool terrain_dispersed = false;      ///< /dispersions/terrain given: only then are samples checked and redrawn
  double aim_clearance_m = 250.0;      ///< no peak centre this close to an aim point...
  double max_height_at_aim_m = 5.0;    ///< ...and terrain at an aim at most this high
  double release_clearance_m = 100.0;  ///< terrain at least this far below every release point
  // Release state, per parafoil, added to the scenario's.
  Distribution release_position_m = Distribution::constant(0.0);  ///< to x and to y
  Distribution release_altitude_m = Distribution::constant(0.0);
  Distribution release_heading_deg = Distribution::constant(0.0);
  Distribution release_airspeed_mps = Distribution::constant(0.0);
  // Vehicle spread, per parafoil, multiplying the scenario's.
  Distribution airspeed_scale = Distribution::constant(1.0);     ///< trim, min and max airspeed
  Distribution glide_ratio_scale = Distribution::constant(1.0);  ///< shallow and steep glide ratios
};

/// Reads /dispersions of a campaign file. Problems go to `problems`.
Dispersions parse_dispersions(const nlohmann::json& j, const std::string& file, const std::string& pointer,
                              std::vector<ConfigProblem>& problems);

/// The load-time test of /dispersions/terrain/family against the base
/// scenario's geometry: impossible geometry, then kFamilyTrials terrain samples
/// per kind from a fixed stream, each checked by the terrain rejection rules;
/// fewer than kFamilyMinAccepted acceptable ones is a problem (docs/campaign.md §2).
inline constexpr int kFamilyTrials = 200;
inline constexpr int kFamilyMinAccepted = 4;  ///< 2 % of kFamilyTrials
void check_terrain_family(const Dispersions& d, const Scenario& nominal, const std::string& file,
                          std::vector<ConfigProblem>& problems);

/// The draws of one run, independent of the case.
struct RunDraws {
  bool wind_speed_set = false, wind_toward_set = false;
  double wind_speed_mps = 0.0, wind_toward_deg = 0.0;
  std::vector<double> peak_height_scale, peak_scale_scale, peak_dx_m, peak_dy_m;  ///< per nominal peak
  std::vector<Peak> extra_peaks;
  bool family = false;                       ///< a terrain family is configured
  FamilyKind family_kind = FamilyKind::on_path;
  std::vector<Peak> family_peaks;            ///< after the extra peaks in the run's terrain
  int terrain_redraws = 0;                   ///< rejected terrain samples (redrawn from the same stream)
  std::vector<Vec3> release_offset_m;        ///< per parafoil
  std::vector<double> release_heading_offset_deg, release_airspeed_offset_mps;
  std::vector<double> airspeed_scale, glide_ratio_scale;
};

/// Draws every dispersion of run `run`. Pure function of its arguments; the
/// nominal scenario only sets sizes and the rejection geometry.
RunDraws draw_run(const Dispersions& d, const Scenario& nominal, std::uint64_t campaign_seed, std::uint64_t run);

/// Applies the draws to one case's scenario: the run's inputs.
RunInputs apply_draws(const RunDraws& draws, const Scenario& scenario, std::uint64_t campaign_seed, std::uint64_t run);

/// The sampled inputs as recorded in runs.jsonl and inputs.jsonl.
nlohmann::json inputs_json(const RunInputs& in, const RunDraws& draws);

}  // namespace pfmc
