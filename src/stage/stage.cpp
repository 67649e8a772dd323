#include "stage/stage.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/error.hpp"
#include "sph/guards.hpp"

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

void enforce_guards(const RunContext& ctx, double delta, double speed) {
  const scene::Scene& s = ctx.scene;
  const double g = ctx.params.real("scene.g");
  const double rho0 = ctx.params.real("material.rho");
  const double depth = s.H + ctx.params.real("stages.lowering.delta_max");
  sph::GuardLimits lim;
  lim.max_speed = 10.0 * speed + 2.0 * std::sqrt(2.0 * g * depth) + 1e-3;
  // A soil particle sits at least dx/2 inside a wall; beyond the wall line it has gone through.
  lim.x_min = -0.5 * s.dx;
  lim.x_max = s.L + 0.5 * s.dx;
  lim.y_min = -delta - 0.5 * s.dx;
  lim.y_max = s.H + std::max(s.H, 10.0 * s.dx);
  lim.rho_min = 0.5 * rho0;
  lim.rho_max = 1.5 * rho0;
  const auto v = sph::check_guards(ctx.sim.particles(), lim);
  if (!v) return;
  std::ostringstream msg;
  msg.precision(6);
  msg << "step " << ctx.sim.steps() << ", t = " << ctx.sim.time() << " s, delta = " << delta
      << " m: particle " << v->particle << " at (" << v->x << ", " << v->y << ") failed the '" << v->check
      << "' check: " << v->detail << " (the run is unstable: lower numerics.cfl, "
      << "raise numerics.alpha_visc, or refine the scene)";
  throw RunError(msg.str());
}

}  // namespace caldera::stage
