#include "stage/lowering.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/error.hpp"
#include "sph/dissipation.hpp"
#include "stage/analysis.hpp"

namespace caldera::stage {
namespace {

double potential_energy(const sph::Particles& p, double g) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.n_soil; ++i) e += p.mass[i] * g * p.y[i];
  return e;
}

/// What the energy check reads of a load sample: the energy the soil holds or has dissipated
/// through the artificial viscosity beyond what it had and was given, as a fraction of all
/// the energy in play. Over the lowering, gravity's work W_g and the elastic and kinetic energy
/// at its start, less the work the soil did on the trapdoor W_t, go into elastic and kinetic
/// energy, the viscous work and the plastic work. The plastic work is never negative on the
/// Drucker-Prager cone with 0 <= psi <= phi and c >= 0, so
///   created = E_el + E_kin + W_visc - (E_el0 + E_kin0 + W_g - W_t)
/// (E_el from Simulation::elastic_energy) is at most zero, up to the time step's own errors, in a
/// sound run. (A half box's mirror moves with the trapdoor; its work on the soil is left out, as
/// one of those errors: it is free-slip, so it carries no shear, and the soil's normal motion
/// on it is nil.) A run in which energy grows
/// from nothing (an instability that no other check sees, such as the paper's step with too
/// little artificial viscosity, or a cohesive block hanging over an open trapdoor, ringing with
/// the paper's step) makes it positive; the run fails once it
/// exceeds a tenth (kEnergyLimit) of the scale E_el0 + E_kin0 + |W_g| + |W_t|. A sound run stays
/// below 0.06 of it on every study tried, and the runs whose soil rings with too little
/// viscosity reach 0.12 and more (README, "The lowering stage").
struct EnergyBalance {
  double created = 0.0, scale = 0.0;
  [[nodiscard]] double ratio() const { return scale > 0.0 ? created / scale : 0.0; }
};

constexpr double kEnergyLimit = 0.1;

EnergyBalance energy_balance(const LoadSample& s, double start, double elastic) {
  return {.created = elastic + s.kinetic + s.work_viscous - (start + s.work_gravity - s.work_trapdoor),
          .scale = start + std::abs(s.work_gravity) + std::abs(s.work_trapdoor)};
}

void enforce_energy(const LoadSample& s, const EnergyBalance& b) {
  if (!(b.ratio() > kEnergyLimit)) return;
  std::ostringstream msg;
  msg.precision(6);
  msg << "step " << s.step << ", t = " << s.time << " s, delta = " << s.delta
      << " m: the run failed the 'energy' check: the soil holds or has dissipated " << b.created
      << " J/m more than the energy it started the lowering with, plus gravity's work, less its "
         "work on the trapdoor: "
      << b.ratio() << " of all the energy in play (" << b.scale << " J/m), where " << kEnergyLimit
      << " is allowed. The run creates energy, so it is unstable: the paper's step with too little "
         "artificial viscosity for its time step, or a stiff cohesive block ringing over an open "
         "trapdoor with the paper's step (raise numerics.alpha_visc, lower numerics.cfl, or set "
         "numerics.integrator = \"symplectic\"; README, \"Stability maps\")";
  throw RunError(msg.str());
}

/// The soil may push the trapdoor down, never pull it up: a real trapdoor separates from the
/// soil, while the bonded dummy particles (scene.contact = "bonded", the default) carry whatever
/// tension a cohesive soil holds. A load sample below zero is that bond's, not a result, so the
/// run stops there. With the separating contact every sample is at or above zero.
void enforce_no_tension(const LoadSample& s, double f0) {
  if (!(s.fy < 0.0)) return;
  std::ostringstream msg;
  msg.precision(6);
  msg << "step " << s.step << ", t = " << s.time << " s, delta = " << s.delta
      << " m: the trapdoor failed the 'trapdoor in tension' check: F_y = " << s.fy << " N/m";
  if (f0 > 0.0) msg << " (" << s.fy / f0 << " F0)";
  msg << " < 0: the soil pulls the trapdoor up, which the bonded dummy particles allow and a real "
         "trapdoor, free to separate, does not (a cohesive or elastic soil; scene.contact = "
         "\"separating\" lets the contact open; README, \"Stability maps\")";
  throw RunError(msg.str());
}

/// Steps between two samples of the viscous power: each sample stands for the steps since the
/// last. A sample costs about half a step, so this adds 1-2 % to the lowering; in the theta-psi
/// box (8000 steps) the work comes to within 0.1 % of sampling every step's.
constexpr long kViscousSampleEvery = 50;

/// The weight of a pair of a soil particle with each body's particles in the viscous power
/// (sph::viscous_power): 1 for a wall, 1/2 for a half box's mirror wall.
std::vector<double> viscous_pair_weights(const scene::Scene& scene) {
  std::vector<double> w(scene.bodies.size(), 1.0);
  if (scene.half)
    for (const sph::BodyId b : scene.moves_with_trapdoor) w[b] = 0.5;
  return w;
}

}  // namespace

