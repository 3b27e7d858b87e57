#include "montecarlo/dispersion.hpp"

#include <algorithm>
#include <cmath>

#include <boost/math/distributions/normal.hpp>
#include <boost/random/discrete_distribution.hpp>
#include <boost/random/normal_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>
#include <boost/random/uniform_real_distribution.hpp>

#include "core/terrain.hpp"
#include "montecarlo/json_reader.hpp"

namespace pfmc {

using nlohmann::json;
using namespace detail;

Distribution Distribution::constant(double v) {
  Distribution d;
  d.value = v;
  return d;
}

std::pair<double, double> Distribution::support() const {
  switch (kind) {
    case Kind::fixed: return {value, value};
    case Kind::uniform:
    case Kind::truncated_normal: return {min, max};
    case Kind::normal: return {-kInf, kInf};
    case Kind::choice: {
      const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
      return values.empty() ? std::pair{value, value} : std::pair{*lo, *hi};
    }
  }
  return {value, value};
}

double Distribution::sample(Engine& e) const {
  switch (kind) {
    case Kind::fixed: return value;
    case Kind::uniform: return boost::random::uniform_real_distribution<double>(min, max)(e);
    case Kind::normal: return boost::random::normal_distribution<double>(mean, stddev)(e);
    case Kind::truncated_normal: {
      boost::random::normal_distribution<double> n(mean, stddev);
      for (;;) {  // the loader guarantees the window holds at least 1e-3 of the mass
        const double x = n(e);
        if (x >= min && x <= max) return x;
      }
    }
    case Kind::choice: {
      if (weights.empty()) {
        boost::random::uniform_int_distribution<std::size_t> u(0, values.size() - 1);
        return values[u(e)];
      }
      boost::random::discrete_distribution<std::size_t> w(weights.begin(), weights.end());
      return values[w(e)];
    }
  }
  return value;
}

namespace {

Distribution read_distribution_unchecked(Reader& rd, const json& j, const std::string& ptr, const Range& range);

/// How wide a distribution over an unbounded quantity may be before the
/// draws stop describing a parafoil drop (a release 10^300 m away): its
/// values within ±max_abs, its standard deviation at most max_std.
struct Spread {
  double max_abs = kInf;
  double max_std = kInf;
};
/// Release and peak offsets in m: 20 km and a 5 km deviation are beyond any drop zone's errors.
const Spread kSpreadPosition{20000.0, 5000.0};

Distribution read_distribution(Reader& rd, const json& j, const std::string& ptr, const Range& range, const Spread& spread) {
  Distribution d = read_distribution_unchecked(rd, j, ptr, range);
  const auto within = [&](double v, const std::string& key) {
    if (std::isfinite(v) && std::abs(v) > spread.max_abs)
      rd.fail(ptr + key, "a value within ±" + fmt(spread.max_abs) + " (wider draws no longer describe a parafoil drop)", fmt(v));
  };
  switch (d.kind) {
    case Distribution::Kind::fixed: within(d.value, j.is_number() ? "" : "/value"); break;
    case Distribution::Kind::uniform: within(d.min, "/min"), within(d.max, "/max"); break;
    case Distribution::Kind::normal:
    case Distribution::Kind::truncated_normal:
      within(d.mean, "/mean");
      if (d.kind == Distribution::Kind::truncated_normal) within(d.min, "/min"), within(d.max, "/max");
      if (d.stddev > spread.max_std)
        rd.fail(ptr + "/std", "a standard deviation of at most " + fmt(spread.max_std) +
                                  " (wider draws no longer describe a parafoil drop)", fmt(d.stddev));
      break;
    case Distribution::Kind::choice:
      for (std::size_t k = 0; k < d.values.size(); ++k) within(d.values[k], "/values/" + std::to_string(k));
      break;
  }
  return d;
}

Distribution read_distribution_unchecked(Reader& rd, const json& j, const std::string& ptr, const Range& range) {
  Distribution d;
  if (j.is_number()) {
    d.value = rd.number_value(j, ptr, range, 0.0);
    return d;
  }
  if (!rd.object(j, ptr, {"dist", "value", "min", "max", "mean", "std", "values", "weights"})) return d;
  const std::string kind =
      rd.choice(j, "dist", ptr, "", {"fixed", "uniform", "normal", "truncated_normal", "choice"});
  auto need = [&](const char* key) {
    if (!j.contains(key)) rd.fail(ptr + "/" + key, std::string("a number (required by \"") + kind + "\")", "nothing");
  };
  if (kind.empty()) {
    if (!j.contains("dist")) rd.fail(ptr + "/dist", "one of \"fixed\" \"uniform\" \"normal\" \"truncated_normal\" \"choice\"", "nothing");
    return d;
  }
  if (kind == "fixed") {
    need("value");
    d.value = rd.number(j, "value", ptr, 0.0, range);
  } else if (kind == "uniform") {
    d.kind = Distribution::Kind::uniform;
    need("min");
    need("max");
    d.min = rd.number(j, "min", ptr, 0.0, range);
    d.max = rd.number(j, "max", ptr, 0.0, range);
    if (!(d.min < d.max)) rd.fail(ptr + "/max", "max > min (" + fmt(d.min) + ")", fmt(d.max));
  } else if (kind == "normal" || kind == "truncated_normal") {
    d.kind = kind == "normal" ? Distribution::Kind::normal : Distribution::Kind::truncated_normal;
    need("mean");
    need("std");
    d.mean = rd.number(j, "mean", ptr, 0.0);
    d.stddev = rd.number(j, "std", ptr, 1.0, kPositive);
    if (d.kind == Distribution::Kind::truncated_normal) {
      need("min");
      need("max");
      d.min = rd.number(j, "min", ptr, 0.0, range);
      d.max = rd.number(j, "max", ptr, 0.0, range);
      if (!(d.min < d.max)) {
        rd.fail(ptr + "/max", "max > min (" + fmt(d.min) + ")", fmt(d.max));
      } else if (d.stddev > 0.0) {
        const boost::math::normal_distribution<double> nd(d.mean, d.stddev);
        const double mass = boost::math::cdf(nd, d.max) - boost::math::cdf(nd, d.min);
        if (mass < 1e-3)
          rd.fail(ptr, "a truncation window holding at least 0.1 % of the normal's mass (it is resampled)", fmt(mass));
      }
    } else if (range.lo > -kInf || range.hi < kInf) {
      rd.fail(ptr + "/dist", "a bounded distribution here (" + range.describe() + "): use truncated_normal", "\"normal\"");
    }
  } else {
    d.kind = Distribution::Kind::choice;
    if (!j.contains("values") || !j["values"].is_array() || j["values"].empty()) {
      rd.fail(ptr + "/values", "a non-empty array of numbers", j.contains("values") ? show(j["values"]) : "nothing");
    } else {
      for (std::size_t k = 0; k < j["values"].size(); ++k)
        d.values.push_back(rd.number_value(j["values"][k], ptr + "/values/" + std::to_string(k), range, 0.0));
    }
    if (j.contains("weights")) {
      const json& w = j["weights"];
      if (!w.is_array() || w.size() != d.values.size()) {
        rd.fail(ptr + "/weights", "an array of " + std::to_string(d.values.size()) + " weights", show(w));
      } else {
        double sum = 0.0;
        for (std::size_t k = 0; k < w.size(); ++k) {
          d.weights.push_back(rd.number_value(w[k], ptr + "/weights/" + std::to_string(k), kNonNegative, 1.0));
          sum += d.weights.back();
        }
        if (!(sum > 0.0)) rd.fail(ptr + "/weights", "at least one positive weight", show(w));
      }
    }
  }
  return d;
}

}  // namespace

Dispersions parse_dispersions(const json& j, const std::string& file, const std::string& pointer,
                              std::vector<ConfigProblem>& problems) {
  Reader rd(file, problems);
  Dispersions d;
  if (!rd.object(j, pointer, {"mean_wind", "terrain", "release", "vehicle"})) return d;
  auto dist = [&](const json& obj, const char* key, const std::string& ptr, Distribution& out, const Range& r,
                  const Spread& spread = {}) {
    if (obj.contains(key)) out = read_distribution(rd, obj[key], ptr + "/" + key, r, spread);
    return obj.contains(key);
  };
  if (j.contains("mean_wind")) {
    const std::string p = pointer + "/mean_wind";
    const json& w = j["mean_wind"];
    if (rd.object(w, p, {"speed_mps", "toward_deg"})) {
      d.wind_speed_set = dist(w, "speed_mps", p, d.wind_speed_mps, {0.0, 40.0});
      d.wind_toward_set = dist(w, "toward_deg", p, d.wind_toward_deg, {-360.0, 720.0});
    }
  }
  if (j.contains("terrain")) {
    const std::string p = pointer + "/terrain";
    const json& t = j["terrain"];
    d.terrain_dispersed = true;
    if (rd.object(t, p, {"peak_height_scale", "peak_scale_scale", "peak_position_m", "random_peaks", "family",
                         "aim_clearance_m", "max_height_at_aim_m", "release_clearance_m"})) {
      dist(t, "peak_height_scale", p, d.peak_height_scale, {0.0, 10.0, true, false});
      dist(t, "peak_scale_scale", p, d.peak_scale_scale, {0.0, 10.0, true, false});
      dist(t, "peak_position_m", p, d.peak_position_m, kAny, kSpreadPosition);
      d.aim_clearance_m = rd.number(t, "aim_clearance_m", p, d.aim_clearance_m, kNonNegative);
      d.max_height_at_aim_m = rd.number(t, "max_height_at_aim_m", p, d.max_height_at_aim_m, kNonNegative);
      d.release_clearance_m = rd.number(t, "release_clearance_m", p, d.release_clearance_m, kNonNegative);
      if (t.contains("random_peaks")) {
        const std::string q = p + "/random_peaks";
        const json& r = t["random_peaks"];
        RandomPeaks& rp = d.random_peaks;
        if (rd.object(r, q, {"count", "height_m", "scale_m", "region_x_m", "region_y_m", "corridor_probability",
                             "corridor_half_width_m"})) {
          dist(r, "count", q, rp.count, {0.0, 20.0});
          dist(r, "height_m", q, rp.height_m, {0.0, 5000.0, true, false});
          dist(r, "scale_m", q, rp.scale_m, {0.0, 5000.0, true, false});
          double rx[2] = {rp.region_min_m[0], rp.region_max_m[0]}, ry[2] = {rp.region_min_m[1], rp.region_max_m[1]};
          if (r.contains("region_x_m")) rd.vec(r["region_x_m"], q + "/region_x_m", 2, rx);
          if (r.contains("region_y_m")) rd.vec(r["region_y_m"], q + "/region_y_m", 2, ry);
          if (!(rx[0] < rx[1])) rd.fail(q + "/region_x_m", "[min, max] with min < max", show(r["region_x_m"]));
          if (!(ry[0] < ry[1])) rd.fail(q + "/region_y_m", "[min, max] with min < max", show(r["region_y_m"]));
          rp.region_min_m[0] = rx[0];
          rp.region_max_m[0] = rx[1];
          rp.region_min_m[1] = ry[0];
          rp.region_max_m[1] = ry[1];
          rp.corridor_probability = rd.number(r, "corridor_probability", q, rp.corridor_probability, kUnit);
          rp.corridor_half_width_m = rd.number(r, "corridor_half_width_m", q, rp.corridor_half_width_m, kNonNegative);
        }
      }
      if (t.contains("family")) {
        const std::string q = p + "/family";
        const json& f = t["family"];
        TerrainFamily& tf = d.family;
        if (rd.object(f, q, {"kind", "kinds", "weights", "count", "along", "lateral_m", "spacing_m", "gap_m", "angle_deg",
                             "height_m", "scale_m"})) {
          tf.enabled = true;
          std::string names = "one of";
          for (const auto& row : kFamilyKinds) names += std::string(" \"") + row.name + "\"";
          auto kind_of = [&](const json& v, const std::string& ptr) {
            if (v.is_string()) {
              for (const auto& row : kFamilyKinds) {
                if (v.get<std::string>() == row.name) {
                  tf.kinds.push_back(row.value);
                  return;
                }
              }
            }
            rd.fail(ptr, names, show(v));
          };
          if (f.contains("kind") == f.contains("kinds")) {
            rd.fail(q + "/kind", "either \"kind\" (" + names + ") or \"kinds\" (an array of them), not both",
                    f.contains("kind") ? "both" : "neither");
          } else if (f.contains("kind")) {
            kind_of(f["kind"], q + "/kind");
            if (f.contains("weights")) rd.fail(q + "/weights", "weights only with \"kinds\"", show(f["weights"]));
          } else {
            const json& ks = f["kinds"];
            if (!ks.is_array() || ks.empty() || ks.size() > 16) {
              rd.fail(q + "/kinds", "a non-empty array of kinds, each " + names, show(ks));
            } else {
              for (std::size_t k = 0; k < ks.size(); ++k) kind_of(ks[k], q + "/kinds/" + std::to_string(k));
              if (f.contains("weights")) {
                const json& w = f["weights"];
                if (!w.is_array() || w.size() != ks.size()) {
                  rd.fail(q + "/weights", "an array of " + std::to_string(ks.size()) + " weights (one per kind)", show(w));
                } else {
                  double sum = 0.0;
                  for (std::size_t k = 0; k < w.size(); ++k) {
                    tf.weights.push_back(rd.number_value(w[k], q + "/weights/" + std::to_string(k), kNonNegative, 0.0));
                    sum += tf.weights.back();
                  }
                  if (!(sum > 0.0)) rd.fail(q + "/weights", "at least one positive weight", show(w));
                }
              }
            }
          }
          dist(f, "count", q, tf.count, {1.0, 10.0});
          dist(f, "along", q, tf.along, {0.0, 1.0});
          dist(f, "lateral_m", q, tf.lateral_m, {0.0, 10000.0});
          dist(f, "spacing_m", q, tf.spacing_m, {0.0, 5000.0, true, false});
          dist(f, "gap_m", q, tf.gap_m, {0.0, 5000.0});
          dist(f, "angle_deg", q, tf.angle_deg, {-360.0, 360.0});
          dist(f, "height_m", q, tf.height_m, {0.0, 5000.0, true, false});
          dist(f, "scale_m", q, tf.scale_m, {0.0, 5000.0, true, false});
        }
      }
    }
  }
  if (j.contains("release")) {
    const std::string p = pointer + "/release";
    const json& r = j["release"];
    if (rd.object(r, p, {"position_m", "altitude_m", "heading_deg", "airspeed_mps"})) {
      dist(r, "position_m", p, d.release_position_m, kAny, kSpreadPosition);
      dist(r, "altitude_m", p, d.release_altitude_m, kAny, {2000.0, 1000.0});
      dist(r, "heading_deg", p, d.release_heading_deg, kAny, {360.0, 180.0});
      dist(r, "airspeed_mps", p, d.release_airspeed_mps, kAny, {10.0, 5.0});
    }
  }
  if (j.contains("vehicle")) {
    const std::string p = pointer + "/vehicle";
    const json& v = j["vehicle"];
    if (rd.object(v, p, {"airspeed_scale", "glide_ratio_scale"})) {
      dist(v, "airspeed_scale", p, d.airspeed_scale, {0.5, 1.5});
      dist(v, "glide_ratio_scale", p, d.glide_ratio_scale, {0.5, 1.5});
    }
  }
  return d;
}

namespace {

/// Terrain as the draws make it from the nominal scenario's peaks.
TerrainParams build_terrain(const TerrainParams& nominal, const RunDraws& dr) {
  TerrainParams t = nominal;
  for (std::size_t k = 0; k < t.peaks.size(); ++k) {
    Peak& p = t.peaks[k];
    p.height_m *= dr.peak_height_scale[k];
    p.xs_m *= dr.peak_scale_scale[k];
    p.ys_m *= dr.peak_scale_scale[k];
    p.cylinder_radius_m *= dr.peak_scale_scale[k];
    p.x_m += dr.peak_dx_m[k];
    p.y_m += dr.peak_dy_m[k];
  }
  t.peaks.insert(t.peaks.end(), dr.extra_peaks.begin(), dr.extra_peaks.end());
  t.peaks.insert(t.peaks.end(), dr.family_peaks.begin(), dr.family_peaks.end());
  return t;
}

/// Which terrain rule a sample breaks first (parafoil by parafoil: height at
/// the aim, a peak near the aim, the release clearance), or none.
enum class Rejection { none, height_at_aim, aim_clearance, release_clearance };

Rejection terrain_rejection(const Dispersions& d, const Scenario& nominal, const TerrainParams& t) {
  for (int i = 0; i < nominal.n_parafoils; ++i) {
    const Vec2 aim = nominal.target_m.head<2>() + nominal.formation.landing_offsets_m[i];
    if (terrain_height_m(t, aim.x(), aim.y()) - t.base_m > d.max_height_at_aim_m) return Rejection::height_at_aim;
    for (const Peak& p : t.peaks)
      if ((Vec2(p.x_m, p.y_m) - aim).norm() < d.aim_clearance_m) return Rejection::aim_clearance;
    const Vec3& r = nominal.release[i].p_m;
    if (terrain_height_m(t, r.x(), r.y()) > r.z() - d.release_clearance_m) return Rejection::release_clearance;
  }
  return Rejection::none;
}

/// The ends of the line the family and the corridor are placed along: the
/// centroid of the nominal release points and the target.
std::pair<Vec2, Vec2> path_ends(const Scenario& nominal) {
  Vec2 c = Vec2::Zero();
  for (const ReleaseState& r : nominal.release) c += r.p_m.head<2>();
  return {Vec2(c / static_cast<double>(nominal.release.size())), Vec2(nominal.target_m.head<2>())};
}

/// One terrain sample into dr, in the order of docs/campaign.md §2: the jitter
/// of the nominal peaks, the random peaks, then the family. `forced_kind`: see draw_family.
void draw_terrain_sample(const Dispersions& d, const Scenario& nominal, Engine& e, RunDraws& dr, int forced_kind = -1) {
  const std::size_t n_nom = nominal.terrain.peaks.size();
  const auto [corridor_a, corridor_b] = path_ends(nominal);
  dr.peak_height_scale.assign(n_nom, 1.0);
  dr.peak_scale_scale.assign(n_nom, 1.0);
  dr.peak_dx_m.assign(n_nom, 0.0);
  dr.peak_dy_m.assign(n_nom, 0.0);
  for (std::size_t k = 0; k < n_nom; ++k) {
    dr.peak_height_scale[k] = d.peak_height_scale.sample(e);
    dr.peak_scale_scale[k] = d.peak_scale_scale.sample(e);
    dr.peak_dx_m[k] = d.peak_position_m.sample(e);
    dr.peak_dy_m[k] = d.peak_position_m.sample(e);
  }
  const RandomPeaks& rp = d.random_peaks;
  const int count = std::max(0, static_cast<int>(std::lround(rp.count.sample(e))));
  dr.extra_peaks.clear();
  boost::random::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int k = 0; k < count; ++k) {
    Peak p;
    p.height_m = rp.height_m.sample(e);
    p.xs_m = p.ys_m = rp.scale_m.sample(e);
    p.cylinder_radius_m = p.xs_m;
    // Four uniforms always, used or not: the draw count per peak is fixed.
    const double pick = u01(e), s = u01(e), a = u01(e), b = u01(e);
    if (pick < rp.corridor_probability) {
      const Vec2 along = corridor_b - corridor_a;
      const Vec2 side = along.norm() > 0.0 ? Vec2(Vec2(-along.y(), along.x()) / along.norm()) : Vec2(0.0, 1.0);
      const Vec2 c = corridor_a + s * along + (2.0 * a - 1.0) * rp.corridor_half_width_m * side;
      p.x_m = c.x();
      p.y_m = c.y();
    } else {
      p.x_m = rp.region_min_m[0] + a * (rp.region_max_m[0] - rp.region_min_m[0]);
      p.y_m = rp.region_min_m[1] + b * (rp.region_max_m[1] - rp.region_min_m[1]);
    }
    dr.extra_peaks.push_back(p);
  }
  // The family last, so that a campaign without one draws what it always did.
  dr.family = d.family.enabled;
  dr.family_peaks.clear();
  if (d.family.enabled) {
    FamilyDraw fd = draw_family(d.family, corridor_a, corridor_b, e, forced_kind);
    dr.family_kind = fd.kind;
    dr.family_peaks = std::move(fd.peaks);
  }
}

}  // namespace

