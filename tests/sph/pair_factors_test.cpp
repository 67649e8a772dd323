// Each pair's kernel factor and viscosity computed once for both rows (numerics.factors =
// "pairs"): the pair index covers every entry of the list once, and a run gives the bits of
// the default, where each row computes its own, whatever the thread count or the time step.

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "sph/neighbours.hpp"
#include "study/runner.hpp"
#include "support/trapdoor_box.hpp"

namespace caldera {
namespace {

/// The determinism tests' plastic box: shear bands, the Verlet list rebuilt and the particles
/// re-sorted within a few hundred steps.
ParamSet box(int threads, const std::string& factors, const std::string& integrator = "paper",
             double repulsion = 0.0, const std::string& wall = "no-slip") {
  ParamSet p = testing::trapdoor_box(threads, /*plastic=*/true, integrator);
  const ParamOrigin o{"test", 0};
  p.set("numerics.factors", factors, o);
  if (repulsion > 0.0) p.set("numerics.wall_repulsion", repulsion, o);
  // Free-slip walls give their dummy particles the soil's tangential velocity (the boundary
  // extrapolation), which enters Pi_ij: pair_terms must come after it.
  if (wall != "no-slip") p.set("scene.wall", wall, o);
  return p;
}

using testing::expect_same_run;

void lower(Assembled& a, int steps) {
  a.sim->bodies()[a.scene.trapdoor].vy = -0.05;
  for (int s = 0; s < steps; ++s) a.sim->step();
}

void expect_pairs_give_the_rows_bits(const std::string& integrator, double repulsion,
                                     const std::string& wall = "no-slip") {
  Assembled rows = assemble(box(1, "rows", integrator, repulsion, wall));
  Assembled pairs = assemble(box(1, "pairs", integrator, repulsion, wall));
  Assembled pairs3 = assemble(box(3, "pairs", integrator, repulsion, wall));
  for (Assembled* a : {&rows, &pairs, &pairs3}) {
    // A bottom-row particle 0.6 dx from the dummy layer below it, inside the repulsion's range.
    if (repulsion > 0.0) a->sim->particles().y[4] -= 0.4 * 0.004;
    lower(*a, 400);
  }
  const sph::Particles& p = rows.sim->particles();
  std::size_t plastic = 0;
  for (std::size_t i = 0; i < p.n_soil; ++i) plastic += p.state[i * p.n_state + 4] > 0.0 ? 1 : 0;
  EXPECT_GT(plastic, p.n_soil / 20) << "too few particles yielded to test the plastic path";
  EXPECT_GT(pairs.sim->neighbour_state().builds, 2) << "the pair index was not rebuilt with the list";
  EXPECT_TRUE(pairs.sim->neighbours().paired);
  EXPECT_FALSE(rows.sim->neighbours().paired);
  expect_same_run(rows, pairs);
  expect_same_run(rows, pairs3);
}

TEST(PairFactors, GiveTheBitsOfEachRowsOwn) { expect_pairs_give_the_rows_bits("paper", 0.0); }

TEST(PairFactors, GiveTheBitsOfEachRowsOwnWithTheWallsRepulsion) {
  expect_pairs_give_the_rows_bits("paper", 20.0);
}

TEST(PairFactors, GiveTheBitsOfEachRowsOwnWithTheSymplecticStep) {
  expect_pairs_give_the_rows_bits("symplectic", 0.0);
}

TEST(PairFactors, GiveTheBitsOfEachRowsOwnWithFreeSlipWalls) {
  expect_pairs_give_the_rows_bits("paper", 0.0, "free-slip");
  expect_pairs_give_the_rows_bits("symplectic", 0.0, "free-slip");
}

TEST(PairFactors, AResumedRunGivesTheBitsOfAStraightOne) {
  // Simulation::restore with the saved list, as a checkpoint's resume does: the pair index is
  // made again for the very list the run had.
  Assembled straight = assemble(box(2, "pairs"));
  Assembled first = assemble(box(2, "pairs"));
  lower(straight, 300);
  lower(first, 150);
  Assembled resumed = assemble(box(1, "pairs"));
  resumed.sim->bodies() = first.sim->bodies();
  resumed.sim->restore(first.sim->particles(), first.sim->steps(), first.sim->time(),
                       first.sim->neighbour_state());
  EXPECT_FALSE(resumed.sim->neighbours().paired);  // until its first step
  lower(resumed, 150);
  expect_same_run(straight, resumed);
}

TEST(PairFactors, CanBeTurnedOnMidRun) {
  // The pair index is made for the list in use when the option is turned on (caldera_bench
  // does this on a saved state), without a rebuild of the list.
  Assembled straight = assemble(box(2, "rows"));
  Assembled switched = assemble(box(2, "rows"));
  lower(straight, 300);
  lower(switched, 150);
  switched.sim->numerics().pair_factors = true;
  lower(switched, 150);
  expect_same_run(straight, switched);
}

TEST(PairFactors, TheIndexHoldsEveryEntryOnce) {
  Assembled a = assemble(box(2, "pairs"));
  lower(a, 50);
  const sph::NeighbourList& nl = a.sim->neighbours();
  const std::size_t ns = a.sim->particles().n_soil;
  ASSERT_TRUE(nl.paired);
  ASSERT_EQ(nl.pair_offset.size(), ns + 1);
  ASSERT_EQ(2 * nl.here.size(), nl.pairs());
  std::vector<int> seen(nl.pairs(), 0);
  // The row each entry belongs to.
  std::vector<std::size_t> row(nl.pairs());
  for (std::size_t r = 0; r + 1 < nl.offset.size(); ++r) {
    for (std::size_t k = nl.offset[r]; k < nl.offset[r + 1]; ++k) row[k] = r;
  }
  for (std::size_t i = 0; i < ns; ++i) {
    for (std::size_t u = nl.pair_offset[i]; u < nl.pair_offset[i + 1]; ++u) {
      const std::uint32_t k = nl.here[u], m = nl.there[u];
      EXPECT_EQ(row[k], i);
      const std::size_t j = nl.index[k];
      EXPECT_GT(j, i);  // the pair is the row of its lower index's
      EXPECT_EQ(row[m], j);
      EXPECT_EQ(nl.index[m], i);
      ++seen[k];
      ++seen[m];
    }
  }
  for (std::size_t k = 0; k < seen.size(); ++k) ASSERT_EQ(seen[k], 1) << "entry " << k;
}

TEST(PairFactors, AListWithAOneSidedPairIsRefused) {
  Assembled a = assemble(box(1, "rows"));
  lower(a, 1);
  sph::NeighbourList nl = a.sim->neighbours();
  // Soil row 0 lists its first neighbour j; make j's row forget 0 by listing another
  // particle in its place (the count of entries stays even).
  const std::uint32_t j = nl.index[nl.offset[0]];
  for (std::size_t m = nl.offset[j]; m < nl.offset[j + 1]; ++m) {
    if (nl.index[m] == 0) nl.index[m] = j == 1 ? 2 : 1;
  }
  EXPECT_THROW(sph::NeighbourSearch::pair_up(a.sim->particles().n_soil, 1, nl), std::logic_error);
}

}  // namespace
}  // namespace caldera
