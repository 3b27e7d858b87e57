// Keeps docs/extending.md's recipes true: every named choice (a row of the
// tables in core/scenario.hpp) is read from a scenario file, reaches the
// code that acts on it and shows in what a run produces.
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/simulate.hpp"
#include "core/wind.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/config.hpp"

namespace {

/// Where the series models write their (zero) vertical gust.
double unused_z[64];


using nlohmann::json;

/// Three parafoils gliding east toward a 900 m peak in the way, 3 m/s of wind.
json base_scenario() {
  return json::parse(R"({
    "name": "extending", "dt_s": 0.1, "time_limit_s": 900, "target_m": [3500, 0, 0],
    "parafoils": [{"release_m": [-3500, 0, 1600], "heading_deg": 0},
                  {"release_m": [-3560, 60, 1600], "heading_deg": 0},
                  {"release_m": [-3560, -60, 1600], "heading_deg": 0}],
    "formation": {"offsets_m": [[0, 0], [-60, 60], [-60, -60]],
                  "edges": [{"to": 1, "from": 0}, {"to": 2, "from": 0}]},
    "terrain": {"peaks": [{"x_m": 0, "y_m": 10, "height_m": 900, "xs_m": 500, "ys_m": 500}]},
    "wind": {"mean": {"speed_mps": 3, "toward_deg": 20}}
  })");
}

pfmc::Scenario parse(const json& j) { return pfmc::parse_scenario(j, "extending.json"); }

/// The sampled standard deviation of the first parafoil's gust speed over 200 s [m/s].
double gust_spread_mps(const pfmc::GustParams& g, std::vector<double>* series) {
  pfmc::GustGenerator gen(g, 3, 7, 0, 0.3, 0.1);
  const double heights[3] = {1000.0, 1000.0, 1000.0};
  pfmc::Vec2 out[3];
  double sum = 0.0, sum_sq = 0.0;
  const int steps = 2000;
  for (int k = 0; k < steps; ++k) {
    // Flying east at 12 m/s, 60 m apart (a correlated field samples where each one is).
    const pfmc::Vec3 pos[3] = {{1.2 * k, 0.0, 1000.0}, {1.2 * k - 60.0, 60.0, 1000.0}, {1.2 * k - 60.0, -60.0, 1000.0}};
    gen.advance(0.1 * k, pos, heights, out, unused_z);
    series->push_back(out[0].x());
    sum += out[0].x();
    sum_sq += out[0].x() * out[0].x();
  }
  const double mean = sum / steps;
  return std::sqrt(std::max(0.0, sum_sq / steps - mean * mean));
}

}  // namespace

TEST(Extending, EveryGustModelIsReadDrawnAndRecorded) {
  std::set<std::vector<double>> series_seen;
  for (const auto& row : pfmc::kGustModels) {
    SCOPED_TRACE(row.name);
    json j = base_scenario();
    j["wind"]["gusts"] = {{"model", row.name}, {"level", "strong"}};
    const pfmc::Scenario sc = parse(j);
    EXPECT_EQ(sc.gusts.model, row.value) << "the config reader maps the name to its value";
    std::vector<double> series;
    const double spread = gust_spread_mps(sc.gusts, &series);
    if (row.value == pfmc::GustModelKind::none) {
      EXPECT_EQ(spread, 0.0);
    } else {
      EXPECT_GT(spread, 0.3) << "a strong gust model draws gusts";
    }
    EXPECT_TRUE(series_seen.insert(series).second) << "each model draws its own series";
    // The record names the model it flew.
    const pfmc::RunInputs in = pfmc::nominal_inputs(sc, 7);
    const json rec = pfmc::run_record(pfmc::simulate(sc, in), 0, "nominal", sc.gusts, in, pfmc::nominal_draws(sc));
    EXPECT_EQ(rec["gusts"]["model"], row.name);
  }
  // A name outside the table is an error naming the key and every accepted name.
  json j = base_scenario();
  j["wind"]["gusts"] = {{"model", "von_karman"}};
  try {
    parse(j);
    ADD_FAILURE() << "an unknown gust model was accepted";
  } catch (const pfmc::ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/wind/gusts/model"), std::string::npos) << what;
    for (const auto& row : pfmc::kGustModels) EXPECT_NE(what.find(row.name), std::string::npos) << what;
  }
}

TEST(Extending, EveryGuidanceModeIsReadAndFliesItsOwnLaw) {
  std::set<double> flights;  // the leader's touchdown, one value per law
  int laws = 0;
  // Every row of `table`, set at `block`/mode, arrives in the scenario (`field`) and flies.
  auto fly_each = [&](const auto& table, const char* block, auto field) {
    for (const auto& row : table) {
      SCOPED_TRACE(row.name);
      json j = base_scenario();
      j[block] = {{"mode", row.name}};
      const pfmc::Scenario sc = parse(j);
      EXPECT_EQ(field(sc), row.value);
      const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, 1));
      ASSERT_FALSE(std::isnan(r.touchdown_m[0].x()));
      flights.insert(r.touchdown_m[0].y() + 1e3 * r.flight_time_s);
      ++laws;
    }
  };
  fly_each(pfmc::kGuidanceModes, "svv", [](const pfmc::Scenario& sc) { return sc.svv.mode; });
  fly_each(pfmc::kEnergyModes, "energy", [](const pfmc::Scenario& sc) { return sc.energy.mode; });
  // The default scenario is one of these runs (svv with loiter_final), so
  // together they are laws runs but laws − 1 distinct flights.
  EXPECT_EQ(static_cast<int>(flights.size()), laws - 1);
}

TEST(Extending, EveryNamedChoiceRoundTripsThroughItsName) {
  auto check = [](const auto& table) {
    std::set<std::string> names;
    for (const auto& row : table) {
      EXPECT_STREQ(pfmc::name_of(table, row.value), row.name);
      EXPECT_TRUE(names.insert(row.name).second) << "two rows named " << row.name;
    }
  };
  check(pfmc::kObstacleModels);
  check(pfmc::kShearModels);
  check(pfmc::kGustModels);
  check(pfmc::kGustFields);
  check(pfmc::kWindEstimates);
  check(pfmc::kGuidanceModes);
  check(pfmc::kEnergyModes);
}
