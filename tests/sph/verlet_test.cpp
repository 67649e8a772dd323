// The Verlet neighbour list: listed to 2h + skin, rebuilt only once a particle has moved skin/2.
// It must hold every pair within the support at every step, and change results by round-off
// only.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "study/runner.hpp"
#include "support/small_box.hpp"

namespace caldera {
namespace {

ParamSet tiny_trapdoor(double skin) {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  testing::set_small_box(p);
  p.set("stages.lowering.delta_max", 0.001, o);
  p.set("numerics.skin", skin, o);
  p.set("numerics.threads", std::int64_t{1}, o);
  return p;
}

/// The pairs (i, j) by particle id whose factor is not zero.
std::set<std::pair<std::uint32_t, std::uint32_t>> live_pairs(const sph::Particles& p, const sph::NeighbourList& nl) {
  std::set<std::pair<std::uint32_t, std::uint32_t>> out;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t k = nl.offset[i]; k < nl.offset[i + 1]; ++k) {
      if (nl.factor[k] != 0.0) out.insert({p.id[i], p.id[nl.index[k]]});
    }
  }
  return out;
}

TEST(VerletList, HoldsEveryPairWithinTheSupportAsParticlesMove) {
  Assembled a = assemble(tiny_trapdoor(0.3));
  sph::Simulation& sim = *a.sim;
  // Move the trapdoor fast so that the list goes stale many times over.
  sim.bodies()[a.scene.trapdoor].vy = -0.2;
  long checked = 0;
  for (int step = 0; step < 400; ++step) {
    // A step's factors belong to the positions it started from (the step then moves them).
    const sph::Particles before = sim.particles();
    sim.step();
    if (step % 25 != 0) continue;
    sph::NeighbourSearch fresh;
    sph::NeighbourList exact;
    fresh.build(before, sim.kernel(), 1, exact);
    EXPECT_EQ(live_pairs(sim.particles(), sim.neighbours()), live_pairs(before, exact)) << "step " << step;
    ++checked;
  }
  EXPECT_EQ(checked, 16);
  EXPECT_GT(sim.neighbour_state().builds, 2) << "the list never went stale: the test moved nothing";
  EXPECT_LT(sim.neighbour_state().builds, 400) << "the list was rebuilt every step";
}

TEST(VerletList, ChangesResultsByRoundOffOnly) {
  const auto run = [](double skin) {
    Study s;
    s.name = "verlet";
    s.path = "(test)";
    s.params = tiny_trapdoor(skin);
    return run_study(s, RunOptions{});
  };
  const RunResult every_step = run(0.0), verlet = run(0.3);
  for (const char* name : {"F0", "Fy_min_ratio", "Fy_final_ratio", "theta_left", "theta_right"}) {
    const double a = every_step.metrics.at(name), b = verlet.metrics.at(name);
    EXPECT_NEAR(a, b, 1e-9 * std::max(1.0, std::abs(a))) << name;
  }
  EXPECT_EQ(every_step.metrics.at("geostatic.steps"), verlet.metrics.at("geostatic.steps"));
}

}  // namespace
}  // namespace caldera
