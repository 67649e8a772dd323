// The same input gives bitwise-identical particle state on one, two and three threads, with
// either time step (numerics.integrator).

#include <gtest/gtest.h>

#include <string>

#include "study/runner.hpp"
#include "support/trapdoor_box.hpp"

namespace caldera {
namespace {

ParamSet box(int threads, bool plastic = false, const std::string& integrator = "paper") {
  return testing::trapdoor_box(threads, plastic, integrator);
}

using testing::same_bits;

TEST(Determinism, OneAndTwoThreadsGiveIdenticalBits) {
  Assembled one = assemble(box(1));
  Assembled two = assemble(box(2));
  // Unstressed soil falling under gravity onto the walls, with the trapdoor moving: every
  // operator, the sorting and the boundary forces are exercised.
  for (Assembled* a : {&one, &two}) {
    a->sim->bodies()[a->scene.trapdoor].vy = -0.05;
    for (int s = 0; s < 400; ++s) a->sim->step();
  }
  const sph::Particles& p1 = one.sim->particles();
  double moved = 0.0;
  for (std::size_t i = 0; i < p1.n_soil; ++i) moved = std::max(moved, std::abs(p1.vy[i]));
  EXPECT_GT(moved, 1e-3);
  testing::expect_same_run(one, two);
}

void expect_plastic_soil_identical_on_one_and_three_threads(const std::string& integrator) {
  // Three threads on a two-core machine: blocks of unequal size whose boundaries move with the
  // time each thread took, and plastic returns taken in chunks after the elastic trials.
  Assembled one = assemble(box(1, true, integrator));
  Assembled three = assemble(box(3, true, integrator));
  for (Assembled* a : {&one, &three}) {
    a->sim->bodies()[a->scene.trapdoor].vy = -0.05;
    for (int s = 0; s < 400; ++s) a->sim->step();
  }
  const sph::Particles& p1 = one.sim->particles();
  const sph::Particles& p3 = three.sim->particles();
  const std::size_t acc = 4;  // eps_acc, the fifth state variable of Drucker-Prager
  ASSERT_EQ(p1.state_names[acc], "ep_acc");
  std::size_t plastic = 0;
  for (std::size_t i = 0; i < p1.n_soil; ++i) plastic += p1.state[i * p1.n_state + acc] > 0.0 ? 1 : 0;
  EXPECT_GT(plastic, p1.n_soil / 20) << "too few particles yielded to test the plastic path";
  EXPECT_TRUE(same_bits(p1.x, p3.x));
  EXPECT_TRUE(same_bits(p1.y, p3.y));
  EXPECT_TRUE(same_bits(p1.vx, p3.vx));
  EXPECT_TRUE(same_bits(p1.sxx, p3.sxx));
  EXPECT_TRUE(same_bits(p1.sxy, p3.sxy));
  EXPECT_TRUE(same_bits(p1.state, p3.state));
}

TEST(Determinism, PlasticSoilGivesIdenticalBitsOnOneAndThreeThreads) {
  expect_plastic_soil_identical_on_one_and_three_threads("paper");
}

TEST(Determinism, PlasticSoilGivesIdenticalBitsOnOneAndThreeThreadsWithTheSymplecticStep) {
  expect_plastic_soil_identical_on_one_and_three_threads("symplectic");
}

}  // namespace
}  // namespace caldera
