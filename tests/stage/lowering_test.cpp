// The lowering stage on a small box of sand: the load curve is sampled at fixed increments of
// displacement, the trapdoor ends exactly where the displacement says, snapshots come at the
// displacements asked for, and a run that blows up during the lowering fails with the guard's
// message instead of numbers.

#include "stage/lowering.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "support/small_box.hpp"
#include "support/staged_run.hpp"

namespace caldera {
namespace {

ParamSet small_box() {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  testing::set_small_box(p);
  p.set("stages.lowering.delta_max", 0.002, o);
  p.set("stages.lowering.ramp", 0.0003, o);
  p.set("stages.lowering.record_every", 0.0001, o);
  p.set("numerics.threads", std::int64_t{1}, o);
  return p;
}

class RecordingSink final : public stage::SnapshotSink {
 public:
  void snapshot(const stage::SnapshotInfo& info, const sph::Particles& p, const std::vector<double>& eps,
                const std::vector<double>& spin, const std::vector<double>& viscous) override {
    infos.push_back(info);
    EXPECT_EQ(eps.size(), p.n_soil);
    EXPECT_EQ(spin.size(), p.size());
    EXPECT_EQ(viscous.size(), p.size());
    double largest = 0.0;
    for (std::size_t i = 0; i < viscous.size(); ++i) {
      EXPECT_GE(viscous[i], 0.0) << i;
      if (!p.is_soil(i)) {
        EXPECT_EQ(viscous[i], 0.0) << i;
      }
      largest = std::max(largest, viscous[i]);
    }
    viscous_largest.push_back(largest);
  }
  std::vector<stage::SnapshotInfo> infos;
  std::vector<double> viscous_largest;
};

TEST(Lowering, SamplesTheLoadCurveAtFixedIncrements) {
  ParamSet p = small_box();
  p.set("output.snapshots", RealList{0.0015, 0.0005, 0.01}, {"test", 0});
  RecordingSink sink;
  testing::StagedRun run(p, &sink);
  ASSERT_EQ(run.geostatic(), "");
  // The trapdoor's dummy particles, by identity, before the lowering.
  std::vector<double> y0(run.sim().particles().size());
  for (std::size_t i = 0; i < run.sim().particles().size(); ++i)
    y0[run.sim().particles().id[i]] = run.sim().particles().y[i];
  ASSERT_EQ(run.lower(), "");

  const stage::Metrics& m = run.metrics;
  const auto& samples = run.samples();
  ASSERT_EQ(samples.size(), 20u);
  const double dt = run.sim().numerics().dt;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    // Sample k closes the interval ending at (k + 1) record_every, within one step's travel.
    EXPECT_GE(samples[k].delta, 0.0001 * static_cast<double>(k + 1) * (1 - 1e-12)) << k;
    EXPECT_LT(samples[k].delta, 0.0001 * static_cast<double>(k + 1) + 0.02 * dt) << k;
    EXPECT_GT(samples[k].fy, 0.0) << k;
    if (k > 0) {
      EXPECT_GT(samples[k].step, samples[k - 1].step);
    }
  }
  const double delta = samples.back().delta;
  // The trapdoor went down by exactly the recorded displacement.
  const sph::Particles& q = run.sim().particles();
  for (std::size_t i = q.n_soil; i < q.size(); ++i) {
    if (q.body[i] == run.assembled.scene.trapdoor) {
      ASSERT_NEAR(q.y[i] - y0[q.id[i]], -delta, 1e-12);
    }
  }
  // The work the trapdoor took out is the integral of F_y d delta. At constant speed an interval's
  // time mean of F_y is its displacement mean, so past the ramp (0.3 mm) the samples integrate
  // the work exactly, up to the one step by which each interval's ends miss the nominal values.
  std::size_t first = 0;
  while (samples[first].delta < 0.0004) ++first;
  double integral = 0.0;
  for (std::size_t k = first + 1; k < samples.size(); ++k) {
    integral += samples[k].fy * (samples[k].delta - samples[k - 1].delta);
  }
  EXPECT_NEAR((samples.back().work_trapdoor - samples[first].work_trapdoor) / integral, 1.0, 0.01);
  EXPECT_GT(samples.back().work_gravity, 0.0);
  // The viscous work so far, in every sample: it only grows, and the last is the metric's.
  for (std::size_t k = 1; k < samples.size(); ++k)
    EXPECT_GE(samples[k].work_viscous, samples[k - 1].work_viscous) << k;
  EXPECT_GE(samples.front().work_viscous, 0.0);
  EXPECT_EQ(samples.back().work_viscous, m.at("lowering.viscous_work"));
  // The load falls as the trapdoor opens.
  EXPECT_LT(samples.back().fy, m.at("F0"));

