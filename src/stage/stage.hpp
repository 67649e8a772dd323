#pragma once
// A stage advances a simulation (geostatic initialisation, trapdoor lowering, ...) and reports
// progress and named metrics. Stages know nothing of files or terminals.

#include <string>
#include <string_view>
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

struct RunContext {
  const ParamSet& params;
  const scene::Scene& scene;  ///< geometry; its particles now live in `sim`
  sph::Simulation& sim;
  Metrics& metrics;
  ProgressSink* progress = nullptr;  ///< may be null
};

/// F_y: the vertical force the soil exerts on the trapdoor per unit thickness (N/m), positive
/// when the soil pushes the trapdoor down, as measured in the simulation's last step.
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
