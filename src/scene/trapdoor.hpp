#pragma once
// The trapdoor box (Fig. 2 of Mullet, Segall & Favero Neto 2023).

#include "scene/scene.hpp"

namespace caldera::scene {

struct TrapdoorGeometry {
  double L = 0.6, H = 0.2, B = 0.2, dx = 0.004;
  double h = 0.006;     ///< smoothing length; the walls are at least 2h thick
  double rho = 1800.0;  ///< initial density of soil and dummy particles
  bool free_slip = false;
  bool slot_free_slip = true;  ///< the slot walls' own condition
  double slot_depth = 0.0;  ///< how far the trapdoor will go down: the slot walls' extra depth
};

/// Soil particles on a square lattice of spacing dx at ((i + 1/2) dx, (j + 1/2) dx), mass
/// rho dx^2; dummy particles continue the lattice outside the left, right and bottom walls in
/// max(3, ceil(2h/dx)) layers, the first at dx/2 from the wall (Appendix A), the side walls up
/// to the soil's height. Bodies: 1 left wall, 2 right wall, 3 fixed base (including the corner
/// blocks under the side walls), 4 trapdoor (the base particles with |x - L/2| < B/2), 5 and 6
/// the walls of the slot the trapdoor slides down in: `layers` columns beside each trapdoor
/// edge continuing the base downward by slot_depth, so that soil following the trapdoor meets
/// a wall instead of flowing under the fixed base.
Scene build_trapdoor(const TrapdoorGeometry& g);

}  // namespace caldera::scene
