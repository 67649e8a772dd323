// The geostatic stage on a coarse box: sigma_yy = -rho g depth within 1 %, the load on the
// closed trapdoor F0 = rho g H B within 1 %, and K0 within 3 % of its target.

#include "stage/geostatic.hpp"

#include <gtest/gtest.h>

#include "support/staged_run.hpp"

namespace caldera {
namespace {

ParamSet coarse_box() {
  ParamSet p;
  const ParamOrigin o{"test", 0};
  p.set("scene.L", 0.3, o);
  p.set("scene.H", 0.1, o);
  p.set("scene.B", 0.1, o);
  p.set("scene.dx", 0.005, o);
  return p;
}

stage::Metrics run_geostatic(const ParamSet& params) {
  testing::StagedRun run(params);
  EXPECT_EQ(run.geostatic(), "");
  return run.metrics;
}

void expect_geostatic(const stage::Metrics& m, double K0) {
  EXPECT_LE(m.at("geostatic.sigma_yy_error"), 0.01);
  EXPECT_NEAR(m.at("F0") / m.at("F0_expected"), 1.0, 0.01);
  EXPECT_NEAR(m.at("geostatic.K0") / K0, 1.0, 0.03);
  EXPECT_DOUBLE_EQ(m.at("geostatic.K0_target"), K0);
  EXPECT_LT(m.at("geostatic.kinetic_ratio"), 1e-6);
  EXPECT_GT(m.at("geostatic.steps"), 0.0);
}

TEST(Geostatic, ExpectedLoadIsRhoGHB) {
  const stage::Metrics m = run_geostatic(coarse_box());
  EXPECT_DOUBLE_EQ(m.at("F0_expected"), 1800.0 * 9.81 * 0.1 * 0.1);
}

TEST(Geostatic, K0StartNoSlip) { expect_geostatic(run_geostatic(coarse_box()), 0.3 / 0.7); }

TEST(Geostatic, PrescribedK0FreeSlip) {
  ParamSet p = coarse_box();
  p.set("stages.geostatic.K0", 0.6, {"test", 0});
  p.set("scene.wall", std::string("free-slip"), {"test", 0});
  expect_geostatic(run_geostatic(p), 0.6);
}

// Elastic gravity loading against frictionless walls: laterally confined, so K0 = nu/(1 - nu).
TEST(Geostatic, GravityLoadingFreeSlip) {
  for (const double nu : {0.2, 0.3}) {
    ParamSet p = coarse_box();
    p.set("stages.geostatic.init", std::string("gravity"), {"test", 0});
    p.set("scene.wall", std::string("free-slip"), {"test", 0});
    p.set("material.nu", nu, {"test", 0});
    SCOPED_TRACE(nu);
    expect_geostatic(run_geostatic(p), nu / (1.0 - nu));
  }
}

TEST(Geostatic, NotConvergingIsAnError) {
  ParamSet p = coarse_box();
  p.set("stages.geostatic.init", std::string("gravity"), {"test", 0});
  p.set("stages.geostatic.max_steps", std::int64_t{50}, {"test", 0});
  testing::StagedRun run(p);
  const std::string what = run.geostatic();
  EXPECT_NE(what.find("geostatic stage did not converge in 50 steps"), std::string::npos) << what;
}

// A time step twenty times the default blows the run up; the guards stop it with the step,
// time and particle, before any metric exists.
TEST(Geostatic, UnstableRunIsCaughtByTheGuards) {
  ParamSet p = coarse_box();
  p.set("numerics.cfl", 2.0, {"test", 0});
  p.set("stages.geostatic.init", std::string("gravity"), {"test", 0});
  testing::StagedRun run(p);
  const std::string what = run.geostatic();
  ASSERT_NE(what, "") << "expected a RunError";
  EXPECT_EQ(what.rfind("step ", 0), 0u) << what;
  EXPECT_NE(what.find("failed the '"), std::string::npos) << what;
  EXPECT_NE(what.find("particle "), std::string::npos) << what;
  EXPECT_TRUE(run.metrics.all().empty());
}

}  // namespace
}  // namespace caldera
