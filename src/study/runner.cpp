#include "study/runner.hpp"

#include <hdf5.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "build_info.inc"
#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "io/files.hpp"
#include "io/results.hpp"
#include "material/factory.hpp"
#include "stage/analysis.hpp"
#include "stage/geostatic.hpp"
#include "stage/lowering.hpp"
#include "study/signals.hpp"

namespace caldera {

sph::Numerics make_numerics(const ParamSet& params) {
  sph::Numerics n;
  n.h = params.real("numerics.h_over_dx") * params.real("scene.dx");
  n.young = params.real("material.E");
  n.dt = params.real("numerics.cfl") * n.h / std::sqrt(n.young / params.real("material.rho"));
  n.alpha_visc = params.real("numerics.alpha_visc");
  n.beta_visc = params.real("numerics.beta_visc");
  n.kernel_correction = params.boolean("numerics.kernel_correction");
  n.boundary_tension = params.boolean("numerics.boundary_tension");
  const auto threads = params.integer("numerics.threads");
  // Oversubscribing a core gains nothing, and thousands of threads can exhaust a job's memory
  // limit in the OpenMP runtime's stacks; four a core still lets a 2-thread run on one core check
  // that the thread count leaves the bits alone.
  const std::int64_t most = 4 * static_cast<std::int64_t>(std::max(1, omp_get_num_procs()));
  n.threads = threads > 0 ? static_cast<int>(std::min(threads, most)) : omp_get_max_threads();
  n.sort_every = static_cast<int>(params.integer("numerics.sort_every"));
  n.skin = params.real("numerics.skin") * n.h;
  n.gx = 0.0;
  n.gy = -params.real("scene.g");
  // Scaled by g H, so that at r = 0.9 r0 it is 3 g H / dx, three times the acceleration that a
  // stress of rho g H gives a particle across dx, at any scale of the scene.
  n.repulsion = params.real("numerics.wall_repulsion") * params.real("scene.g") * params.real("scene.H");
  n.repulsion_r0 = 0.75 * params.real("scene.dx");
  n.integrator = params.text("numerics.integrator") == "symplectic" ? sph::Integrator::kSymplectic
                                                                     : sph::Integrator::kPaper;
  n.pair_factors = params.text("numerics.factors") == "pairs";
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
                const std::vector<double>& shear_strain, const std::vector<double>& spin,
                const std::vector<double>& viscous) override {
    io::SnapshotHeader h{info.index, info.delta, info.time, info.fy, info.step, {}};
    h.attributes.push_back({"door_speed", info.door_speed, "m/s"});
    for (const stage::Metric& m : info.bands) h.attributes.push_back({m.name, m.value, m.unit});
    writer_.write_snapshot(h, particles, shear_strain, spin, viscous);
  }

 private:
  io::ResultsWriter& writer_;
};

std::vector<io::Column> load_curve_columns(const stage::LoadCurve& curve) {
  std::vector<io::Column> c = {
      {"delta", "m", {}},          {"fy", "N/m", {}}, {"kinetic", "J/m", {}}, {"work_trapdoor", "J/m", {}},
      {"work_gravity", "J/m", {}}, {"time", "s", {}}, {"step", "", {}},       {"work_viscous", "J/m", {}}};
  for (const stage::LoadSample& s : curve.samples) {
    c[0].values.push_back(s.delta);
    c[1].values.push_back(s.fy);
    c[2].values.push_back(s.kinetic);
    c[3].values.push_back(s.work_trapdoor);
    c[4].values.push_back(s.work_gravity);
    c[5].values.push_back(s.time);
    c[6].values.push_back(static_cast<double>(s.step));
    c[7].values.push_back(s.work_viscous);
  }
  return c;
}

stage::LoadCurve curve_from_columns(const std::vector<io::Column>& columns, const std::string& file) {
  stage::LoadCurve curve;
  if (columns.empty()) return curve;
  const std::vector<io::Column> expected = load_curve_columns(curve);
  // A checkpoint written before the viscous work existed holds the first seven columns.
  if (columns.size() != expected.size() && columns.size() != expected.size() - 1)
    throw RunError(file + ": checkpoint: the load curve has other columns");
  const std::size_t n = columns[0].values.size();
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].name != expected[c].name || columns[c].values.size() != n)
      throw RunError(file + ": checkpoint: the load curve's column '" + columns[c].name + "' is not as expected");
  }
  for (std::size_t k = 0; k < n; ++k) {
    stage::LoadSample s;
    s.delta = columns[0].values[k];
    s.fy = columns[1].values[k];
    s.kinetic = columns[2].values[k];
    s.work_trapdoor = columns[3].values[k];
    s.work_gravity = columns[4].values[k];
    s.time = columns[5].values[k];
    s.step = std::lround(columns[6].values[k]);
    if (columns.size() > 7) s.work_viscous = columns[7].values[k];
    curve.samples.push_back(s);
  }
  return curve;
}

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

