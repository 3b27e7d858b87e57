// One whole paper-scenario run with strong gusts on one core (issue 2's
// performance target: at most 2 ms per run). Reports ns per parafoil-step too.
#include <benchmark/benchmark.h>
#include <cstdlib>

#include "core/lanes.hpp"
#include "core/vehicle.hpp"
#include "core/simulate.hpp"
#include "montecarlo/config.hpp"

namespace {

pfmc::Scenario paper(const char* level) {
  pfmc::Scenario sc = pfmc::load_scenario(std::string(PFMC_SOURCE_DIR) + "/configs/paper.json");
  sc.gusts.model = pfmc::GustModelKind::paper;
  pfmc::apply_gust_level(sc.gusts, level);
  return sc;
}

void run(benchmark::State& state, const pfmc::Scenario& sc) {
  std::uint64_t seed = 1;
  std::int64_t parafoil_steps = 0;
  for (auto _ : state) {
    const pfmc::RunResult r = pfmc::simulate(sc, pfmc::nominal_inputs(sc, seed++));
    parafoil_steps += r.steps * sc.n_parafoils;
    benchmark::DoNotOptimize(r.min_separation_m);
  }
  state.counters["ns_per_parafoil_step"] = benchmark::Counter(
      static_cast<double>(parafoil_steps), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["runs_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_PaperRunStrongGusts(benchmark::State& state) { run(state, paper("strong")); }
void BM_PaperRunNoGusts(benchmark::State& state) { run(state, paper("none")); }

void BM_PaperRunDrydenSevere(benchmark::State& state) {
  pfmc::Scenario sc = paper("strong");
  sc.gusts.model = pfmc::GustModelKind::dryden;
  run(state, sc);
}

// The lane kernels alone, one block of eight parafoils, per instruction set
// (argument: 0 generic, 1 avx2, 2 avx512; skipped where the processor lacks it).
const pfmc::lanes::Kernels* kernels_arg(benchmark::State& state) {
  const auto* k = pfmc::lanes::kernels_for(static_cast<pfmc::lanes::Isa>(state.range(0)));
  if (!k) state.SkipWithError("instruction set not available");
  else state.SetLabel(pfmc::lanes::isa_name(k->isa));
  return k;
}

void BM_ActuateKernel(benchmark::State& state) {
  const auto* k = kernels_arg(state);
  if (!k) return;
  pfmc::lanes::ActuateBlock b{};
  pfmc::VehicleParams vp;
  vp.response_time_s = 1.0;
  vp.min_airspeed_mps = 10.0;
  vp.max_airspeed_mps = 16.0;
  vp.max_turn_rate_rad_s = 0.35;
  vp.max_gamma_rate_rad_s = 0.1;
  vp.max_airspeed_rate_mps2 = 1.0;
  const pfmc::VehicleLimits lim(vp);
  for (int l = 0; l < pfmc::lanes::kWidth; ++l) {
    pfmc::lanes::set_vehicle(b, l, lim);
    b.active[l] = l < 6 ? -1 : 0;
    b.v_x_mps[l] = 10.0 + l;
    b.v_y_mps[l] = 3.0 - l;
    b.u_x_mps2[l] = 0.3;
    b.u_y_mps2[l] = -0.2 * l;
    b.wind_est_x_mps[l] = 2.0;
    b.tan_gamma_cmd[l] = -0.3;
    b.heading_rad[l] = 0.5 * l - 1.5;
    b.gamma_rad[l] = -0.3;
    b.airspeed_mps[l] = 13.0;
  }
  const pfmc::lanes::ActuateBlock start = b;
  for (auto _ : state) {
    b = start;
    k->actuate(b, 0.1);
    benchmark::DoNotOptimize(b.va_x_mps[0]);
  }
}

void BM_PairsKernel(benchmark::State& state) {
  const auto* k = kernels_arg(state);
  if (!k) return;
  // A 6-parafoil formation 40–60 m apart, all within the cut-off.
  const int n = 6;
  std::int64_t active[n];
  double p[3][n], v[3][n], out[3][n];
  std::vector<double> scratch(9 * static_cast<std::size_t>(pfmc::lanes::pair_lanes(n)));
  std::vector<std::int64_t> masks(2 * static_cast<std::size_t>(pfmc::lanes::pair_lanes(n)));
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
  io.rep_x_m = out[0];
  io.rep_y_m = out[1];
  io.nearest_sq_m2 = out[2];
  io.scratch = scratch.data();
  io.mask_scratch = masks.data();
  const double cut = std::getenv("CUT") ? std::atof(std::getenv("CUT")) : 150.0;
  const pfmc::lanes::PairParams prm{cut * cut, 4.0, 16.0};
  for (auto _ : state) {
    k->pairs(io, prm);
    benchmark::DoNotOptimize(out[0][0]);
  }
}

}  // namespace

BENCHMARK(BM_ActuateKernel)->DenseRange(0, 2);
BENCHMARK(BM_PairsKernel)->DenseRange(0, 2);
BENCHMARK(BM_PaperRunStrongGusts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRunNoGusts)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperRunDrydenSevere)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