FamilyDraw draw_family(const TerrainFamily& f, const Vec2& a, const Vec2& b, Engine& e, int forced_kind) {
  // The instance's draws, every one whatever the kind (docs/campaign.md §2).
  std::size_t pick = 0;
  if (f.kinds.size() > 1) {
    Distribution k;
    k.kind = Distribution::Kind::choice;
    for (std::size_t i = 0; i < f.kinds.size(); ++i) k.values.push_back(static_cast<double>(i));
    k.weights = f.weights;
    pick = static_cast<std::size_t>(k.sample(e));
  }
  if (forced_kind >= 0) pick = static_cast<std::size_t>(forced_kind);
  const int n = std::clamp(static_cast<int>(std::lround(f.count.sample(e))), 1, 10);
  const double along = f.along.sample(e);
  const double lateral = f.lateral_m.sample(e);
  boost::random::uniform_real_distribution<double> u01(0.0, 1.0);
  const double side = u01(e) < 0.5 ? 1.0 : -1.0;
  const double spacing = f.spacing_m.sample(e);
  const double gap = f.gap_m.sample(e);
  const double angle = f.angle_deg.sample(e) * kPi / 180.0;
  // Two slots per peak of the count (wall_gap has two walls), used or not.
  struct Slot {
    double along, lateral, height, scale;
  };
  std::vector<Slot> slots(2 * static_cast<std::size_t>(n));
  for (Slot& s : slots) {
    s.along = f.along.sample(e);
    s.lateral = f.lateral_m.sample(e);
    s.lateral *= u01(e) < 0.5 ? 1.0 : -1.0;
    s.height = f.height_m.sample(e);
    s.scale = f.scale_m.sample(e);
  }

  const double len = (b - a).norm();
  const Vec2 u = (b - a) / len, nrm(-u.y(), u.x());  // along the path; to its left
  auto at = [&](double frac, double lat) -> Vec2 { return a + frac * len * u + lat * nrm; };
  FamilyDraw out;
  out.kind = f.kinds[pick];
  auto add = [&](const Vec2& c, const Slot& s) {
    Peak p;
    p.x_m = c.x();
    p.y_m = c.y();
    p.height_m = s.height;
    p.xs_m = p.ys_m = p.cylinder_radius_m = s.scale;
    out.peaks.push_back(p);
  };
  const double centre = side * lateral;
  const double mid = 0.5 * (n - 1);
  switch (out.kind) {
    case FamilyKind::on_path:
      for (int k = 0; k < n; ++k) add(at(slots[k].along, 0.0), slots[k]);
      break;
    case FamilyKind::beside:
      for (int k = 0; k < n; ++k) add(at(slots[k].along, slots[k].lateral), slots[k]);
      break;
    case FamilyKind::across:
      for (int k = 0; k < n; ++k) add(at(along, centre + (k - mid) * spacing), slots[k]);
      break;
    case FamilyKind::wall_gap: {
      // Slots 0..n−1: the wall on the left (+), innermost first; n..2n−1: the right one.
      const double left_inner = centre + 0.5 * gap + slots[0].scale;
      const double right_inner = centre - 0.5 * gap - slots[n].scale;
      for (int k = 0; k < n; ++k) add(at(along, left_inner + k * spacing), slots[k]);
      for (int k = 0; k < n; ++k) add(at(along, right_inner - k * spacing), slots[n + k]);
      break;
    }
    case FamilyKind::ridge: {
      const Vec2 c = at(along, centre), r = std::cos(angle) * u + std::sin(angle) * nrm;
      for (int k = 0; k < n; ++k) add(c + (k - mid) * spacing * r, slots[k]);
      break;
    }
  }
  return out;
}