/// The checkpoint file of a step and stage: "ckpt_<step>_<stage>.h5", zero-padded so that the
/// names sort as the checkpoints were written.
std::string checkpoint_name(long step, std::size_t stage_index) {
  char name[64];
  std::snprintf(name, sizeof name, "ckpt_%012ld_%02zu.h5", step, stage_index);
  return name;
}

/// Writes checkpoints at the policy's cadence, on a stop signal and at the end of each stage.
class Checkpointer final : public stage::CheckpointHook {
 public:
  Checkpointer(const CheckpointPolicy& policy, stage::RunContext& ctx, io::ResultsWriter* writer,
               double wall_before, Clock::time_point start)
      : policy_(policy), ctx_(ctx), writer_(writer), wall_before_(wall_before), start_(start),
        last_time_(start), last_step_(ctx.sim.steps()) {}

  void at_stage(std::size_t index, std::string name) {
    stage_index_ = index;
    stage_ = std::move(name);
  }

  bool due() override {
    if (pending_stop_signal() != 0) return true;
    if (policy_.directory.empty()) return false;
    if (policy_.every_steps > 0 && ctx_.sim.steps() - last_step_ >= policy_.every_steps) return true;
    return policy_.every_seconds > 0 && seconds_since(last_time_) >= policy_.every_seconds;
  }

  void save(const stage::StageProgress& progress) override {
    std::string where = "no checkpoint (the run keeps none)";
    if (!policy_.directory.empty()) where = "checkpoint " + write(progress);
    if (const int sig = pending_stop_signal(); sig != 0) {
      throw Interrupted(sig, std::string("interrupted by ") + signal_name(sig) + " at step " +
                                 std::to_string(ctx_.sim.steps()) + " in stage " + stage_ + "; " + where);
    }
  }

  int count() const { return count_; }
  double seconds() const { return seconds_; }

 private:
  std::string write(const stage::StageProgress& progress) {
    const Clock::time_point t0 = Clock::now();
    const sph::Simulation& sim = ctx_.sim;
    io::Checkpoint c;
    c.code_version = CALDERA_VERSION;
    c.git_commit = CALDERA_GIT_COMMIT;
    c.run_id = policy_.run_id;
    c.stage_index = static_cast<std::int64_t>(stage_index_);
    c.stage = stage_;
    c.step = sim.steps();
    c.time = sim.time();
    c.damping = sim.numerics().damping;
    c.wall_seconds = wall_before_ + seconds_since(start_);
    c.snapshots = writer_ ? static_cast<std::int64_t>(writer_->snapshot_count()) : 0;
    for (const auto& [name, value] : progress.values()) c.progress.push_back({name, value, ""});
    for (const stage::Metric& m : ctx_.metrics.all()) c.metrics.push_back({m.name, m.value, m.unit});
    c.series = load_curve_columns(ctx_.curve);
    c.particles = sim.particles();
    const sph::NeighbourState& list = sim.neighbour_state();
    c.neighbours_built = list.built;
    c.last_sort = list.last_sort;
    c.list_builds = list.builds;
    c.ref_x = list.ref_x;
    c.ref_y = list.ref_y;
    for (const sph::Body& b : sim.bodies()) c.bodies.push_back({b.name, b.vx, b.vy, b.fx, b.fy});

    io::create_directories_durably(policy_.directory, "checkpoint directory");
    std::error_code ec;
    const std::string path =
        (std::filesystem::path(policy_.directory) / checkpoint_name(sim.steps(), stage_index_)).string();
    const std::string digest = io::write_checkpoint(path, c);
    std::vector<std::string> all = list_checkpoints(policy_.directory), removed;
    const std::size_t keep = static_cast<std::size_t>(std::max(1, policy_.kept));
    for (std::size_t k = 0; k + keep < all.size(); ++k) {
      if (all[k] != path) removed.push_back(all[k]);
    }
    // The new checkpoint is recorded (and the old ones' records dropped, in the same
    // transaction) before the old files go: killed in between, the catalogue lists only files
    // that exist, and the next save removes the files left over.
    if (policy_.saved) policy_.saved({path, sim.steps(), digest}, removed);
    for (const std::string& old : removed) {
      std::filesystem::remove(old, ec);  // the file first: it is never left without its sidecar
      std::filesystem::remove(io::checksum_name(old), ec);
    }
    ++count_;
    seconds_ += seconds_since(t0);
    last_time_ = Clock::now();
    last_step_ = sim.steps();
    return path;
  }

