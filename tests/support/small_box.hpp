#pragma once
// Test helper: the small trapdoor box that the lowering, Verlet, results and resume tests lower
// by a few millimetres: 0.1 m x 0.05 m with a 0.04 m trapdoor, dx = 5 mm (200 soil particles), a
// Drucker-Prager sand of E = 1 MPa and otherwise default parameters, lowered at 2 cm/s. Each
// test sets its own stages.lowering.delta_max and whatever else it needs.

#include <string>

#include "core/params.hpp"

namespace caldera::testing {

inline void set_small_box(ParamSet& p) {
  const ParamOrigin o{"test", 0};
  p.set("scene.L", 0.1, o);
  p.set("scene.H", 0.05, o);
  p.set("scene.B", 0.04, o);
  p.set("scene.dx", 0.005, o);
  p.set("material.model", std::string("drucker-prager"), o);
  p.set("material.E", 1e6, o);
  p.set("stages.lowering.speed", 0.02, o);
}

}  // namespace caldera::testing
