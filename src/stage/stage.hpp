#pragma once
// A stage advances a simulation (geostatic initialisation, trapdoor lowering, ...) and reports
// progress and named metrics. Stages know nothing of files or terminals.

#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/params.hpp"
#include "scene/scene.hpp"
#include "sph/simulation.hpp"

namespace caldera::stage {

struct Metric {
  std::string name;
  double value = 0.0;
  std::string unit;  ///< "" when dimensionless
};

/// Named metrics in the order they were reported.
class Metrics {
 public:
  void add(std::string name, double value, std::string unit = "");
  const std::vector<Metric>& all() const { return items_; }
  /// The value of `name`; throws std::out_of_range when absent.
  double at(std::string_view name) const;

 private:
  std::vector<Metric> items_;
};

struct ProgressInfo {
  std::string_view stage;
  long step = 0;
  double delta = 0.0;    ///< trapdoor displacement (m)
  double fy = 0.0;       ///< trapdoor load F_y (N/m)
  double fraction = -1;  ///< share of the stage done, in [0, 1]; negative when unknown
  std::string detail;    ///< stage-specific, e.g. "KE/Ee 3.1e-05 (target 1e-06)"
};

class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  virtual void update(const ProgressInfo& info) = 0;
};

/// One sample of the load curve: the means over one `record_every` interval of displacement.
struct LoadSample {
  double delta = 0.0;          ///< trapdoor displacement at the end of the interval (m)
  double fy = 0.0;             ///< mean F_y over the interval (N/m)
  double kinetic = 0.0;        ///< kinetic energy of the soil at the end of the interval (J/m)
  double work_trapdoor = 0.0;  ///< integral of F_y d delta so far: energy the trapdoor took out (J/m)
  double work_gravity = 0.0;   ///< potential energy the soil has released so far (J/m)
  double time = 0.0;           ///< time since the lowering began (s)
  long step = 0;               ///< simulation step
  /// Work of the artificial viscosity so far (J/m; sampled, sph::viscous_power); NaN where
  /// unknown (a lowering resumed from a checkpoint that did not keep it).
  double work_viscous = std::numeric_limits<double>::quiet_NaN();
};

/// The F_y(delta) series of the lowering stage.
struct LoadCurve {
  std::vector<LoadSample> samples;
};

/// What a field snapshot records besides the particles.
struct SnapshotInfo {
  int index = 0;       ///< 0, 1, ... in the order written
  double delta = 0.0;  ///< trapdoor displacement (m)
  double time = 0.0;   ///< simulation time (s)
  long step = 0;
  double fy = 0.0;            ///< F_y in the last step (N/m)
  double door_speed = 0.0;    ///< the trapdoor's speed in the last step (m/s)
  std::vector<Metric> bands;  ///< theta_left, ... of this state
};

/// Receives field snapshots (the results file, in a run); stages call it, never files.
class SnapshotSink {
 public:
  virtual ~SnapshotSink() = default;
  /// `shear_strain` holds eps_s of each soil particle; `spin` omega_xy of each particle in the
  /// last step (1/s); `viscous` the power the artificial viscosity dissipated in the last step
  /// per unit volume, of each particle (W/m^3; sph::viscous_power, 0 for boundary particles).
  virtual void snapshot(const SnapshotInfo& info, const sph::Particles& particles,
                        const std::vector<double>& shear_strain, const std::vector<double>& spin,
                        const std::vector<double>& viscous) = 0;
};

/// A stage's own progress at a point it can continue from: named values (loop counters, sums)
/// in a fixed order. Empty means "at the start of the stage".
class StageProgress {
 public:
  void set(std::string name, double value);
  /// The value of `name`; throws RunError naming it when absent (a checkpoint of another stage).
  double get(std::string_view name) const;
  bool has(std::string_view name) const;
  bool empty() const { return values_.empty(); }
  const std::vector<std::pair<std::string, double>>& values() const { return values_; }

 private:
  std::vector<std::pair<std::string, double>> values_;
};

/// Lets a stage checkpoint itself. After each step, at a point it can continue from, a stage
/// asks due() and, when true, hands its progress to save(). save() may throw Interrupted after
/// saving (a signal asked the run to stop). The simulation, metrics and load curve are saved by
/// the hook from the RunContext; the stage supplies only what lives in its own loop.
class CheckpointHook {
 public:
  virtual ~CheckpointHook() = default;
  virtual bool due() = 0;
  virtual void save(const StageProgress& progress) = 0;
};

struct RunContext {
  const ParamSet& params;
  const scene::Scene& scene;  ///< geometry; its particles now live in `sim`
  sph::Simulation& sim;
  Metrics& metrics;
  ProgressSink* progress = nullptr;   ///< may be null
  SnapshotSink* snapshots = nullptr;  ///< may be null
  LoadCurve curve;                    ///< filled by the lowering stage
  CheckpointHook* checkpoints = nullptr;  ///< may be null
  /// Where the stage about to run continues from; null or empty: from its start.
  const StageProgress* resume = nullptr;
};

/// The lowering ramp's displacement: stages.lowering.ramp, or by default the larger of
/// delta_max/100 and pi V^2 / (0.4 g), where the ramp's peak acceleration is g/10.
double lowering_ramp(const ParamSet& params);
/// The load curve's sampling interval: stages.lowering.record_every, or delta_max/400.
double lowering_record_every(const ParamSet& params);

/// F_y: the vertical force the soil exerts on the trapdoor per unit thickness (N/m), positive
/// when the soil pushes the trapdoor down, as measured in the simulation's last step; for the
/// whole trapdoor, of which a half box (scene.symmetry = "half") carries half.
double trapdoor_load(const RunContext& ctx);

/// Checks the run-time guards (sph/guards.hpp) for the scene and throws RunError naming the
/// step, time, trapdoor displacement, particle and check when one fails. `speed` is the
/// loading speed (m/s): the speed limit is 10 times it plus twice the free-fall speed over
/// the box, sqrt(2 g (H + delta_max)).
void enforce_guards(const RunContext& ctx, double delta, double speed);

class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::string_view name() const = 0;
  virtual void run(RunContext& ctx) = 0;
};

}  // namespace caldera::stage
