#include "stage/geostatic.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.hpp"

namespace caldera::stage {

void set_lithostatic_stress(sph::Particles& p, double rho, double g, double H, double K0) {
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    const double syy = -rho * g * (H - p.y[i]);
    p.set_stress(i, {K0 * syy, syy, K0 * syy, 0.0});
  }
}

GeostaticCheck check_geostatic(const sph::Particles& p, const scene::Scene& s, double rho, double g) {
  GeostaticCheck c;
  const double margin = 2.0 * s.h;
  const double scale = rho * g * s.H;
  double ratio_sum = 0.0;
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    if (s.wall_distance(p.x[i], p.y[i]) <= margin || s.H - p.y[i] <= margin) continue;
    const double expected = -rho * g * (s.H - p.y[i]);
    c.sigma_yy_error = std::max(c.sigma_yy_error, std::abs(p.syy[i] - expected) / scale);
    ratio_sum += p.sxx[i] / p.syy[i];
    ++c.count;
  }
  if (c.count == 0) {
    throw RunError(
        "geostatic check: no soil particle lies farther than 2h from every wall and the "
        "free surface; make the box larger or dx smaller");
  }
  c.K0 = ratio_sum / static_cast<double>(c.count);
  return c;
}

void Geostatic::run(RunContext& ctx) {
  const ParamSet& prm = ctx.params;
  sph::Simulation& sim = ctx.sim;
  const double rho = prm.real("material.rho");
  const double g = prm.real("scene.g");
  const double H = ctx.scene.H;
  const material::ElasticModuli mod = sim.material().moduli();
  const double nu = prm.real("material.nu");
  const double K0_target = prm.has("stages.geostatic.K0") ? prm.real("stages.geostatic.K0") : nu / (1.0 - nu);
  const bool k0_start = prm.text("stages.geostatic.init") == "k0";
  const bool resuming = ctx.resume != nullptr && !ctx.resume->empty();
  if (k0_start && !resuming) set_lithostatic_stress(sim.particles(), rho, g, H, K0_target);

  const double omega1 = 0.5 * std::numbers::pi * std::sqrt(mod.p_wave() / rho) / H;
  const double dt = sim.numerics().dt;
  const long window = std::max(1L, std::lround(std::ceil(2.0 * std::numbers::pi / omega1 / dt)));
  const long check_every = std::max(1L, window / 64);
  const double tol = prm.real("stages.geostatic.kinetic_tol");
  const long max_steps = prm.integer("stages.geostatic.max_steps");
  // The damping in effect before this stage; a resumed stage finds its own damping restored.
  double saved_damping = sim.numerics().damping;
  sim.numerics().damping = 2.0 * prm.real("stages.geostatic.damping") * omega1;

  long quiet = 0;  // consecutive steps with KE/Ee below tol (counted at each check)
  double ratio = INFINITY;
  long steps = 0;
  if (resuming) {
    quiet = std::lround(ctx.resume->get("quiet"));
    ratio = ctx.resume->get("ratio");
    steps = std::lround(ctx.resume->get("steps"));
    saved_damping = ctx.resume->get("saved_damping");
  }
  auto last_report = std::chrono::steady_clock::now();
  while (quiet < window) {
    if (steps >= max_steps) {
      std::ostringstream msg;
      msg << "geostatic stage did not converge in " << max_steps << " steps (kinetic/elastic energy " << ratio
          << ", stages.geostatic.kinetic_tol = " << tol
          << "); raise stages.geostatic.max_steps or check the damping";
      throw RunError(msg.str());
    }
    sim.step();
    ++steps;
    if (steps % check_every == 0) {
      enforce_guards(ctx, 0.0, 0.0);
      const double ee = sim.elastic_energy();
      ratio = ee > 0.0 ? sim.kinetic_energy() / ee : INFINITY;
      quiet = ratio < tol ? quiet + check_every : 0;
    }
    if (ctx.checkpoints && ctx.checkpoints->due()) {
      StageProgress here;
      here.set("quiet", static_cast<double>(quiet));
      here.set("ratio", ratio);
      here.set("steps", static_cast<double>(steps));
      here.set("saved_damping", saved_damping);
      ctx.checkpoints->save(here);
    }
    if (steps % check_every != 0) continue;
    const auto now = std::chrono::steady_clock::now();
    if (ctx.progress && now - last_report > std::chrono::milliseconds(250)) {
      last_report = now;
      std::ostringstream detail;
      detail.precision(2);
      detail << "KE/Ee " << std::scientific << ratio << " (target " << tol << ")";
      ctx.progress->update({.stage = name(),
                            .step = sim.steps(),
                            .delta = 0.0,
                            .fy = trapdoor_load(ctx),
                            .fraction = static_cast<double>(quiet) / static_cast<double>(window),
                            .detail = detail.str()});
    }
  }
  sim.numerics().damping = saved_damping;

  const GeostaticCheck check = check_geostatic(sim.particles(), ctx.scene, rho, g);
  ctx.metrics.add("F0", trapdoor_load(ctx), "N/m");
  ctx.metrics.add("F0_expected", rho * g * H * ctx.scene.B, "N/m");
  ctx.metrics.add("geostatic.sigma_yy_error", check.sigma_yy_error);
  ctx.metrics.add("geostatic.K0", check.K0);
  ctx.metrics.add("geostatic.K0_target", K0_target);
  ctx.metrics.add("geostatic.kinetic_ratio", ratio);
  ctx.metrics.add("geostatic.steps", static_cast<double>(steps));

  sph::Particles& p = sim.particles();
  for (std::size_t i = 0; i < p.n_soil; ++i) {
    p.vx[i] = p.vy[i] = 0.0;
    p.exx[i] = p.eyy[i] = p.exy[i] = 0.0;
  }
}

}  // namespace caldera::stage