void check_terrain_family(const Dispersions& d, const Scenario& nominal, const std::string& file,
                          std::vector<ConfigProblem>& problems) {
  const TerrainFamily& f = d.family;
  if (!f.enabled || f.kinds.empty()) return;
  Reader rd(file, problems);
  const std::string ptr = "/dispersions/terrain/family";
  const auto [a, b] = path_ends(nominal);
  const double len = (b - a).norm();
  if (!(len >= 1.0)) {
    rd.fail(ptr, "a target at least 1 m from the centroid of the release points (the family is placed along that line)",
            fmt(len) + " m");
    return;
  }
  const Vec2 u = (b - a) / len, nrm(-u.y(), u.x());
  const auto [f_lo, f_hi] = f.along.support();
  const auto [l_lo, l_hi] = f.lateral_m.support();
  // A peak is refused within aim_clearance_m of an aim point. The distance to a
  // point is convex, so if every corner of the region where a kind's peaks are
  // centred lies that close to one aim, every peak of the kind does.
  auto always_near_an_aim = [&](const std::vector<Vec2>& corners, double& farthest) {
    for (int i = 0; i < nominal.n_parafoils; ++i) {
      const Vec2 aim = nominal.target_m.head<2>() + nominal.formation.landing_offsets_m[i];
      double far = 0.0;
      for (const Vec2& c : corners) far = std::max(far, (c - aim).norm());
      if (far < d.aim_clearance_m) {
        farthest = far;
        return true;
      }
    }
    return false;
  };
  auto where = [&](std::size_t k) {
    return f.kinds.size() > 1 ? ptr + "/kinds/" + std::to_string(k) : ptr;
  };
  for (std::size_t k = 0; k < f.kinds.size(); ++k) {
    if (!f.weights.empty() && !(f.weights[k] > 0.0)) continue;  // never drawn
    const FamilyKind kind = f.kinds[k];
    const std::string name = name_of(kFamilyKinds, kind);
    std::vector<Vec2> corners;
    if (kind == FamilyKind::on_path) {
      corners = {a + f_lo * len * u, a + f_hi * len * u};
    } else if (kind == FamilyKind::beside) {
      for (double fr : {f_lo, f_hi})
        for (double l : {l_lo, l_hi, -l_lo, -l_hi}) corners.push_back(a + fr * len * u + l * nrm);
    }
    double farthest = 0.0;
    if (!corners.empty() && always_near_an_aim(corners, farthest)) {
      rd.fail(where(k),
              "a family that leaves the aim points clear: along " + fmt(f_lo) + " to " + fmt(f_hi) + " of |AB| = " +
                  fmt(len) + " m puts every " + name + " peak centre within aim_clearance_m (" + fmt(d.aim_clearance_m) +
                  " m) of an aim point",
              "peak centres at most " + fmt(farthest) + " m from it");
      continue;
    }
    // The statistical test: whole terrain samples, as a run draws them, with this kind.
    Engine e = make_engine(0x66616d696c79ull /* "family" */, k, StreamTag::terrain, 0);
    int accepted = 0, why[4] = {0, 0, 0, 0};
    for (int t = 0; t < kFamilyTrials; ++t) {
      RunDraws dr;
      draw_terrain_sample(d, nominal, e, dr, static_cast<int>(k));
      const Rejection r = terrain_rejection(d, nominal, build_terrain(nominal.terrain, dr));
      accepted += r == Rejection::none;
      ++why[static_cast<int>(r)];
    }
    if (accepted < kFamilyMinAccepted) {
      rd.fail(where(k),
              "a family that leaves the release points and the target clear (at least " +
                  std::to_string(kFamilyMinAccepted) + " of " + std::to_string(kFamilyTrials) +
                  " trial terrains acceptable" + (f.kinds.size() > 1 ? ", for kind " + name : std::string()) + ")",
              std::to_string(accepted) + " of " + std::to_string(kFamilyTrials) + " trial terrains were acceptable (" +
                  std::to_string(why[static_cast<int>(Rejection::aim_clearance)]) + " with peaks within aim_clearance_m of an aim, " +
                  std::to_string(why[static_cast<int>(Rejection::height_at_aim)]) + " above max_height_at_aim_m at an aim, " +
                  std::to_string(why[static_cast<int>(Rejection::release_clearance)]) +
                  " within release_clearance_m of a release point)");
    }
  }
}

