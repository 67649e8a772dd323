#include "scene/scene.hpp"

#include <functional>
#include <map>
#include <stdexcept>

#include "scene/trapdoor.hpp"

namespace caldera::scene {
namespace {

Scene trapdoor_from_params(const ParamSet& params) {
  TrapdoorGeometry g;
  g.L = params.real("scene.L");
  g.H = params.real("scene.H");
  g.B = params.real("scene.B");
  g.dx = params.real("scene.dx");
  g.h = params.real("numerics.h_over_dx") * g.dx;
  g.rho = params.real("material.rho");
  g.free_slip = params.text("scene.wall") == "free-slip";
  g.slot_free_slip = params.text("scene.slot_wall") == "free-slip";
  g.separating = params.text("scene.contact") == "separating";
  if (params.boolean("stages.lowering.enabled")) g.slot_depth = params.real("stages.lowering.delta_max");
  g.half = params.text("scene.symmetry") == "half";
  g.wall_above = params.real("scene.wall_above");
  g.jitter = params.real("scene.jitter");
  g.jitter_seed = static_cast<std::uint64_t>(params.integer("scene.jitter_seed"));
  return build_trapdoor(g);
}

// One line per scene builder; `scene.type` names one of them.
const std::map<std::string, std::function<Scene(const ParamSet&)>>& builders() {
  static const std::map<std::string, std::function<Scene(const ParamSet&)>> table = {
      {"trapdoor", trapdoor_from_params},
  };
  return table;
}

}  // namespace

Scene build_scene(const ParamSet& params) {
  const std::string& type = params.text("scene.type");
  const auto it = builders().find(type);
  if (it == builders().end()) throw std::logic_error("build_scene: no builder for '" + type + "'");
  return it->second(params);
}

}  // namespace caldera::scene
