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
  /// Only the half x <= L/2 is modelled, with a free-slip mirror wall on the centre line. L, B
  /// and the trapdoor still describe the whole box; loads and energies are reported for it.
  bool half = false;
  /// Bodies that move with the trapdoor (a half box's mirror wall).
  std::vector<sph::BodyId> moves_with_trapdoor;

  double trapdoor_left() const { return 0.5 * (L - B); }
  double trapdoor_right() const { return 0.5 * (L + B); }
  double centre() const { return 0.5 * L; }
  /// The right edge of the modelled soil: the right wall, or the mirror wall.
  double x_max() const { return half ? centre() : L; }
  /// What an extensive quantity of the modelled soil (a force, an energy) is multiplied by to
  /// give the whole box's.
  double mirror_factor() const { return half ? 2.0 : 1.0; }
  /// Distance from (x, y) to the nearest wall (left, right or base).
  double wall_distance(double x, double y) const { return std::min({x, L - x, y}); }
};

/// Builds the scene a study's parameters describe (`scene.type` picks the builder).
Scene build_scene(const ParamSet& params);

}  // namespace caldera::scene