RunDraws draw_run(const Dispersions& d, const Scenario& nominal, std::uint64_t campaign_seed, std::uint64_t run) {
  RunDraws dr;
  {
    Engine e = make_engine(campaign_seed, run, StreamTag::mean_wind, 0);
    dr.wind_speed_set = d.wind_speed_set;
    dr.wind_toward_set = d.wind_toward_set;
    dr.wind_speed_mps = d.wind_speed_mps.sample(e);
    dr.wind_toward_deg = d.wind_toward_deg.sample(e);
  }
  {
    // Terrain: draw everything, check, and on rejection draw everything again
    // from the same stream, so the accepted sample is reproducible.
    Engine e = make_engine(campaign_seed, run, StreamTag::terrain, 0);
    for (int attempt = 0;; ++attempt) {
      if (attempt == 1000)
        throw ConfigError({{"(campaign)", "/dispersions/terrain", "dispersions that give acceptable terrain",
                            "1000 rejected terrain samples in a row for run " + std::to_string(run)}});
      draw_terrain_sample(d, nominal, e, dr);
      if (!d.terrain_dispersed ||
          terrain_rejection(d, nominal, build_terrain(nominal.terrain, dr)) == Rejection::none) {
        dr.terrain_redraws = attempt;
        break;
      }
    }
  }
  const int n = nominal.n_parafoils;
  for (int i = 0; i < n; ++i) {
    Engine e = make_engine(campaign_seed, run, StreamTag::initial_state, static_cast<std::uint32_t>(i));
    const double dx = d.release_position_m.sample(e), dy = d.release_position_m.sample(e);
    const double dz = d.release_altitude_m.sample(e);
    dr.release_offset_m.emplace_back(dx, dy, dz);
    dr.release_heading_offset_deg.push_back(d.release_heading_deg.sample(e));
    dr.release_airspeed_offset_mps.push_back(d.release_airspeed_mps.sample(e));
  }
  for (int i = 0; i < n; ++i) {
    Engine e = make_engine(campaign_seed, run, StreamTag::vehicle, static_cast<std::uint32_t>(i));
    dr.airspeed_scale.push_back(d.airspeed_scale.sample(e));
    dr.glide_ratio_scale.push_back(d.glide_ratio_scale.sample(e));
  }
  return dr;
}

