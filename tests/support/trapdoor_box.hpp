#pragma once
// Test helper: the small trapdoor box of the determinism tests (0.12 m x 0.06 m, dx = 4 mm),
// re-sorted every 7 steps, with the quadratic viscosity on, so that a few hundred steps of
// lowering exercise every operator, the sorting and the boundary forces; `plastic` makes its
// soil soft, cohesionless and softening, so that shear bands form within the run.

#include <cstdint>
#include <string>

#include "core/params.hpp"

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

}  // namespace caldera::testing
