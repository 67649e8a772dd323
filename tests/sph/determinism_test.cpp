// The same input gives bitwise-identical particle state on one and two threads.

#include <gtest/gtest.h>

#include <cstring>

#include "study/runner.hpp"

namespace caldera {
namespace {

ParamSet box(int threads) {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  p.set("scene.L", 0.12, o);
  p.set("scene.H", 0.06, o);
  p.set("scene.B", 0.04, o);
  p.set("scene.dx", 0.004, o);
  p.set("numerics.threads", std::int64_t{threads}, o);
  p.set("numerics.sort_every", std::int64_t{7}, o);
  p.set("numerics.beta_visc", 0.3, o);
  return p;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  if (a.size() != b.size()) return false;
  return a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(Determinism, OneAndTwoThreadsGiveIdenticalBits) {
  Assembled one = assemble(box(1));
  Assembled two = assemble(box(2));
  // Unstressed soil falling under gravity onto the walls, with the trapdoor moving: every
  // operator, the sorting and the boundary forces are exercised.
  for (Assembled* a : {&one, &two}) {
    a->sim->bodies()[a->scene.trapdoor].vy = -0.05;
    for (int s = 0; s < 400; ++s) a->sim->step();
  }
  sph::Particles& p1 = one.sim->particles();
  sph::Particles& p2 = two.sim->particles();
  double moved = 0.0;
  for (std::size_t i = 0; i < p1.n_soil; ++i) moved = std::max(moved, std::abs(p1.vy[i]));
  EXPECT_GT(moved, 1e-3);
  std::vector<std::vector<double>*> arrays2;
  p2.for_each_array([&](const char*, std::vector<double>& a) { arrays2.push_back(&a); });
  std::size_t k = 0;
  p1.for_each_array(
      [&](const char* name, std::vector<double>& a) { EXPECT_TRUE(same_bits(a, *arrays2[k++])) << name; });
  EXPECT_TRUE(same_bits(p1.id, p2.id));
  EXPECT_TRUE(same_bits(p1.state, p2.state));
  const double f1 = one.sim->bodies()[one.scene.trapdoor].fy;
  const double f2 = two.sim->bodies()[two.scene.trapdoor].fy;
  EXPECT_EQ(std::memcmp(&f1, &f2, sizeof f1), 0);
}

}  // namespace
}  // namespace caldera
