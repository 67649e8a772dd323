// Benchmarks (not tests): the cost of one SPH step of the elastic trapdoor box, reported as
// ns per particle-step (all particles, soil and dummy). Run with --benchmark_repetitions=5 and
// read the medians.

#include <benchmark/benchmark.h>

#include <chrono>

#include "core/params.hpp"
#include "stage/geostatic.hpp"
#include "study/runner.hpp"

namespace {

caldera::ParamSet elastic_box(double L, double H, double dx, int threads) {
  caldera::ParamSet p;
  const caldera::ParamOrigin o{"bench", 0};
  p.set("scene.L", L, o);
  p.set("scene.H", H, o);
  p.set("scene.B", 0.2, o);
  p.set("scene.dx", dx, o);
  p.set("numerics.threads", std::int64_t{threads}, o);
  return p;
}

void BM_ElasticBoxStep(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  // 200 x 50 soil particles at the paper's spacing (dx = 4 mm, h = 1.5 dx), plus the walls.
  const caldera::ParamSet params = elastic_box(0.8, 0.2, 0.004, threads);
  caldera::Assembled a = caldera::assemble(params);
  caldera::stage::set_lithostatic_stress(a.sim->particles(), 1800.0, 9.81, 0.2, 0.3 / 0.7);
  for (int k = 0; k < 20; ++k) a.sim->step();
  double seconds = 0.0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    a.sim->step();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const double n = static_cast<double>(a.sim->particles().size());
  state.counters["particles"] = n;
  state.counters["neighbours_per_particle"] = static_cast<double>(a.sim->neighbours().pairs()) / n;
  state.counters["ns_per_particle_step"] = seconds * 1e9 / (n * static_cast<double>(state.iterations()));
}
BENCHMARK(BM_ElasticBoxStep)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
