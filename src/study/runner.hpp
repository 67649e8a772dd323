#pragma once
// The runner: one study's parameters → a simulation → its stages in order → metrics.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "material/material.hpp"
#include "scene/scene.hpp"
#include "sph/simulation.hpp"
#include "stage/stage.hpp"
#include "study/study.hpp"

namespace caldera {

/// Numerics from the parameters: h = h_over_dx dx, dt = cfl h / sqrt(E/rho) (Eq. A.7),
/// threads = numerics.threads or, when 0, every core OpenMP offers.
sph::Numerics make_numerics(const ParamSet& params);

/// A ready-to-step run: the scene's geometry, its material and the simulation over them.
struct Assembled {
  scene::Scene scene;
  std::unique_ptr<material::Material> material;
  std::unique_ptr<sph::Simulation> sim;
};
Assembled assemble(const ParamSet& params);

/// The stages a run executes, in order.
std::vector<std::unique_ptr<stage::Stage>> make_stages(const ParamSet& params);

struct RunResult {
  std::string study;
  std::string path;
  std::vector<std::pair<std::string, ParamValue>> parameters;
  std::vector<std::string> stages;
  stage::Metrics metrics;
  stage::LoadCurve curve;    ///< empty when the study does not lower the trapdoor
  std::string results_file;  ///< results.h5, when one was written
};

struct RunOptions {
  stage::ProgressSink* progress = nullptr;  ///< may be null
  std::string results_dir;                  ///< where results.h5 and .xdmf go; empty: none
};

/// Runs every stage of `study` and returns its metrics, including `particles`,
/// `boundary_particles`, `steps`, `threads`, `wall_seconds` and `ns_per_particle_step` (wall time
/// over steps times all particles, soil and dummy). Throws RunError when a stage fails, after
/// marking the results file failed (it keeps the snapshots and load curve written so far).
RunResult run_study(const Study& study, const RunOptions& options);

}  // namespace caldera