  // Snapshots at 0.5 and 1.5 mm (sorted; 10 mm is beyond delta_max) and the final state.
  ASSERT_EQ(sink.infos.size(), 3u);
  EXPECT_GE(sink.infos[0].delta, 0.0005);
  EXPECT_LT(sink.infos[0].delta, 0.0005 + 0.02 * dt);
  EXPECT_GE(sink.infos[1].delta, 0.0015);
  EXPECT_EQ(sink.infos[2].delta, delta);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(sink.infos[static_cast<std::size_t>(k)].index, k);
  for (const double largest : sink.viscous_largest) EXPECT_GT(largest, 0.0);
  EXPECT_EQ(m.at("snapshot_2.theta"), sink.infos[2].bands[2].value);
  EXPECT_EQ(m.at("lowering.steps"), static_cast<double>(samples.back().step) - m.at("geostatic.steps"));
}

TEST(Lowering, ABlowUpDuringTheLoweringIsCaughtByTheGuards) {
  testing::StagedRun run(small_box());
  ASSERT_EQ(run.geostatic(), "");
  run.sim().numerics().dt *= 25.0;  // CFL 2.5: unstable
  const std::string msg = run.lower();
  ASSERT_NE(msg, "") << "the unstable lowering finished";
  EXPECT_NE(msg.find("delta = "), std::string::npos) << msg;
  EXPECT_NE(msg.find("failed the '"), std::string::npos) << msg;
  EXPECT_NE(msg.find("the run is unstable"), std::string::npos) << msg;
  EXPECT_THROW(run.metrics.at("Fy_min"), std::out_of_range);
}

TEST(Lowering, ACohesiveSoilThatPullsTheTrapdoorUpFailsTheRun) {
  // c = 1 kPa against rho g H = 0.88 kPa: the soil above the trapdoor holds together, and the
  // bonded dummy particles drag it down with them, so that F_y falls below zero by 0.2 mm.
  ParamSet p = small_box();
  p.set("material.c", 1000.0, {"test", 0});
  testing::StagedRun run(p);
  ASSERT_EQ(run.geostatic(), "");
  const std::string msg = run.lower();
  ASSERT_NE(msg, "") << "the trapdoor in tension went unnoticed";
  EXPECT_NE(msg.find("failed the 'trapdoor in tension' check: F_y = -"), std::string::npos) << msg;
  EXPECT_NE(msg.find(" N/m ("), std::string::npos) << msg;
  // Every sample before the failing one pushed the trapdoor down; the failing one is the first
  // below zero.
  const auto& samples = run.samples();
  ASSERT_FALSE(samples.empty());
  for (std::size_t k = 0; k + 1 < samples.size(); ++k) EXPECT_GE(samples[k].fy, 0.0) << k;
  EXPECT_LT(samples.back().fy, 0.0);
  EXPECT_THROW(run.metrics.at("Fy_min"), std::out_of_range);
}

TEST(Lowering, WithAContactThatOpensInTensionTheCohesiveSoilHangsOverTheTrapdoor) {
  // The soil of the test above with scene.contact = "separating": the trapdoor leaves the soil
  // instead of pulling it down, so the run goes on to the end with every sample at or above
  // zero, and the block over the trapdoor, which c holds against its weight (c > rho g B / 2 =
  // 0.35 kPa), leaves the trapdoor nearly unloaded.
  ParamSet p = small_box();
  p.set("material.c", 1000.0, {"test", 0});
  p.set("scene.contact", std::string("separating"), {"test", 0});
  testing::StagedRun run(p);
  ASSERT_EQ(run.geostatic(), "");
  ASSERT_EQ(run.lower(), "");
  ASSERT_FALSE(run.samples().empty());
  EXPECT_NEAR(run.samples().back().delta, 0.002, 1e-6);
  for (const stage::LoadSample& s : run.samples()) EXPECT_GE(s.fy, 0.0) << s.delta;
  EXPECT_LT(run.samples().back().fy, 0.02 * run.metrics.at("F0"));
}

TEST(Lowering, WhereNothingPullsTheOpeningContactBarelyMovesTheLoad) {
  // Without cohesion the soil presses on the trapdoor throughout; a dummy particle opens only
  // now and then, where a particle's own stress pulls (at the trapdoor's edges): the load
  // curve stays within 0.5 % of F0 of the bonded one's.
  std::vector<stage::LoadSample> curves[2];
  double f0 = 0.0;
  for (int k = 0; k < 2; ++k) {
    ParamSet p = small_box();
    if (k == 1) p.set("scene.contact", std::string("separating"), {"test", 0});
    testing::StagedRun run(p);
    ASSERT_EQ(run.geostatic(), "");
    ASSERT_EQ(run.lower(), "");
    curves[k] = run.samples();
    f0 = run.metrics.at("F0");
  }
  ASSERT_EQ(curves[0].size(), curves[1].size());
  double largest = 0.0;
  for (std::size_t k = 0; k < curves[0].size(); ++k)
    largest = std::max(largest, std::abs(curves[1][k].fy - curves[0][k].fy) / f0);
  EXPECT_LT(largest, 0.005);
}

TEST(Lowering, ASoundRunCreatesNoEnergy) {
  // Gravity's work and the stored elastic energy go into plastic work, kinetic energy and the
  // viscosity's work: the energy created is a small fraction of what is in play (the time
  // step's own error), far below the check's limit.
  testing::StagedRun run(small_box());
  ASSERT_EQ(run.geostatic(), "");
  ASSERT_EQ(run.lower(), "");
  EXPECT_LT(run.metrics.at("lowering.energy_created_max"), 0.05);
  EXPECT_GT(run.metrics.at("lowering.energy_created_max"), -1.0);
}

ParamSet hanging_block(const std::string& integrator) {
  // The material stability map's box (workflows/stability_material_separating.toml) with
  // c = 20 kPa at E = 1 MPa: the block hangs, held by its cohesion, the contact open under it.
  ParamSet p;
  const ParamOrigin o{"test", 0};
  p.set("scene.L", 0.3, o);
  p.set("scene.H", 0.1, o);
  p.set("scene.B", 0.1, o);
  p.set("scene.dx", 0.005, o);
  p.set("scene.contact", std::string("separating"), o);
  p.set("material.model", std::string("drucker-prager"), o);
  p.set("material.E", 1e6, o);
  p.set("material.c", 20000.0, o);
  p.set("material.phi0", 49.0, o);
  p.set("material.psi0", 30.0, o);
  p.set("material.softening", true, o);
  p.set("material.phir", 15.0, o);
  p.set("stages.lowering.speed", 0.025, o);
  p.set("stages.lowering.delta_max", 0.01, o);
  p.set("numerics.threads", std::int64_t{1}, o);
  p.set("numerics.integrator", integrator, o);
  return p;
}

TEST(Lowering, ACohesiveBlockHangingOverAnOpenTrapdoorThatCreatesEnergyFailsTheEnergyCheck) {
  // With the paper's step, from delta = 4 mm the block's kinetic energy and the viscosity's
  // work grow from nothing, at speeds below the speed check's limit.
  testing::StagedRun run(hanging_block("paper"));
  ASSERT_EQ(run.geostatic(), "");
  const std::string msg = run.lower();
  ASSERT_NE(msg, "") << "the energy created went unnoticed";
  EXPECT_NE(msg.find("failed the 'energy' check"), std::string::npos) << msg;
  EXPECT_NE(msg.find(" J/m more than the energy it started the lowering with"), std::string::npos) << msg;
  ASSERT_FALSE(run.samples().empty());
  const double delta = run.samples().back().delta;
  EXPECT_GT(delta, 0.004);
  EXPECT_LT(delta, 0.01);
  for (const stage::LoadSample& s : run.samples()) EXPECT_GE(s.fy, 0.0) << s.delta;
}

TEST(Lowering, TheSymplecticStepHangsTheSameBlockWithoutCreatingEnergy) {
  // The symplectic step does not let elastic waves grow, and opens a pulling contact before its
  // kinematics, so that the particle is out of both of its sweeps: the block hangs to the end.
  testing::StagedRun run(hanging_block("symplectic"));
  ASSERT_EQ(run.geostatic(), "");
  ASSERT_EQ(run.lower(), "");
  EXPECT_NEAR(run.samples().back().delta, 0.01, 1e-6);
  EXPECT_LT(run.metrics.at("lowering.energy_created_max"), 0.05);
  EXPECT_LT(run.samples().back().fy, 0.01 * run.metrics.at("F0"));
  for (const stage::LoadSample& s : run.samples()) EXPECT_GE(s.fy, 0.0) << s.delta;
}

TEST(Lowering, AResumedCurveThatHeldTensionAlreadyFailsAtOnce) {
  // A checkpoint of a build without the check may carry a sample below zero: the resumed lowering
  // fails on it before taking a step, as the run that wrote it would have.
  stage::StageProgress progress;
  for (const char* key : {"pe0", "delta", "t", "work", "fy_sum", "kinetic_ratio_max", "interval_steps",
                          "steps", "next_record", "next_snapshot", "snapshot_index"})
    progress.set(key, 0.0);
  progress.set("delta", 0.0002);
  progress.set("next_record", 3.0);
  testing::StagedRun run(small_box());
  ASSERT_EQ(run.geostatic(), "");
  run.ctx.resume = &progress;
  run.ctx.curve.samples = {{.delta = 0.0001, .fy = 5.0}, {.delta = 0.0002, .fy = -0.5}};
  const long steps = run.sim().steps();
  const std::string msg = run.lower();
  ASSERT_NE(msg, "") << "the restored sample below zero went unnoticed";
  EXPECT_NE(msg.find("failed the 'trapdoor in tension' check: F_y = -0.5 N/m"), std::string::npos) << msg;
  EXPECT_EQ(run.sim().steps(), steps);
}

TEST(Lowering, ReportsTheArtificialViscositysWork) {
  // The viscous work (sph::viscous_power, sampled every few steps) over what gravity released:
  // about proportional to alpha, as Monaghan's term is at one flow.
  const auto lower = [](double alpha) {
    ParamSet p = small_box();
    p.set("numerics.alpha_visc", alpha, {"test", 0});
    testing::StagedRun run(p);
    EXPECT_EQ(run.geostatic(), "");
    EXPECT_EQ(run.lower(), "");
    const stage::Metrics& m = run.metrics;
    EXPECT_DOUBLE_EQ(m.at("lowering.viscous_work_ratio"),
                     m.at("lowering.viscous_work") / run.samples().back().work_gravity);
    return m.at("lowering.viscous_work_ratio");
  };
  const double r04 = lower(0.4), r1 = lower(1.0);
  EXPECT_GT(r04, 0.001);
  EXPECT_LT(r04, 0.1);
  EXPECT_NEAR(r1 / r04, 2.5, 0.5);
}

TEST(Lowering, AStageResumedWithoutItsViscousWorkReportsNone) {
  // A checkpoint of a build that did not sample the viscous work cannot say how much was done
  // before it: the resumed stage reports no viscous work rather than a part of it.
  for (const bool known : {false, true}) {
    testing::StagedRun run(small_box());
    ASSERT_EQ(run.geostatic(), "");
    stage::StageProgress progress;
    for (const char* key : {"delta", "t", "work", "fy_sum", "kinetic_ratio_max", "interval_steps", "steps",
                            "next_record", "next_snapshot", "snapshot_index"})
      progress.set(key, 0.0);
    progress.set("pe0", std::numeric_limits<double>::max());  // only the viscous metrics are read here
    progress.set("next_record", 1.0);
    if (known) progress.set("work_viscous", 0.0);
    run.ctx.resume = &progress;
    ASSERT_EQ(run.lower(), "");
    const stage::Metrics& m = run.metrics;
    const auto has = [&](const char* name) {
      return std::any_of(m.all().begin(), m.all().end(),
                         [&](const stage::Metric& x) { return x.name == name; });
    };
    EXPECT_EQ(has("lowering.viscous_work"), known);
    EXPECT_EQ(has("lowering.viscous_work_ratio"), known);
  }
}

}  // namespace
}  // namespace caldera
