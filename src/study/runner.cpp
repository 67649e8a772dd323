#include "study/runner.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "io/results.hpp"
#include "material/factory.hpp"
#include "stage/analysis.hpp"
#include "stage/geostatic.hpp"
#include "stage/lowering.hpp"

namespace caldera {

sph::Numerics make_numerics(const ParamSet& params) {
  sph::Numerics n;
  n.h = params.real("numerics.h_over_dx") * params.real("scene.dx");
  n.young = params.real("material.E");
  n.dt = params.real("numerics.cfl") * n.h / std::sqrt(n.young / params.real("material.rho"));
  n.alpha_visc = params.real("numerics.alpha_visc");
  n.beta_visc = params.real("numerics.beta_visc");
  n.kernel_correction = params.boolean("numerics.kernel_correction");
  const auto threads = params.integer("numerics.threads");
  n.threads = threads > 0 ? static_cast<int>(threads) : omp_get_max_threads();
  n.sort_every = static_cast<int>(params.integer("numerics.sort_every"));
  n.gx = 0.0;
  n.gy = -params.real("scene.g");
  return n;
}

Assembled assemble(const ParamSet& params) {
  Assembled a;
  a.scene = scene::build_scene(params);
  a.material = material::make_material(params);
  a.scene.particles.set_state_variables(a.material->state_variables(), a.material->state_units());
  const std::vector<double> init = a.material->initial_state();
  for (std::size_t i = 0; i < a.scene.particles.size(); ++i) {
    for (std::size_t k = 0; k < init.size(); ++k) a.scene.particles.state[i * init.size() + k] = init[k];
  }
  a.sim = std::make_unique<sph::Simulation>(std::move(a.scene.particles), a.scene.bodies, *a.material,
                                            make_numerics(params));
  a.scene.particles = sph::Particles{};  // they live in the simulation now
  return a;
}

std::vector<std::unique_ptr<stage::Stage>> make_stages(const ParamSet& params) {
  std::vector<std::unique_ptr<stage::Stage>> stages;
  stages.push_back(std::make_unique<stage::Geostatic>());
  if (params.boolean("stages.lowering.enabled")) {
    stages.push_back(std::make_unique<stage::Lowering>());
    stages.push_back(std::make_unique<stage::Analysis>());
  }
  return stages;
}

namespace {

/// Hands the lowering stage's snapshots to the results file.
class ResultsSnapshots final : public stage::SnapshotSink {
 public:
  explicit ResultsSnapshots(io::ResultsWriter& writer) : writer_(writer) {}
  void snapshot(const stage::SnapshotInfo& info, const sph::Particles& particles,
                const std::vector<double>& shear_strain, const std::vector<double>& spin) override {
    io::SnapshotHeader h{info.index, info.delta, info.time, info.fy, info.step, {}};
    for (const stage::Metric& m : info.bands) h.attributes.push_back({m.name, m.value, m.unit});
    writer_.write_snapshot(h, particles, shear_strain, spin);
  }

 private:
  io::ResultsWriter& writer_;
};

std::vector<io::Column> load_curve_columns(const stage::LoadCurve& curve) {
  std::vector<io::Column> c = {
      {"delta", "m", {}},          {"fy", "N/m", {}}, {"kinetic", "J/m", {}}, {"work_trapdoor", "J/m", {}},
      {"work_gravity", "J/m", {}}, {"time", "s", {}}, {"step", "", {}}};
  for (const stage::LoadSample& s : curve.samples) {
    c[0].values.push_back(s.delta);
    c[1].values.push_back(s.fy);
    c[2].values.push_back(s.kinetic);
    c[3].values.push_back(s.work_trapdoor);
    c[4].values.push_back(s.work_gravity);
    c[5].values.push_back(s.time);
    c[6].values.push_back(static_cast<double>(s.step));
  }
  return c;
}

}  // namespace

RunResult run_study(const Study& study, const RunOptions& options) {
  RunResult result;
  result.study = study.name;
  result.path = study.path;
  result.parameters = study.params.resolved();

  const auto start = std::chrono::steady_clock::now();
  Assembled a = assemble(study.params);
  std::optional<io::ResultsWriter> writer;
  std::optional<ResultsSnapshots> sink;
  if (!options.results_dir.empty()) {
    std::vector<std::string> kinds;
    for (const sph::Body& b : a.sim->bodies()) kinds.push_back(b.name);
    writer.emplace(options.results_dir, study.name, result.parameters, kinds);
    sink.emplace(*writer);
  }
  stage::RunContext ctx{
      study.params, a.scene, *a.sim, result.metrics, options.progress, sink ? &*sink : nullptr, {}};
  try {
    for (const auto& s : make_stages(study.params)) {
      s->run(ctx);
      result.stages.emplace_back(s->name());
    }
  } catch (const RunError& e) {
    if (writer) writer->fail(load_curve_columns(ctx.curve), e.what());
    throw;
  }
  result.curve = std::move(ctx.curve);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const sph::Particles& p = a.sim->particles();
  const double total = static_cast<double>(p.size());
  const double steps = static_cast<double>(a.sim->steps());
  result.metrics.add("particles", static_cast<double>(p.n_soil));
  result.metrics.add("boundary_particles", static_cast<double>(p.size() - p.n_soil));
  result.metrics.add("steps", steps);
  result.metrics.add("threads", static_cast<double>(a.sim->numerics().threads));
  result.metrics.add("wall_seconds", wall, "s");
  result.metrics.add("ns_per_particle_step", steps > 0 ? wall * 1e9 / (steps * total) : 0.0, "ns");
  if (writer) {
    std::vector<io::NamedValue> metrics;
    for (const stage::Metric& m : result.metrics.all()) metrics.push_back({m.name, m.value, m.unit});
    writer->finish(load_curve_columns(result.curve), metrics);
    result.results_file = writer->path();
  }
  return result;
}

}  // namespace caldera
