#pragma once
// The trapdoor box (Fig. 2 of Mullet, Segall & Favero Neto 2023).

#include <cstdint>

#include "scene/scene.hpp"

namespace caldera::scene {

struct TrapdoorGeometry {
  double L = 0.6, H = 0.2, B = 0.2, dx = 0.004;
  double h = 0.006;     ///< smoothing length; the walls are at least 2h thick
  double rho = 1800.0;  ///< initial density of soil and dummy particles
  bool free_slip = false;
  bool slot_free_slip = true;  ///< the slot walls' own condition
  bool separating = false;     ///< every body but a half box's mirror opens in tension (sph::Body)
  double slot_depth = 0.0;  ///< how far the trapdoor will go down: the slot walls' extra depth
  bool half = false;        ///< only x <= L/2, with a mirror wall on the centre line
  double wall_above = 0.0;  ///< how far the side walls rise above the soil
  double jitter = 0.0;      ///< soil particles moved off the lattice by up to this many dx
  std::uint64_t jitter_seed = 1;  ///< which of the fixed patterns
};

/// Soil particles on a square lattice of spacing dx at ((i + 1/2) dx, (j + 1/2) dx), mass
/// rho dx^2; dummy particles continue the lattice outside the left, right and bottom walls in
/// max(3, ceil(2h/dx)) layers, the first at dx/2 from the wall (Appendix A), the side walls up
/// to the soil's height. Bodies: 1 left wall, 2 right wall, 3 fixed base (including the corner
/// blocks under the side walls), 4 trapdoor (the base particles with |x - L/2| < B/2), 5 and 6
/// the walls of the slot the trapdoor slides down in: `layers` columns beside each trapdoor
/// edge continuing the base downward by slot_depth, so that soil following the trapdoor meets
/// a wall instead of flowing under the fixed base.
///
/// With `jitter` a > 0, each soil particle moves off its lattice site by (u, v) a dx, u and v in
/// [-1, 1) drawn from a fixed hash of jitter_seed, of its row and of its column's distance from
/// the centre line, u negated right of the centre line: the same box every time, mirror-symmetric
/// about the centre line (a half box is the full box's left half). It perturbs the start, to
/// measure how much an answer owes to it; a shift under half a spacing keeps the lattice's
/// directions on average.
///
/// With `half`, only the soil left of the centre line x = L/2 is built (L/dx and B/dx must be
/// even). The trapdoor is its left half and the `layers` columns right of the centre line below
/// the base, where the full box's trapdoor continues; body 2 is the mirror, a free-slip wall of
/// `layers` columns right of the centre line from the base up to slot_depth + 2h above the soil.
/// The mirror moves down with the trapdoor (Scene::moves_with_trapdoor): as a free-slip wall
/// it moves along itself, invisible to the soil, and never opens a gap above the trapdoor's
/// corner or overlaps it. Body 6 (the right slot wall) has no particles.
Scene build_trapdoor(const TrapdoorGeometry& g);

}  // namespace caldera::scene