  const CheckpointPolicy& policy_;
  stage::RunContext& ctx_;
  io::ResultsWriter* writer_;
  double wall_before_;
  Clock::time_point start_, last_time_;
  long last_step_;
  std::size_t stage_index_ = 0;
  std::string stage_;
  int count_ = 0;
  double seconds_ = 0.0;
};

}  // namespace

CheckpointPolicy checkpoint_policy(const ParamSet& params, const std::string& run_dir, const std::string& run_id) {
  CheckpointPolicy p;
  if (!run_dir.empty()) p.directory = (std::filesystem::path(run_dir) / "checkpoints").string();
  p.every_seconds = params.real("output.checkpoint_every");
  p.every_steps = static_cast<long>(params.integer("output.checkpoint_steps"));
  p.kept = static_cast<int>(params.integer("output.checkpoints_kept"));
  p.run_id = run_id;
  return p;
}

namespace {

/// The entries of a run's checkpoint folder; none when it does not exist (no checkpoint yet). A
/// folder that cannot be listed (EIO, EMFILE, EACCES) is an error, not an empty folder: taken
/// for one, a resume would start over and its saves would prune the good checkpoints.
std::vector<std::filesystem::path> checkpoint_folder(const std::string& directory) {
  std::vector<std::filesystem::path> out;
  std::error_code ec;
  std::filesystem::directory_iterator it(directory, ec);
  if (ec == std::errc::no_such_file_or_directory || ec == std::errc::not_a_directory) return out;
  for (; !ec && it != std::filesystem::directory_iterator(); it.increment(ec)) out.push_back(it->path());
  if (ec) throw RunError(directory + ": cannot list the run's checkpoints: " + ec.message());
  return out;
}

bool is_checkpoint_file(const std::string& name) {
  return name.rfind("ckpt_", 0) == 0 && name.size() > 3 && name.substr(name.size() - 3) == ".h5";
}

}  // namespace

std::vector<std::string> list_checkpoints(const std::string& directory) {
  std::vector<std::string> out;
  for (const std::filesystem::path& p : checkpoint_folder(directory))
    if (is_checkpoint_file(p.filename().string())) out.push_back(p.string());
  std::sort(out.begin(), out.end());
  return out;
}

void remove_checkpoints(const std::string& directory) {
  // Each checkpoint before its sidecar, as the saves remove them: a checkpoint is never left
  // without the sidecar it is checked by (a sidecar left alone is inert).
  std::vector<std::filesystem::path> checkpoints, others;
  for (const std::filesystem::path& p : checkpoint_folder(directory)) {
    const std::string name = p.filename().string();
    if (name.rfind("ckpt_", 0) != 0 || name.find(".damaged") != std::string::npos) continue;
    (is_checkpoint_file(name) ? checkpoints : others).push_back(p);
  }
  for (const auto* group : {&checkpoints, &others}) {
    for (const std::filesystem::path& p : *group) {
      std::error_code ec;
      std::filesystem::remove(p, ec);
      if (ec) throw RunError(p.string() + ": cannot remove the run's old checkpoint: " + ec.message());
    }
  }
}

namespace {

/// Renames a damaged checkpoint to "<path>.damaged", or "<path>.damaged.1", ".2", ... where an
/// earlier attempt already set aside a file of that name: none is overwritten.
void set_aside(const std::string& path) {
  std::error_code ec;
  std::string target = path + ".damaged";
  for (int k = 1; std::filesystem::exists(target, ec); ++k) target = path + ".damaged." + std::to_string(k);
  std::filesystem::rename(path, target, ec);
}

}  // namespace

