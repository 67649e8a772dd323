#pragma once
// A scene: the particles and rigid bodies of a run, plus the geometry the stages measure
// against. Every scene here is a 2-D plane-strain box of soil of width L and height H with a
// trapdoor of width B centred in its base; x runs from the left wall (x = 0) to the right
// wall (x = L), y from the base (y = 0) up to the free surface (y = H).

#include <algorithm>
#include <string>
#include <vector>

#include "core/params.hpp"
#include "sph/particles.hpp"
#include "sph/simulation.hpp"

namespace caldera::scene {

struct Scene {
  std::string type;
  double L = 0.0, H = 0.0, B = 0.0, dx = 0.0, h = 0.0;
  sph::Particles particles;
  std::vector<sph::Body> bodies;  ///< bodies[0] stands for the soil itself
  sph::BodyId trapdoor = 0;       ///< the body that the lowering stage moves
  int boundary_layers = 0;

  double trapdoor_left() const { return 0.5 * (L - B); }
  double trapdoor_right() const { return 0.5 * (L + B); }
  /// Distance from (x, y) to the nearest wall (left, right or base).
  double wall_distance(double x, double y) const { return std::min({x, L - x, y}); }
};

/// Builds the scene a study's parameters describe (`scene.type` picks the builder).
Scene build_scene(const ParamSet& params);

}  // namespace caldera::scene
