#pragma once
// The runner: one study's parameters → a simulation → its stages in order → metrics.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "io/checkpoint.hpp"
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

/// One committed checkpoint file.
struct CheckpointRecord {
  std::string path;
  long step = 0;
  std::string sha256;
};

/// When and where a run checkpoints itself (output.checkpoint_every, output.checkpoint_steps,
/// output.checkpoints_kept), and whom it tells.
struct CheckpointPolicy {
  std::string directory;       ///< empty: no checkpoints (a signal then stops the run without one)
  double every_seconds = 300;  ///< wall-clock cadence; 0: none
  long every_steps = 0;        ///< step cadence; 0: none
  int kept = 2;                ///< the newest this many are kept
  std::string run_id;
  /// Called after each checkpoint is committed, with it and the older ones just removed.
  std::function<void(const CheckpointRecord& added, const std::vector<std::string>& removed)> saved;
};

/// The checkpoint policy of a run whose files go to `run_dir` (empty: none).
CheckpointPolicy checkpoint_policy(const ParamSet& params, const std::string& run_dir, const std::string& run_id);

/// The run's checkpoints in `directory`, oldest first (by step, then stage).
std::vector<std::string> list_checkpoints(const std::string& directory);

/// Where a resumed run continues from: the newest usable checkpoint, with what was skipped.
struct ResumePoint {
  std::optional<io::Checkpoint> checkpoint;  ///< none: start from the first stage
  std::string path;
  std::vector<std::string> notices;  ///< damaged checkpoints skipped, a build that differs, ...
};

/// Looks for the newest usable checkpoint of `run_id` in `directory`: a damaged one (checksum,
/// truncation, HDF5 error) is renamed "<name>.damaged" (".damaged.1", ... where that is taken),
/// named in the notices, and the one before
/// it tried. Throws RunError when a readable checkpoint was written by another checkpoint
/// format or code version, or for other parameters: it is never skipped silently.
ResumePoint find_resume_point(const std::string& directory, const std::string& run_id);

/// Removes every checkpoint (and leftover temporary file) from `directory`, but the damaged
/// ones find_resume_point set aside: they stay for inspection.
void remove_checkpoints(const std::string& directory);

struct RunOptions {
  stage::ProgressSink* progress = nullptr;  ///< may be null
  std::string results_dir;                  ///< where results.h5 and .xdmf go; empty: none
  CheckpointPolicy checkpoints;
  const io::Checkpoint* resume = nullptr;  ///< continue from this checkpoint; null: from the start
};

/// Runs every stage of `study` and returns its metrics, including `particles`,
/// `boundary_particles`, `steps`, `threads`, `wall_seconds` and `ns_per_particle_step` (wall time
/// over steps times all particles, soil and dummy; both over every attempt of a resumed run),
/// `checkpoint.count`, `checkpoint.seconds` and `checkpoint.share` (of this attempt's wall time).
/// Throws RunError when a stage fails, after marking the results file failed (it keeps the
/// snapshots and load curve written so far); throws Interrupted after checkpointing when
/// SIGINT or SIGTERM arrived (see study/signals.hpp), marking the results file interrupted.
RunResult run_study(const Study& study, const RunOptions& options);

}  // namespace caldera
