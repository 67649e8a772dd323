#include "stage/stage.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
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

void StageProgress::set(std::string name, double value) {
  for (auto& [n, v] : values_) {
    if (n == name) {
      v = value;
      return;
    }
  }
  values_.emplace_back(std::move(name), value);
}

double StageProgress::get(std::string_view name) const {
  for (const auto& [n, v] : values_) {
    if (n == name) return v;
  }
  throw RunError("checkpoint: the stage's progress lacks '" + std::string(name) + "'");
}

bool StageProgress::has(std::string_view name) const {
  for (const auto& [n, v] : values_) {
    if (n == name) return true;
  }
  return false;
}

double lowering_ramp(const ParamSet& params) {
  if (params.has("stages.lowering.ramp")) return params.real("stages.lowering.ramp");
  // The (1 - cos)/2 ramp over a displacement r peaks at an acceleration pi V^2 / (4 r); at g/10
  // the soil follows the trapdoor instead of being left behind in free fall.
  const double v = params.real("stages.lowering.speed");
  const double g = params.real("scene.g");
  const double gentle = g > 0.0 ? std::numbers::pi * v * v / (0.4 * g) : 0.0;
  return std::max(params.real("stages.lowering.delta_max") / 100.0, gentle);
}

double lowering_record_every(const ParamSet& params) {
  return params.has("stages.lowering.record_every") ? params.real("stages.lowering.record_every")
                                                    : params.real("stages.lowering.delta_max") / 400.0;
}

double trapdoor_load(const RunContext& ctx) {
  return -ctx.scene.mirror_factor() * ctx.sim.bodies()[ctx.scene.trapdoor].fy;
}

void enforce_guards(const RunContext& ctx, double delta, double speed) {
  const scene::Scene& s = ctx.scene;
  const double g = ctx.params.real("scene.g");
  const double rho0 = ctx.params.real("material.rho");
  const double depth = s.H + ctx.params.real("stages.lowering.delta_max");
  sph::GuardLimits lim;
  lim.max_speed = 10.0 * speed + 2.0 * std::sqrt(2.0 * g * depth) + 1e-3;
  // A soil particle sits at least dx/2 inside a wall; beyond the wall line it has gone through.
  lim.x_min = -0.5 * s.dx;
  lim.x_max = s.x_max() + 0.5 * s.dx;
  lim.y_min = -0.5 * s.dx;  // through the fixed base
  lim.gap_x0 = s.trapdoor_left() - 0.5 * s.dx;
  lim.gap_x1 = s.trapdoor_right() + 0.5 * s.dx;
  lim.gap_floor = -delta - 0.5 * s.dx;  // through the trapdoor
  lim.y_max = s.H + std::max(s.H, 10.0 * s.dx);
  // Sand does not compress by half, so 1.5 rho0 means a blow-up. Dilatant flow legitimately
  // lowers the density: with a constant dilatancy angle the model dilates without bound, and
  // particles at the trapdoor's corners of an associative psi = 30 degrees run reach 0.55 rho0
  // by delta = H/6. Below 0.1 rho0 a particle has lost its neighbours and SPH means nothing.
  lim.rho_min = 0.1 * rho0;
  lim.rho_max = 1.5 * rho0;
  const auto v = sph::check_guards(ctx.sim.particles(), lim);
  if (!v) return;
  std::ostringstream msg;
  msg.precision(6);
  msg << "step " << ctx.sim.steps() << ", t = " << ctx.sim.time() << " s, delta = " << delta
      << " m: particle " << v->particle << " at (" << v->x << ", " << v->y << ") failed the '" << v->check
      << "' check: " << v->detail;
  if (v->check == "density" && ctx.sim.particles().rho.size() > 0 && v->detail.find(" < ") != std::string::npos) {
    // Not always a blow-up: with a constant dilatancy angle the model dilates without bound
    // where it shears without bound (the trapdoor's edges).
    msg << " (a particle dilated or separated to a tenth of its initial density: a blow-up, or "
        << "unbounded dilatant flow with a constant dilatancy angle; see the README on the guards)";
  } else {
    msg << " (the run is unstable: lower numerics.cfl, raise numerics.alpha_visc, or refine the scene)";
  }
  throw RunError(msg.str());
}

}  // namespace caldera::stage
