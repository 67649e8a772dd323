// Benchmarks (not tests): the cost of one SPH step, reported as ns per particle-step (all
// particles, soil and dummy), steps per second, neighbours per particle and the process's peak
// resident memory per particle. Scenes:
//   ElasticBoxStep           the elastic box at the paper's spacing (200 x 50 soil particles,
//                            dx = 4 mm, h = 1.5 dx), lithostatic stress;
//   CriticalStateLowering    the paper's critical-state trapdoor box
//                            (workflows/paper_critical_state_box.toml: dx = 4 mm, h = 1.5 dx),
//                            after its geostatic stage and 3 mm of lowering, so that the shear
//                            bands are plastic, timed while the trapdoor goes on down;
//   MillionParticles         memory: a 2000 x 500 elastic box (1,000,000 soil particles).
// Run with --benchmark_repetitions=5 --benchmark_report_aggregates_only=true and read the
// medians; each benchmark takes 1 and 2 threads as its first argument, and each a choice of
// where the pairs' kernel factors are computed (numerics.factors) as its last.
//
// Making the lowered critical-state box takes about a minute. With CALDERA_BENCH_CACHE set to
// a directory, the state is saved there as a checkpoint after it is first made and read back on
// later invocations (the same positions, stresses and neighbour list): handy while tuning, but
// the cache belongs to one build and one scene file; delete it when either changes.

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>

#include "core/params.hpp"
#include "io/checkpoint.hpp"
#include "stage/geostatic.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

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

/// The process's peak resident set (VmHWM), bytes.
double peak_rss_bytes() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (f == nullptr) return 0.0;
  char line[256];
  double kb = 0.0;
  while (std::fgets(line, sizeof line, f) != nullptr) {
    if (std::strncmp(line, "VmHWM:", 6) == 0) kb = std::atof(line + 6);
  }
  std::fclose(f);
  return kb * 1024.0;
}

/// Times `state`'s iterations of one step each and sets the counters.
void time_steps(benchmark::State& state, caldera::sph::Simulation& sim) {
  double seconds = 0.0;
  const long builds_before = sim.neighbour_state().builds;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    sim.step();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const double n = static_cast<double>(sim.particles().size());
  const double steps = static_cast<double>(state.iterations());
  state.counters["particles"] = n;
  state.counters["neighbours_per_particle"] = static_cast<double>(sim.neighbours().pairs()) / n;
  state.counters["ns_per_particle_step"] = seconds * 1e9 / (n * steps);
  state.counters["steps_per_second"] = steps / seconds;
  state.counters["steps_per_list_build"] =
      steps / std::max(1.0, static_cast<double>(sim.neighbour_state().builds - builds_before));
  state.counters["peak_bytes_per_particle"] = peak_rss_bytes() / n;
}

/// An elastic box L x H at spacing dx in its lithostatic state, on state.range(0) threads with
/// the kernel factors per pair when state.range(1) is 1: `warmup` steps, then the timed ones.
void time_elastic_box(benchmark::State& state, double L, double H, double dx, int warmup) {
  const int threads = static_cast<int>(state.range(0));
  caldera::Assembled a = caldera::assemble(elastic_box(L, H, dx, threads));
  a.sim->numerics().pair_factors = state.range(1) != 0;
  caldera::stage::set_lithostatic_stress(a.sim->particles(), 1800.0, 9.81, H, 0.3 / 0.7);
  for (int k = 0; k < warmup; ++k) a.sim->step();
  time_steps(state, *a.sim);
}

/// Arguments: threads, and 1 to compute each pair's kernel factor once for both particles
/// (numerics.factors = "pairs") or 0 to compute it in each particle's row (the default).
void BM_ElasticBoxStep(benchmark::State& state) { time_elastic_box(state, 0.8, 0.2, 0.004, 20); }
BENCHMARK(BM_ElasticBoxStep)
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

