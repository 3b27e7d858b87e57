// One whole paper-scenario run with strong gusts on one core (issue 2's
// performance target: at most 2 ms per run). Reports ns per parafoil-step too.
#include <benchmark/benchmark.h>
#include <cstdlib>
#include <vector>

#include "bench/column_formation.hpp"
#include "core/lanes.hpp"
#include "core/vehicle.hpp"
#include "core/simulate.hpp"
#include "montecarlo/campaign.hpp"
#include "montecarlo/config.hpp"

namespace {

pfmc::Scenario paper(const char* level) { return pfmc::bench::paper_with_gusts(PFMC_SOURCE_DIR, level); }

void run(benchmark::State& state, const pfmc::Scenario& sc, pfmc::lanes::Isa isa = pfmc::lanes::widest_isa()) {
  std::uint64_t seed = 1;
  std::int64_t parafoil_steps = 0;
  for (auto _ : state) {
    const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, seed++), nullptr, isa);
    parafoil_steps += r.steps * sc.n_parafoils;
    benchmark::DoNotOptimize(r.min_separation_m);
  }
  state.counters["ns_per_parafoil_step"] = benchmark::Counter(
      static_cast<double>(parafoil_steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

/// The kernels of instruction set state.range(0) (0 generic, 1 avx2, 2
/// avx512), or a skip where the processor lacks it.
const pfmc::lanes::Kernels* kernels_arg(benchmark::State& state) {
  const auto* k = pfmc::lanes::kernels_for(static_cast<pfmc::lanes::Isa>(state.range(0)));
  if (!k) state.SkipWithError("instruction set not available");
  else state.SetLabel(pfmc::lanes::isa_name(k->isa));
  return k;
}

void BM_PaperRunStrongGusts(benchmark::State& state) { run(state, paper("strong")); }
void BM_PaperRunNoGusts(benchmark::State& state) { run(state, paper("none")); }

void BM_PaperRunDrydenSevere(benchmark::State& state) {
  pfmc::Scenario sc = paper("strong");
  sc.gusts.model = pfmc::GustModelKind::dryden;
  run(state, sc);
}

/// The strong-gust paper run in a correlated Dryden field (vertical gusts
/// included) with the sensed wind estimate, on each instruction set: issue
/// 13's cost target is at most 1.3 times BM_PaperRunStrongGustsOn's.
void BM_PaperRunCorrelatedFieldOn(benchmark::State& state) {
  pfmc::Scenario sc = paper("strong");
  sc.gusts.model = pfmc::GustModelKind::dryden;
  sc.gusts.field = pfmc::GustField::correlated;
  sc.wind_estimate = pfmc::WindEstimate::sensed;
  if (const auto* k = kernels_arg(state)) run(state, sc, k->isa);
}

/// Strong-gust runs of a 4-column formation of state.range(0) parafoils, 60 m
/// apart (issue 11's formation-size figures: the cost per parafoil-step at
/// 48 should be at most 1.5 times that at 6).
void BM_FormationSize(benchmark::State& state) {
  run(state, pfmc::bench::column_formation(paper("strong"), static_cast<int>(state.range(0)), 4, 60.0));
}

/// The strong-gust paper run on each instruction set.
void BM_PaperRunStrongGustsOn(benchmark::State& state) {
  if (const auto* k = kernels_arg(state)) run(state, paper("strong"), k->isa);
}

void BM_ActuateKernel(benchmark::State& state) {
  const auto* k = kernels_arg(state);
  if (!k) return;
  constexpr int n = pfmc::lanes::kWidth;
  // Ten constant, seven input and nine state columns of eight parafoils, six airborne.
  double c[10][n], in[7][n], st[9][n];
  std::int64_t active[n];
  const double consts[10] = {1.0, 1.0, -1.0 / 1.5, -1.0 / 3.0, 10.0, 16.0, 7.5, 0.35, 0.1, 1.0};
  for (int l = 0; l < n; ++l) {
    for (int j = 0; j < 10; ++j) c[j][l] = consts[j];
    active[l] = l < 6 ? -1 : 0;
    const double v[7] = {10.0 + l, 3.0 - l, 0.3, -0.2 * l, 2.0, 0.0, -0.3};
    for (int j = 0; j < 7; ++j) in[j][l] = v[j];
    const double s0[9] = {0.5 * l - 1.5, -0.3, 13.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int j = 0; j < 9; ++j) st[j][l] = s0[j];
  }
  pfmc::lanes::ActuateIo io;
  io.n_parafoils = n;
  io.active = active;
  io.horizon_s = c[0];
  io.inv_response_time_s = c[1];
  io.tan_gamma_steep = c[2];
  io.tan_gamma_shallow = c[3];
  io.min_airspeed_mps = c[4];
  io.max_airspeed_mps = c[5];
  io.max_turn_accel_mps2 = c[6];
  io.max_turn_rate_rad_s = c[7];
  io.max_gamma_rate_rad_s = c[8];
  io.max_airspeed_rate_mps2 = c[9];
  io.v_x_mps = in[0];
  io.v_y_mps = in[1];
  io.u_x_mps2 = in[2];
  io.u_y_mps2 = in[3];
  io.wind_est_x_mps = in[4];
  io.wind_est_y_mps = in[5];
  io.tan_gamma_cmd = in[6];
  io.heading_rad = st[0];
  io.gamma_rad = st[1];
  io.airspeed_mps = st[2];
  io.turn_rate_rad_s = st[3];
  io.va_x_mps = st[4];
  io.va_y_mps = st[5];
  io.va_z_mps = st[6];
  io.va_h_mps = st[7];
  io.max_turn_accel_seen_mps2 = st[8];
  for (auto _ : state) {
    k->actuate(io, 0.1);
    benchmark::DoNotOptimize(st[4][0]);
  }
}

void BM_PairsKernel(benchmark::State& state) {
  const auto* k = kernels_arg(state);
  if (!k) return;
  // A 6-parafoil formation 40–60 m apart, all within the cut-off.
  const int n = 6;
  std::int64_t active[pfmc::lanes::kWidth];
  double p[3][n], v[3][n], out[3][n];
  std::vector<std::int32_t> first, second;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      first.push_back(i);
      second.push_back(j);
    }
  const int np = static_cast<int>(first.size());
  std::vector<double> scratch(9 * static_cast<std::size_t>(pfmc::lanes::padded(np)));
  std::vector<std::int64_t> masks(2 * static_cast<std::size_t>(pfmc::lanes::padded(np)));
  for (int l = 0; l < n; ++l) {
    active[l] = -1;
    p[0][l] = 45.0 * l;
    p[1][l] = 20.0 * (l % 3);
    p[2][l] = 1000.0 - 3.0 * l;
    v[0][l] = 12.0 + 0.1 * l;
    v[1][l] = 1.0;
    v[2][l] = -5.0;
  }
  pfmc::lanes::PairIo io;
  io.n_parafoils = n;
  io.active = active;
  io.p_x_m = p[0];
  io.p_y_m = p[1];
  io.p_z_m = p[2];
  io.v_x_mps = v[0];
  io.v_y_mps = v[1];
  io.v_z_mps = v[2];
  io.n_pairs = np;
  io.first = first.data();
  io.second = second.data();
  io.rep_x_m = out[0];
  io.rep_y_m = out[1];
  io.nearest_sq_m2 = out[2];
  io.scratch = scratch.data();
  io.mask_scratch = masks.data();
  const pfmc::lanes::PairParams prm{150.0 * 150.0, 4.0, 16.0};
  for (auto _ : state) {
    k->pairs(io, prm);
    benchmark::DoNotOptimize(out[0][0]);
  }
}

/// Dispersed runs of a campaign's first case (mild gusts), round-robin over
/// its first 32 runs: the paper campaign (arg 0) against the terrain family
/// campaign (arg 1), whose terrain is in the way (docs/performance.md).
void BM_CampaignRuns(benchmark::State& state) {
  static const char* const kFiles[] = {"configs/campaign_paper.json", "configs/campaign_terrain_family.json"};
  const pfmc::Campaign c =
      pfmc::load_campaign(std::string(PFMC_SOURCE_DIR) + "/" + kFiles[static_cast<int>(state.range(0))]);
  std::uint64_t run = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(pfmc::simulate_record(c, run, 0));
    run = (run + 1) % 32;
  }
  state.SetLabel(kFiles[static_cast<int>(state.range(0))]);
}

}  // namespace

BENCHMARK(BM_CampaignRuns)->DenseRange(0, 1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ActuateKernel)->DenseRange(0, 2);
BENCHMARK(BM_PairsKernel)->DenseRange(0, 2);
BENCHMARK(BM_PaperRunStrongGusts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRunNoGusts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRunDrydenSevere)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FormationSize)->Arg(6)->Arg(12)->Arg(24)->Arg(48)->Arg(100)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRunStrongGustsOn)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRunCorrelatedFieldOn)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