void Lowering::run(RunContext& ctx) {
  const ParamSet& prm = ctx.params;
  sph::Simulation& sim = ctx.sim;
  const double speed = prm.real("stages.lowering.speed");
  const double delta_max = prm.real("stages.lowering.delta_max");
  const double ramp = std::min(lowering_ramp(prm), delta_max);
  const double record_every = lowering_record_every(prm);
  const double g = prm.real("scene.g");
  const long guard_every = prm.integer("output.guard_every");
  const double f0 = ctx.metrics.at("F0");
  const double dt = sim.numerics().dt;
  const double t_ramp = ramp > 0.0 ? 2.0 * ramp / speed : 0.0;

  std::vector<double> snapshots = prm.real_list("output.snapshots");
  std::sort(snapshots.begin(), snapshots.end());
  snapshots.erase(
      std::remove_if(snapshots.begin(), snapshots.end(), [&](double d) { return d >= delta_max; }),
      snapshots.end());
  std::size_t next_snapshot = 0;
  int snapshot_index = 0;

  sph::Body& door = sim.bodies()[ctx.scene.trapdoor];
  // Energies of the whole box: a half box's are doubled, as its load is (trapdoor_load).
  const double mirror = ctx.scene.mirror_factor();
  double pe0 = mirror * potential_energy(sim.particles(), g);  // a resumed stage restores its own
  // The elastic and kinetic energy at the stage's start (EnergyBalance); unknown, and the check
  // off, when the stage resumed from a checkpoint of a build that did not keep it.
  double energy0 = mirror * (sim.elastic_energy() + sim.kinetic_energy());
  bool energy_known = true;
  double energy_ratio_max = std::numeric_limits<double>::lowest();  // none sampled yet
  double delta = 0.0, t = 0.0, work = 0.0, fy_sum = 0.0, kinetic_ratio_max = 0.0;
  // The work of the artificial viscosity, sampled (kViscousSampleEvery); unknown when the stage
  // resumed from a checkpoint of a build that did not sample it.
  double work_viscous = 0.0;
  bool viscous_known = true;
  const std::vector<double> pair_weights = viscous_pair_weights(ctx.scene);
  long interval_steps = 0, steps = 0;
  long next_record = 1;  // sample k is due once delta >= k record_every
  auto last_report = std::chrono::steady_clock::now();
  if (ctx.resume != nullptr && !ctx.resume->empty()) {
    const StageProgress& r = *ctx.resume;
    pe0 = r.get("pe0");
    delta = r.get("delta");
    t = r.get("t");
    work = r.get("work");
    fy_sum = r.get("fy_sum");
    kinetic_ratio_max = r.get("kinetic_ratio_max");
    viscous_known = r.has("work_viscous");
    if (viscous_known) work_viscous = r.get("work_viscous");
    energy_known = r.has("energy0");
    if (energy_known) {
      energy0 = r.get("energy0");
      energy_ratio_max = r.get("energy_ratio_max");
    }
    interval_steps = std::lround(r.get("interval_steps"));
    steps = std::lround(r.get("steps"));
    next_record = std::lround(r.get("next_record"));
    next_snapshot = static_cast<std::size_t>(std::lround(r.get("next_snapshot")));
    snapshot_index = static_cast<int>(std::lround(r.get("snapshot_index")));
    // A checkpoint written by a build without this check may hold samples below zero already.
    for (const LoadSample& s : ctx.curve.samples) enforce_no_tension(s, f0);
  }

  double door_speed = 0.0;  // the trapdoor's speed in the step just taken
  const auto take_snapshot = [&]() {
    SnapshotInfo info;
    info.index = snapshot_index;
    info.delta = delta;
    info.time = sim.time();
    info.step = sim.steps();
    info.fy = trapdoor_load(ctx);
    info.door_speed = door_speed;
    const sph::Particles& p = sim.particles();
    const std::vector<double> eps = shear_strain(p);
    const ShearBands bands = run_shear_bands(ctx, eps, door_speed);
    Metrics m;
    add_band_metrics(m, bands, "");
    info.bands = m.all();
    const std::string prefix = "snapshot_" + std::to_string(snapshot_index) + ".";
    ctx.metrics.add(prefix + "delta", delta, "m");
    add_band_metrics(ctx.metrics, bands, prefix);
    if (ctx.snapshots) {
      std::vector<double> viscous;
      sph::viscous_power(sim, pair_weights, &viscous);
      ctx.snapshots->snapshot(info, p, eps, sim.fields().wxy, viscous);
    }
    ++snapshot_index;
  };

  // The loop ends at the first step that reaches delta_max (to within rounding).
  const double end = delta_max * (1.0 - 1e-12);
  while (delta < end) {
    const double v = t < t_ramp ? 0.5 * speed * (1.0 - std::cos(std::numbers::pi * t / t_ramp)) : speed;
    door.vx = 0.0;
    door.vy = -v;
    for (const sph::BodyId b : ctx.scene.moves_with_trapdoor) {
      sim.bodies()[b].vx = 0.0;
      sim.bodies()[b].vy = -v;
    }
    sim.step();
    door_speed = v;
    ++steps;
    ++interval_steps;
    const double fy = trapdoor_load(ctx);
    delta += v * dt;
    t += dt;
    work += fy * v * dt;
    fy_sum += fy;
    if (steps % kViscousSampleEvery == 0)
      work_viscous +=
          mirror * sph::viscous_power(sim, pair_weights) * static_cast<double>(kViscousSampleEvery) * dt;
    if (steps % guard_every == 0) enforce_guards(ctx, delta, speed);

    const bool last = delta >= end;
    if (delta >= static_cast<double>(next_record) * record_every || last) {
      LoadSample s;
      s.delta = delta;
      s.fy = fy_sum / static_cast<double>(interval_steps);
      s.kinetic = mirror * sim.kinetic_energy();
      s.work_trapdoor = work;
      s.work_gravity = pe0 - mirror * potential_energy(sim.particles(), g);
      if (viscous_known) s.work_viscous = work_viscous;
      s.time = t;
      s.step = sim.steps();
      ctx.curve.samples.push_back(s);
      enforce_no_tension(s, f0);
      if (viscous_known && energy_known) {
        const EnergyBalance balance = energy_balance(s, energy0, mirror * sim.elastic_energy());
        energy_ratio_max = std::max(energy_ratio_max, balance.ratio());
        enforce_energy(s, balance);
      }
      if (delta >= ramp && f0 > 0.0)
        kinetic_ratio_max = std::max(kinetic_ratio_max, s.kinetic / (f0 * delta));
      fy_sum = 0.0;
      interval_steps = 0;
      // The next sample due past delta. A step may cross many intervals of a tiny record_every:
      // start one short of the quotient, so that the loop takes a step or two and stops where
      // it always has.
      next_record = std::max(next_record, static_cast<long>(delta / record_every) - 1);
      while (static_cast<double>(next_record) * record_every <= delta) ++next_record;
    }
    while (next_snapshot < snapshots.size() && delta >= snapshots[next_snapshot]) {
      enforce_guards(ctx, delta, speed);  // never write a snapshot of a blown-up state
      take_snapshot();
      ++next_snapshot;
    }

    const auto now = std::chrono::steady_clock::now();
    if (ctx.progress && now - last_report > std::chrono::milliseconds(250)) {
      last_report = now;
      ctx.progress->update({.stage = name(),
                            .step = sim.steps(),
                            .delta = delta,
                            .fy = ctx.curve.samples.empty() ? fy : ctx.curve.samples.back().fy,
                            .fraction = delta / delta_max,
                            .detail = ""});
    }
    if (ctx.checkpoints && delta < end && ctx.checkpoints->due()) {
      StageProgress here;
      here.set("pe0", pe0);
      here.set("delta", delta);
      here.set("t", t);
      here.set("work", work);
      here.set("fy_sum", fy_sum);
      here.set("kinetic_ratio_max", kinetic_ratio_max);
      if (viscous_known) here.set("work_viscous", work_viscous);
      if (energy_known) {
        here.set("energy0", energy0);
        here.set("energy_ratio_max", energy_ratio_max);
      }
      here.set("interval_steps", static_cast<double>(interval_steps));
      here.set("steps", static_cast<double>(steps));
      here.set("next_record", static_cast<double>(next_record));
      here.set("next_snapshot", static_cast<double>(next_snapshot));
      here.set("snapshot_index", snapshot_index);
      ctx.checkpoints->save(here);
    }
  }
  enforce_guards(ctx, delta, speed);
  door.vy = 0.0;
  for (const sph::BodyId b : ctx.scene.moves_with_trapdoor) sim.bodies()[b].vy = 0.0;
  take_snapshot();  // the final state
  ctx.metrics.add("lowering.steps", static_cast<double>(steps));
  ctx.metrics.add("lowering.kinetic_ratio_max", kinetic_ratio_max);
  if (viscous_known && energy_known && energy_ratio_max > std::numeric_limits<double>::lowest())
    ctx.metrics.add("lowering.energy_created_max", energy_ratio_max);
  if (viscous_known) {
    ctx.metrics.add("lowering.viscous_work", work_viscous, "J/m");
    const double released = ctx.curve.samples.empty() ? 0.0 : ctx.curve.samples.back().work_gravity;
    if (released > 0.0) ctx.metrics.add("lowering.viscous_work_ratio", work_viscous / released);
  }
}

}  // namespace caldera::stage