RunInputs apply_draws(const RunDraws& dr, const Scenario& sc, std::uint64_t campaign_seed, std::uint64_t run) {
  RunInputs in = nominal_inputs(sc, campaign_seed);
  in.run_index = run;
  if (dr.wind_speed_set) in.mean_wind.speed_mps = dr.wind_speed_mps;
  if (dr.wind_toward_set) in.mean_wind.toward_rad = dr.wind_toward_deg * kPi / 180.0;
  in.terrain = build_terrain(sc.terrain, dr);
  for (int i = 0; i < sc.n_parafoils; ++i) {
    VehicleParams& v = in.vehicles[i];
    v.trim_airspeed_mps *= dr.airspeed_scale[i];
    v.min_airspeed_mps *= dr.airspeed_scale[i];
    v.max_airspeed_mps *= dr.airspeed_scale[i];
    v.shallow_glide_ratio *= dr.glide_ratio_scale[i];
    v.steep_glide_ratio *= dr.glide_ratio_scale[i];
    ReleaseState& r = in.release[i];
    r.p_m += dr.release_offset_m[i];
    r.heading_rad += dr.release_heading_offset_deg[i] * kPi / 180.0;
    r.airspeed_mps = std::clamp(r.airspeed_mps * dr.airspeed_scale[i] + dr.release_airspeed_offset_mps[i],
                                v.min_airspeed_mps, v.max_airspeed_mps);
    r.gamma_rad = v.gamma_shallow_rad();
  }
  return in;
}

