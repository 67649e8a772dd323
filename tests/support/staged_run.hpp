#pragma once
// Test helper: a run's stages driven one at a time, as the runner drives them, on a parameter
// set of the test's own. Each stage returns the message of the RunError that stopped it
// (testing::error_of): a test that expects a stage to fail asserts on the message, one that
// expects it to finish compares the message with "", so that a failure shows the guard's words.

#include <string>
#include <utility>
#include <vector>

#include "stage/geostatic.hpp"
#include "stage/lowering.hpp"
#include "study/runner.hpp"
#include "support/error_of.hpp"

namespace caldera::testing {

/// A parameter set assembled into its scene and simulation, and the context the stages share.
/// Neither copied nor moved: the context refers to the members before it.
struct StagedRun {
  explicit StagedRun(ParamSet p, stage::SnapshotSink* sink = nullptr)
      : params(std::move(p)), assembled(assemble(params)), ctx{params,  assembled.scene, *assembled.sim,
                                                               metrics, nullptr,         sink,
                                                               {}} {}
  StagedRun(const StagedRun&) = delete;
  StagedRun& operator=(const StagedRun&) = delete;

  /// Runs the stage; returns the message of the RunError that stopped it, or "".
  std::string geostatic() {
    return error_of([&] { stage::Geostatic().run(ctx); });
  }
  std::string lower() {
    return error_of([&] { stage::Lowering().run(ctx); });
  }

  sph::Simulation& sim() { return *assembled.sim; }
  const std::vector<stage::LoadSample>& samples() const { return ctx.curve.samples; }

  ParamSet params;
  Assembled assembled;
  stage::Metrics metrics;
  stage::RunContext ctx;
};

}  // namespace caldera::testing
