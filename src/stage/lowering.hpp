#pragma once
// Trapdoor lowering: the trapdoor's dummy particles move down at stages.lowering.speed V,
// ramped from rest as v(t) = V (1 - cos(pi t / t_r)) / 2 for t < t_r, where t_r = 2 ramp / V
// makes the ramp cover `stages.lowering.ramp` of displacement, until delta reaches
// stages.lowering.delta_max. Every record_every of displacement it records one LoadSample: the
// mean F_y over the interval (F_y of single steps carries the particle noise of SPH), the kinetic
// energy, the work the trapdoor took out of the soil and the potential energy gravity released,
// so a user can judge whether the loading was quasi-static. At each displacement of
// output.snapshots, and at the end, it measures the shear bands and hands a snapshot to the
// context's sink.

#include "stage/stage.hpp"

namespace caldera::stage {

class Lowering final : public Stage {
 public:
  std::string_view name() const override { return "lowering"; }
  /// Fills ctx.curve; adds lowering.steps, lowering.kinetic_ratio_max (the largest kinetic
  /// energy over F0 delta after the ramp), lowering.viscous_work and viscous_work_ratio (the
  /// artificial viscosity's work, and that over the potential energy gravity released) and,
  /// per snapshot k, snapshot_k.delta and its theta metrics. Throws RunError when a guard fails.
  void run(RunContext& ctx) override;
};

}  // namespace caldera::stage
