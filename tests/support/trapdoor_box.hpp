#pragma once
// Test helper: the small trapdoor box of the determinism tests (0.12 m x 0.06 m, dx = 4 mm),
// re-sorted every 7 steps, with the quadratic viscosity on, so that a few hundred steps of
// lowering exercise every operator, the sorting and the boundary forces; `plastic` makes its
// soil soft, cohesionless and softening, so that shear bands form within the run. And the
// comparison of two such runs bit for bit.

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/params.hpp"
#include "study/runner.hpp"

namespace caldera::testing {

inline ParamSet trapdoor_box(int threads, bool plastic = false, const std::string& integrator = "paper") {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  if (plastic) {
    p.set("material.model", std::string("drucker-prager"), o);
    p.set("material.E", 2e5, o);
    p.set("material.phi0", 35.0, o);
    p.set("material.phir", 25.0, o);
    p.set("material.psi0", 10.0, o);
    p.set("material.softening", true, o);
    p.set("material.eta_c", 0.02, o);
  }
  p.set("scene.L", 0.12, o);
  p.set("scene.H", 0.06, o);
  p.set("scene.B", 0.04, o);
  p.set("scene.dx", 0.004, o);
  p.set("numerics.threads", std::int64_t{threads}, o);
  p.set("numerics.sort_every", std::int64_t{7}, o);
  p.set("numerics.beta_visc", 0.3, o);
  if (integrator != "paper") p.set("numerics.integrator", integrator, o);
  return p;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// Every particle array, the ids, the state variables and the trapdoor's force of two runs agree
/// bit for bit.
inline void expect_same_run(Assembled& x, Assembled& y) {
  sph::Particles& p = x.sim->particles();
  sph::Particles& q = y.sim->particles();
  std::vector<std::vector<double>*> arrays;
  q.for_each_array([&](const char*, std::vector<double>& a) { arrays.push_back(&a); });
  std::size_t k = 0;
  p.for_each_array(
      [&](const char* name, std::vector<double>& a) { EXPECT_TRUE(same_bits(a, *arrays[k++])) << name; });
  EXPECT_TRUE(same_bits(p.id, q.id));
  EXPECT_TRUE(same_bits(p.state, q.state));
  const double fx = x.sim->bodies()[x.scene.trapdoor].fy, fy = y.sim->bodies()[y.scene.trapdoor].fy;
  EXPECT_EQ(std::memcmp(&fx, &fy, sizeof fx), 0);
}

}  // namespace caldera::testing