json inputs_json(const RunInputs& in, const RunDraws& dr) {
  json j;
  j["mean_wind"] = {{"speed_mps", in.mean_wind.speed_mps}, {"toward_deg", in.mean_wind.toward_rad * 180.0 / kPi}};
  json peaks = json::array();
  for (const Peak& p : in.terrain.peaks)
    peaks.push_back({{"x_m", p.x_m}, {"y_m", p.y_m}, {"height_m", p.height_m}, {"xs_m", p.xs_m}, {"ys_m", p.ys_m}});
  j["terrain"] = {{"n_peaks", in.terrain.peaks.size()}, {"redraws", dr.terrain_redraws}, {"peaks", peaks}};
  if (dr.family)  // only with a family configured, so that other records keep their bytes
    j["terrain"]["family"] = {{"kind", name_of(kFamilyKinds, dr.family_kind)},
                              {"first_peak", in.terrain.peaks.size() - dr.family_peaks.size()},
                              {"n_peaks", dr.family_peaks.size()}};
  json rel = json::array(), veh = json::array();
  for (std::size_t i = 0; i < in.release.size(); ++i) {
    const ReleaseState& r = in.release[i];
    rel.push_back({{"p_m", {r.p_m.x(), r.p_m.y(), r.p_m.z()}},
                   {"heading_deg", r.heading_rad * 180.0 / kPi},
                   {"airspeed_mps", r.airspeed_mps}});
    veh.push_back({{"airspeed_scale", dr.airspeed_scale[i]}, {"glide_ratio_scale", dr.glide_ratio_scale[i]}});
  }
  j["release"] = rel;
  j["vehicle"] = veh;
  return j;
}

}  // namespace pfmc