/// The critical-state box after its geostatic stage and 3 mm of lowering, made once per thread
/// count (it takes a minute) and reused by the repetitions.
struct Lowered {
  caldera::Study study;
  caldera::Assembled a;
  std::size_t trapdoor = 0;
};
Lowered& lowered(int threads, bool verlet) {
  static std::unique_ptr<Lowered> made[3][2];
  std::unique_ptr<Lowered>& slot = made[threads][verlet ? 1 : 0];
  if (slot) return *slot;
  slot = std::make_unique<Lowered>();
  slot->study = caldera::load_study(
      std::string(CALDERA_WORKFLOWS) + "/paper_critical_state_box.toml",
      {"numerics.threads=" + std::to_string(threads), "stages.lowering.delta_max=0.003", "stages.lowering.ramp=0.0005",
       verlet ? "numerics.skin=0.1" : "numerics.skin=0"});
  slot->a = caldera::assemble(slot->study.params);
  caldera::sph::Simulation& sim = *slot->a.sim;
  const char* cache_dir = std::getenv("CALDERA_BENCH_CACHE");
  const std::string cache = cache_dir == nullptr ? std::string()
                                                 : std::string(cache_dir) + "/lowered_" + std::to_string(threads) +
                                                       (verlet ? "_verlet" : "_every_step") + ".h5";
  std::optional<caldera::io::Checkpoint> cached;
  if (!cache.empty() && std::filesystem::exists(cache)) {
    cached = caldera::io::read_checkpoint(cache);
    // A cache from a build that assembles the scene differently is remade, not trusted.
    if (cached->particles.size() != sim.particles().size() || cached->bodies.size() != sim.bodies().size()) {
      std::fprintf(stderr, "%s: made for another assembly of the scene; making it again\n", cache.c_str());
      cached.reset();
    }
  }
  if (cached) {
    caldera::io::Checkpoint& c = *cached;
    for (std::size_t b = 0; b < sim.bodies().size(); ++b) {
      sim.bodies()[b].vx = c.bodies[b].vx;
      sim.bodies()[b].vy = c.bodies[b].vy;
    }
    sim.numerics().damping = c.damping;
    caldera::sph::NeighbourState ns;
    ns.built = c.neighbours_built;
    ns.last_sort = c.last_sort;
    ns.builds = c.list_builds;
    ns.ref_x = std::move(c.ref_x);
    ns.ref_y = std::move(c.ref_y);
    sim.restore(std::move(c.particles), c.step, c.time, std::move(ns));
  } else {
    // Run the geostatic and lowering stages through the runner's own assembly, then keep going.
    caldera::stage::Metrics metrics;
    caldera::stage::RunContext ctx{slot->study.params, slot->a.scene, sim, metrics, nullptr, nullptr, {}};
    for (const auto& s : caldera::make_stages(slot->study.params)) {
      if (s->name() == "analysis") break;
      s->run(ctx);
    }
    if (!cache.empty()) {
      caldera::io::Checkpoint c;
      c.run_id = "bench";
      c.step = sim.steps();
      c.time = sim.time();
      c.damping = sim.numerics().damping;
      c.particles = sim.particles();
      for (const caldera::sph::Body& b : sim.bodies()) c.bodies.push_back({b.name, b.vx, b.vy, b.fx, b.fy});
      const caldera::sph::NeighbourState& ns = sim.neighbour_state();
      c.neighbours_built = ns.built;
      c.last_sort = ns.last_sort;
      c.list_builds = ns.builds;
      c.ref_x = ns.ref_x;
      c.ref_y = ns.ref_y;
      std::filesystem::create_directories(cache_dir);
      caldera::io::write_checkpoint(cache, c);
    }
  }
  slot->trapdoor = slot->a.scene.trapdoor;
  return *slot;
}

/// Arguments: threads; 1 for the Verlet list (skin 0.1 h, the default) or 0 for a list
/// rebuilt every step (skin 0); and 0 for the kernel factors computed in each row (the
/// default) or 1 for once per pair (numerics.factors = "pairs"), side by side.
void BM_CriticalStateLowering(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  Lowered& l = lowered(threads, state.range(1) != 0);
  caldera::sph::Simulation& sim = *l.a.sim;
  sim.bodies()[l.trapdoor].vy = -l.study.params.real("stages.lowering.speed");
  sim.numerics().pair_factors = state.range(2) != 0;
  time_steps(state, sim);
  sim.numerics().pair_factors = false;
  sim.bodies()[l.trapdoor].vy = 0.0;
}
BENCHMARK(BM_CriticalStateLowering)
    ->Args({1, 1, 0})
    ->Args({1, 1, 1})
    ->Args({1, 0, 0})
    ->Args({1, 0, 1})
    ->Args({2, 1, 0})
    ->Args({2, 1, 1})
    ->Args({2, 0, 0})
    ->Args({2, 0, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(400);

/// The same lowered box advanced by the symplectic step (numerics.integrator = "symplectic"),
/// at the same time step: its cost per step beside the paper's step above. It takes larger
/// steps where stable, which this per-step figure leaves out (README, "The time integration").
/// Arguments: threads, and the kernel factors per row (0) or per pair (1).
void BM_CriticalStateLoweringSymplectic(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  Lowered& l = lowered(threads, true);
  caldera::sph::Simulation& sim = *l.a.sim;
  sim.bodies()[l.trapdoor].vy = -l.study.params.real("stages.lowering.speed");
  sim.numerics().integrator = caldera::sph::Integrator::kSymplectic;
  sim.numerics().pair_factors = state.range(1) != 0;
  time_steps(state, sim);
  sim.numerics().pair_factors = false;
  sim.numerics().integrator = caldera::sph::Integrator::kPaper;
  sim.bodies()[l.trapdoor].vy = 0.0;
}
BENCHMARK(BM_CriticalStateLoweringSymplectic)
    ->Args({1, 0})
    ->Args({1, 1})
    ->Args({2, 0})
    ->Args({2, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(400);

/// Arguments: threads, and the kernel factors per row (0) or per pair (1), as above; one per
/// invocation, since the peak is the process's.
void BM_MillionParticles(benchmark::State& state) { time_elastic_box(state, 4.0, 1.0, 0.002, 1); }
BENCHMARK(BM_MillionParticles)
    ->Args({2, 0})
    ->Args({2, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

}  // namespace

BENCHMARK_MAIN();