ResumePoint find_resume_point(const std::string& directory, const std::string& run_id) {
  ResumePoint r;
  for (const std::filesystem::path& p : checkpoint_folder(directory)) {  // a write cut short
    std::error_code ec;
    if (p.extension() == ".tmp") std::filesystem::remove(p, ec);
  }
  std::vector<std::string> all = list_checkpoints(directory);
  for (auto it = all.rbegin(); it != all.rend(); ++it) {
    // Damage is what the SHA-256 shows (a missing or mismatched sidecar), or a file whose bytes
    // match it but do not read as a checkpoint (it was damaged before its digest was taken, or
    // its sidecar was rewritten): such a file is set aside, renamed. A file that cannot be read
    // at all (permissions, too many open files) is an error, not damage, and stops the resume
    // instead of discarding a checkpoint that may be good: the digest reads every byte first,
    // and HDF5 must be able to tell what the file is.
    if (const std::string damage = io::checkpoint_damage(*it); !damage.empty()) {
      r.notices.push_back("skipping a damaged checkpoint: " + damage);
      set_aside(*it);
      continue;
    }
    io::Checkpoint c;
    try {
      c = io::read_checkpoint(*it);
    } catch (const RunError& e) {
      if (H5Fis_hdf5(it->c_str()) < 0) throw;  // not opened at all: an error, not damage
      r.notices.push_back("skipping a damaged checkpoint: " + std::string(e.what()));
      set_aside(*it);
      continue;
    }
    if (c.format_version != io::kCheckpointFormatVersion || c.code_version != CALDERA_VERSION) {
      throw RunError(*it + ": checkpoint written by caldera " + c.code_version + " (checkpoint format " +
                     std::to_string(c.format_version) + "); this is caldera " + CALDERA_VERSION + " (format " +
                     std::to_string(io::kCheckpointFormatVersion) +
                     "), which cannot continue it. Resume with the build that wrote it, or rerun with --fresh "
                     "to discard the run's checkpoints and start it over");
    }
    if (c.run_id != run_id) {
      throw RunError(*it + ": checkpoint belongs to run " + c.run_id + ", not " + run_id +
                     " (other parameters); refusing to resume from it. Rerun with --fresh to discard it");
    }
    if (c.git_commit != CALDERA_GIT_COMMIT) {
      r.notices.push_back(*it + ": written by commit " + (c.git_commit.empty() ? "(unknown)" : c.git_commit) +
                          ", this build is " + CALDERA_GIT_COMMIT +
                          ": the resumed run need not match an uninterrupted one bit for bit");
    }
    r.path = *it;
    r.checkpoint = std::move(c);
    return r;
  }
  return r;
}

