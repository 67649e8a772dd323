#include "stage/stage.hpp"

#include <stdexcept>

namespace caldera::stage {

void Metrics::add(std::string name, double value, std::string unit) {
  items_.push_back({std::move(name), value, std::move(unit)});
}

double Metrics::at(std::string_view name) const {
  for (const Metric& m : items_) {
    if (m.name == name) return m.value;
  }
  throw std::out_of_range("no metric '" + std::string(name) + "'");
}

double trapdoor_load(const RunContext& ctx) { return -ctx.sim.bodies()[ctx.scene.trapdoor].fy; }

}  // namespace caldera::stage