RunResult run_study(const Study& study, const RunOptions& options) {
  RunResult result;
  result.study = study.name;
  result.path = study.path;
  result.parameters = study.params.resolved();

  const auto start = Clock::now();
  Assembled a = assemble(study.params);
  const io::Checkpoint* resume = options.resume;
  std::size_t first_stage = 0;
  stage::StageProgress progress;
  double wall_before = 0.0;
  stage::LoadCurve curve;
  if (resume != nullptr) {
    const std::string what = "checkpoint of run " + resume->run_id;
    std::vector<sph::Body>& bodies = a.sim->bodies();
    if (resume->bodies.size() != bodies.size()) throw RunError(what + ": the scene has other bodies");
    try {
      sph::NeighbourState list;
      list.built = resume->neighbours_built;
      list.last_sort = static_cast<long>(resume->last_sort);
      list.builds = static_cast<long>(resume->list_builds);
      list.ref_x = resume->ref_x;
      list.ref_y = resume->ref_y;
      a.sim->restore(resume->particles, static_cast<long>(resume->step), resume->time, std::move(list));
    } catch (const std::invalid_argument& e) {
      throw RunError(what + ": " + e.what());
    }
    for (std::size_t k = 0; k < bodies.size(); ++k) {
      if (resume->bodies[k].name != bodies[k].name) throw RunError(what + ": the scene has other bodies");
      bodies[k].vx = resume->bodies[k].vx;
      bodies[k].vy = resume->bodies[k].vy;
      bodies[k].fx = resume->bodies[k].fx;
      bodies[k].fy = resume->bodies[k].fy;
    }
    a.sim->numerics().damping = resume->damping;
    for (const io::NamedValue& m : resume->metrics) result.metrics.add(m.name, m.value, m.unit);
    for (const io::NamedValue& v : resume->progress) progress.set(v.name, v.value);
    curve = curve_from_columns(resume->series, what);
    first_stage = static_cast<std::size_t>(resume->stage_index);
    wall_before = resume->wall_seconds;
  }
  std::optional<io::ResultsWriter> writer;
  std::optional<ResultsSnapshots> sink;
  if (!options.results_dir.empty()) {
    if (resume != nullptr) {
      writer.emplace(io::ResultsWriter::reopen(options.results_dir,
                                               static_cast<std::size_t>(resume->snapshots),
                                               a.sim->particles(), result.parameters));
    } else {
      std::vector<std::string> kinds;
      for (const sph::Body& b : a.sim->bodies()) kinds.push_back(b.name);
      writer.emplace(options.results_dir, study.name, result.parameters, kinds);
    }
    sink.emplace(*writer);
  }
  stage::RunContext ctx{
      study.params, a.scene, *a.sim, result.metrics, options.progress, sink ? &*sink : nullptr, std::move(curve)};
  Checkpointer checkpointer(options.checkpoints, ctx, writer ? &*writer : nullptr, wall_before, start);
  ctx.checkpoints = &checkpointer;
  const std::vector<std::unique_ptr<stage::Stage>> stages = make_stages(study.params);
  if (resume != nullptr && (first_stage >= stages.size() || stages[first_stage]->name() != resume->stage)) {
    throw RunError("checkpoint of run " + resume->run_id + ": its stage " + std::to_string(first_stage) + " (" +
                   resume->stage + ") is not this run's");
  }
  for (std::size_t k = 0; k < first_stage; ++k) result.stages.emplace_back(stages[k]->name());
  try {
    for (std::size_t k = first_stage; k < stages.size(); ++k) {
      checkpointer.at_stage(k, std::string(stages[k]->name()));
      ctx.resume = k == first_stage && !progress.empty() ? &progress : nullptr;
      stages[k]->run(ctx);
      ctx.resume = nullptr;
      result.stages.emplace_back(stages[k]->name());
      if (k + 1 < stages.size()) {  // the last stage's end is the results file itself
        checkpointer.at_stage(k + 1, std::string(stages[k + 1]->name()));
        if (!options.checkpoints.directory.empty() || pending_stop_signal() != 0) checkpointer.save({});
      }
    }
  } catch (const RunError& e) {
    // A results file that cannot be marked (a full disk) must not hide why the run stopped.
    try {
      if (writer) writer->fail(load_curve_columns(ctx.curve), e.what());
    } catch (const RunError& also) {
      throw RunError(std::string(e.what()) + "; the results file was not marked failed: " + also.what());
    }
    throw;
  } catch (const Interrupted& e) {
    try {
      if (writer) writer->interrupt(load_curve_columns(ctx.curve), e.what());
    } catch (const RunError& also) {  // still an interruption, with its checkpoint
      throw Interrupted(e.signal(), std::string(e.what()) + "; the results file was not marked interrupted: " +
                                        also.what());
    }
    throw;
  }
  result.curve = std::move(ctx.curve);
  const double attempt = seconds_since(start);
  const double wall = wall_before + attempt;

  const sph::Particles& p = a.sim->particles();
  const double total = static_cast<double>(p.size());
  const double steps = static_cast<double>(a.sim->steps());
  result.metrics.add("particles", static_cast<double>(p.n_soil));
  result.metrics.add("boundary_particles", static_cast<double>(p.size() - p.n_soil));
  result.metrics.add("steps", steps);
  result.metrics.add("threads", static_cast<double>(a.sim->numerics().threads));
  result.metrics.add("wall_seconds", wall, "s");
  result.metrics.add("ns_per_particle_step", steps > 0 ? wall * 1e9 / (steps * total) : 0.0, "ns");
  result.metrics.add("checkpoint.count", checkpointer.count());
  result.metrics.add("checkpoint.seconds", checkpointer.seconds(), "s");
  result.metrics.add("checkpoint.share", attempt > 0.0 ? checkpointer.seconds() / attempt : 0.0);
  if (writer) {
    std::vector<io::NamedValue> metrics;
    for (const stage::Metric& m : result.metrics.all()) metrics.push_back({m.name, m.value, m.unit});
    writer->finish(load_curve_columns(result.curve), metrics);
    result.results_file = writer->path();
  }
  return result;
}

}  // namespace caldera
