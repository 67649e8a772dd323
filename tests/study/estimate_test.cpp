// The dx error estimate: the curve difference's arithmetic; the resolution series found in a
// catalogue (same physics but for scene.dx, defaults filled in, other studies' runs included,
// failed runs left out); the estimate exact for an error of order 1 and above the true error of
// a faster one; the partner nearest to twice the finest dx.

#include "study/estimate.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "catalog/catalog.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

TEST(CurveDifference, InterpolatesTheCoarseRunOntoTheFineOnesSamplesBothReach) {
  SeriesRun fine, coarse;
  fine.delta = {0.0, 1.0, 2.0, 3.0, 4.0};
  fine.load = {1.0, 1.0, 1.0, 1.0, 1.0};
  coarse.delta = {0.0, 2.0, 3.0};  // reaches 3 only: the fine run's sample at 4 is left out
  coarse.load = {1.0, 3.0, 1.0};   // at 1.0 interpolated to 2.0
  // Differences 0, 1, 2, 0 over the samples 0..3.
  EXPECT_DOUBLE_EQ(curve_difference(fine, coarse), std::sqrt((0.0 + 1.0 + 4.0 + 0.0) / 4.0));
  EXPECT_TRUE(std::isnan(curve_difference(fine, SeriesRun{})));
}

class SeriesCatalog : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory per test: ctest runs the tests of this fixture in parallel processes.
    dir_ = fs::path(::testing::TempDir()) /
           (std::string("caldera_estimate_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    path_ = (dir_ / "c.db").string();
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// A done run whose F/F0 is 1 + 2 dx^1.5 delta/0.02 (its numerics.threads, not physics, differs
  /// from run to run and must not split a series) (an error of order 1.5 whose difference
  /// to another run is exact in closed form), theta and theta_left = 30 + 100 dx (an error of
  /// order 1), theta_velocity = 25 and Fy_final_ratio = 0.5 + 10 dx (a metric without a unit).
  void add(catalog::Catalog& c, const std::string& id, const std::string& study, double dx, double e, bool done,
           const std::string& integrator = "") {
    std::vector<catalog::ParameterRow> params = {{"scene.dx", dx, "real"},
                                                 {"scene.H", 0.2, "real"},
                                                 {"material.E", e, "real"},
                                                 {"numerics.threads", static_cast<std::int64_t>(1 + id[0] % 3), "integer"}};
    if (!integrator.empty()) params.push_back({"numerics.integrator", integrator, "text"});
    c.add_run({id, study, study + ".toml", "runs/" + id, params});
    catalog::Provenance me;
    me.pid = getpid();
    c.claim(id, me, 60);
    if (!done) {
      c.stop(id, "failed", "unstable");
      return;
    }
    std::vector<catalog::LoadRow> curve;
    for (int k = 0; k <= 20; ++k) {
      catalog::LoadRow r;
      r.delta = 0.001 * k;
      r.fy = 100.0 * (1.0 + 2.0 * std::pow(dx, 1.5) * (r.delta / 0.02));
      curve.push_back(r);
    }
    c.finish(id, "",
             {{"F0", 100.0, "N/m"},
              {"theta", 30.0 + 100.0 * dx, "degrees"},
              {"snapshot_1.delta", 0.01, "m"},
              {"snapshot_1.theta", 20.0, "degrees"},
              {"theta_left", 30.0 + 100.0 * dx, "degrees"},
              {"theta_velocity", 25.0, "degrees"},
              {"Fy_final_ratio", 0.5 + 10.0 * dx, ""}},
             curve);
  }

  fs::path dir_;
  std::string path_;
};

TEST_F(SeriesCatalog, FindsTheRunsTheSameButForDxAndEstimatesEach) {
  catalog::Catalog c(path_);
  add(c, "a4", "s", 0.004, 5e6, true);
  add(c, "b2", "other_study", 0.002, 5e6, true);  // another study's run of the same physics counts
  add(c, "c8", "s", 0.008, 5e6, true, "paper");   // the integrator's default, written out: the same physics
  add(c, "d1", "s", 0.001, 5e6, false);           // failed: left out
  add(c, "e4", "s", 0.004, 1e6, true);            // another E: another series
  add(c, "f8", "s", 0.008, 5e6, true, "symplectic");  // another integrator: another series

  std::vector<std::string> found = companions(c, "a4", "scene.dx");
  EXPECT_EQ(found, (std::vector<std::string>{"b2", "c8"}));
  EXPECT_EQ(companions(c, "e4", "scene.dx"), std::vector<std::string>{});
  EXPECT_EQ(companions(c, "a4", "material.E"), std::vector<std::string>{"e4"});

  const std::optional<LimitEstimate> e = estimate_limit(c, "scene.dx", "a4");
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->series.size(), 3u);
  EXPECT_EQ(e->series[0].id, "b2");
  EXPECT_EQ(e->series[2].id, "c8");
  EXPECT_EQ(e->partner, 1u);  // 4 mm, twice the finest 2 mm: the extrapolation's factor is 1
  // The curves differ by 2 (dx_b^1.5 - dx_a^1.5) delta/0.02, whose RMS over the 21 samples of
  // delta/0.02 = k/20 is that times rms_g.
  double s = 0.0;
  for (int k = 0; k <= 20; ++k) s += (k / 20.0) * (k / 20.0);
  const double rms_g = std::sqrt(s / 21.0);
  const double step = 2.0 * (std::pow(0.004, 1.5) - std::pow(0.002, 1.5)) * rms_g;
  EXPECT_NEAR(e->load.vs_first, step, 1e-14);
  EXPECT_NEAR(e->load.first_error, step, 1e-14);
  // Order 1.5 converges faster than the order 1 assumed: the estimate is above the true error.
  const double truth = 2.0 * std::pow(0.004, 1.5) * rms_g;
  EXPECT_GT(e->load.error(), truth);
  EXPECT_LT(e->load.error(), 2.0 * truth);
  // theta = 30 + 100 dx, order 1: the estimate is exact, 100 dx.
  ASSERT_EQ(e->metrics.size(), 3u);
  EXPECT_EQ(e->metrics[0].name, "snapshot_1.theta");
  EXPECT_EQ(e->metrics[0].estimate.error(), 0.0);  // the same at every dx
  EXPECT_EQ(e->metrics[1].name, "theta");
  EXPECT_NEAR(e->metrics[1].estimate.vs_first, 0.2, 1e-12);
  EXPECT_NEAR(e->metrics[1].estimate.error(), 0.4, 1e-12);
  const std::optional<LimitEstimate> coarse = estimate_limit(c, "scene.dx", "c8");
  ASSERT_TRUE(coarse.has_value());
  EXPECT_NEAR(coarse->metrics[1].estimate.error(), 0.8, 1e-12);
  const std::optional<LimitEstimate> fine = estimate_limit(c, "scene.dx", "b2");
  ASSERT_TRUE(fine.has_value());
  EXPECT_EQ(fine->metrics[1].estimate.vs_first, 0.0);
  EXPECT_NEAR(fine->metrics[1].estimate.error(), 0.2, 1e-12);

  EXPECT_FALSE(estimate_limit(c, "scene.dx", "e4").has_value());  // no companion
  EXPECT_FALSE(estimate_limit(c, "scene.dx", "d1").has_value());  // not done
}

TEST_F(SeriesCatalog, ASnapshotIsSetBesideTheOtherRunsSnapshotAtTheSameDisplacement) {
  // The snapshots are not physics: a4 has them at 1 and 2 mm, the finer b2 at 2 mm only, so
  // a4's snapshot_1 meets b2's snapshot_0, and a4's snapshot_0 has nothing to meet.
  catalog::Catalog c(path_);
  const auto done = [&](const std::string& id, double dx, const std::vector<catalog::MetricRow>& snapshots) {
    c.add_run({id, "s", "s.toml", "runs/" + id, {{"scene.dx", dx, "real"}, {"scene.H", 0.2, "real"}}});
    catalog::Provenance me;
    me.pid = getpid();
    c.claim(id, me, 60);
    std::vector<catalog::MetricRow> metrics = {{"F0", 100.0, "N/m"}, {"theta", 30.0, "degrees"}};
    metrics.insert(metrics.end(), snapshots.begin(), snapshots.end());
    c.finish(id, "", metrics, {});
  };
  done("a4", 0.004,
       {{"snapshot_0.delta", 0.001, "m"},
        {"snapshot_0.theta", -0.5, "degrees"},
        {"snapshot_1.delta", 0.002, "m"},
        {"snapshot_1.theta", 10.0, "degrees"}});
  done("b2", 0.002, {{"snapshot_0.delta", 0.002000004, "m"}, {"snapshot_0.theta", 9.5, "degrees"}});
  for (const std::vector<std::string>& names :
       {std::vector<std::string>{}, std::vector<std::string>{"snapshot_1.theta", "snapshot_0.theta"}}) {
    const std::optional<LimitEstimate> e = estimate_limit(c, "scene.dx", "a4", names);
    ASSERT_TRUE(e.has_value());
    std::vector<std::string> got;
    for (const auto& m : e->metrics) got.push_back(m.name);
    const std::vector<std::string> expected = names.empty()
                                                  ? std::vector<std::string>{"snapshot_1.theta", "theta"}
                                                  : std::vector<std::string>{"snapshot_1.theta"};
    EXPECT_EQ(got, expected) << names.size() << " names";
    EXPECT_NEAR(e->metrics[0].estimate.vs_first, 0.5, 1e-12);
    EXPECT_NEAR(e->metrics[0].estimate.first_error, 0.5, 1e-12);  // the partner is a4 itself
  }
  // Asked for one snapshot's theta, the estimate is of that one alone, though the runs hold
  // every snapshot's to meet the other's at one displacement.
  const std::vector<catalog::MetricRow> both = {{"snapshot_0.delta", 0.001, "m"},
                                                {"snapshot_0.theta", 1.0, "degrees"},
                                                {"snapshot_1.delta", 0.002, "m"},
                                                {"snapshot_1.theta", 2.0, "degrees"}};
  c.add_run({"x4", "t", "t.toml", "runs/x4", {{"scene.dx", 0.004, "real"}, {"scene.H", 0.3, "real"}}});
  c.add_run({"y2", "t", "t.toml", "runs/y2", {{"scene.dx", 0.002, "real"}, {"scene.H", 0.3, "real"}}});
  for (const char* id : {"x4", "y2"}) {
    catalog::Provenance me;
    me.pid = getpid();
    c.claim(id, me, 60);
    c.finish(id, "", both, {});
  }
  const std::optional<LimitEstimate> one = estimate_limit(c, "scene.dx", "x4", {"snapshot_1.theta"});
  ASSERT_TRUE(one.has_value());
  ASSERT_EQ(one->metrics.size(), 1u);
  EXPECT_EQ(one->metrics[0].name, "snapshot_1.theta");
  const std::optional<LimitEstimate> fine = estimate_limit(c, "scene.dx", "b2", {"snapshot_0.theta"});
  ASSERT_TRUE(fine.has_value());
  ASSERT_EQ(fine->metrics.size(), 1u);
  EXPECT_EQ(fine->metrics[0].name, "snapshot_0.theta");
  EXPECT_NEAR(fine->metrics[0].estimate.first_error, 0.5, 1e-12);
}

TEST_F(SeriesCatalog, AParameterARunLacksIsTakenAtItsDefaultBothWays) {
  // material.E's default is 1e7: a run catalogued without the row is the same physics as one
  // that wrote it out, whichever of the two asks.
  catalog::Catalog c(path_);
  add(c, "a4", "s", 0.004, 1e7, true);
  c.add_run({"b8", "s", "s.toml", "runs/b8", {{"scene.dx", 0.008, "real"}, {"scene.H", 0.2, "real"}}});
  catalog::Provenance me;
  me.pid = getpid();
  c.claim("b8", me, 60);
  c.finish("b8", "", {{"F0", 100.0, "N/m"}, {"theta", 30.8, "degrees"}}, {});
  EXPECT_EQ(companions(c, "a4", "scene.dx"), std::vector<std::string>{"b8"});
  EXPECT_EQ(companions(c, "b8", "scene.dx"), std::vector<std::string>{"a4"});
  add(c, "c8", "s", 0.008, 5e6, true);  // another E: not of the series
  EXPECT_EQ(companions(c, "c8", "scene.dx"), std::vector<std::string>{});
}

TEST_F(SeriesCatalog, NamedMetricsAreEstimatedInTheirOwnUnitAndUnknownNamesAreFound) {
  catalog::Catalog c(path_);
  add(c, "a4", "s", 0.004, 5e6, true);
  add(c, "b2", "s", 0.002, 5e6, true);
  // By default the run's thetas only (theta, theta_extent, theta_velocity and their snapshot
  // forms): theta_left and Fy_final_ratio are left out.
  const std::optional<LimitEstimate> angles = estimate_limit(c, "scene.dx", "a4");
  ASSERT_TRUE(angles.has_value());
  ASSERT_EQ(angles->metrics.size(), 3u);
  EXPECT_EQ(angles->metrics[0].name, "snapshot_1.theta");
  EXPECT_EQ(angles->metrics[1].name, "theta");
  EXPECT_EQ(angles->metrics[1].unit, "degrees");
  EXPECT_EQ(angles->metrics[2].name, "theta_velocity");
  EXPECT_EQ(angles->metrics[2].estimate.error(), 0.0);
  // Named: those and no others, whatever their unit, by name; a name the runs lack gives nothing.
  const std::optional<LimitEstimate> e =
      estimate_limit(c, "scene.dx", "a4", {"theta_left", "Fy_final_ratio", "theta", "no_such_metric"});
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->metrics.size(), 3u);
  EXPECT_EQ(e->metrics[0].name, "Fy_final_ratio");
  EXPECT_EQ(e->metrics[0].unit, "");
  EXPECT_NEAR(e->metrics[0].estimate.vs_first, 0.02, 1e-12);  // 10 (4 - 2) mm
  EXPECT_NEAR(e->metrics[0].estimate.error(), 0.04, 1e-12);
  EXPECT_EQ(e->metrics[1].name, "theta");
  EXPECT_NEAR(e->metrics[1].estimate.error(), 0.4, 1e-12);
  EXPECT_EQ(e->metrics[2].name, "theta_left");
  EXPECT_EQ(e->metrics[2].unit, "degrees");
  EXPECT_NEAR(e->metrics[2].estimate.error(), 0.4, 1e-12);
  EXPECT_EQ(unknown_metrics(c, {"theta", "no_such_metric", "Fy_final_ratio", "thetaa"}),
            (std::vector<std::string>{"no_such_metric", "thetaa"}));
}

TEST_F(SeriesCatalog, ThePartnerIsTheDxNearestToTwiceTheFinest) {
  catalog::Catalog c(path_);
  for (const double dx : {0.002, 0.0025, 0.005, 0.01}) add(c, "r" + std::to_string(dx), "s", dx, 5e6, true);
  const std::optional<LimitEstimate> e = estimate_limit(c, "scene.dx", "r" + std::to_string(0.0025));
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->series.size(), 4u);
  EXPECT_EQ(e->series[e->partner].value, 0.005);  // 2.5 times against 1.25 and 5 times
  // theta's error of order 1 still comes out exact: 100 dx.
  EXPECT_NEAR(e->metrics[1].estimate.error(), 0.25, 1e-12);
}

TEST_F(SeriesCatalog, AlongTheSpeedTheSlowestRunIsFirstAndALinearRateErrorComesOutExact) {
  catalog::Catalog c(path_);
  // A load that falls in proportion to the trapdoor's speed V, F/F0 = 1 - 0.4 V delta/0.02
  // (V in m/s), and theta = 20 + 30 V: order 1, as the critical-state box's load is past the
  // ramp. The V -> 0 answer is F/F0 = 1 and theta = 20.
  const auto done = [&](const std::string& id, double v, double e = 5e6) {
    const std::vector<catalog::ParameterRow> params = {
        {"scene.dx", 0.004, "real"}, {"stages.lowering.speed", v, "real"}, {"material.E", e, "real"}};
    c.add_run({id, "s", "s.toml", "runs/" + id, params});
    catalog::Provenance me;
    me.pid = getpid();
    c.claim(id, me, 60);
    std::vector<catalog::LoadRow> curve;
    for (int k = 0; k <= 20; ++k) {
      catalog::LoadRow r;
      r.delta = 0.001 * k;
      r.fy = 100.0 * (1.0 - 0.4 * v * r.delta / 0.02);
      curve.push_back(r);
    }
    c.finish(id, "", {{"F0", 100.0, "N/m"}, {"theta", 20.0 + 30.0 * v, "degrees"}}, curve);
  };
  done("v10", 0.1);
  done("v2", 0.025);
  done("v5", 0.05);
  done("v5b", 0.05);            // the same speed again (another build's run): the first by id counts
  done("v0", 0.0);              // no place in a series towards zero (the input check refuses it)
  done("v2stiff", 0.025, 2e7);  // another E: a companion of v2 along material.E only
  double g = 0.0;  // the RMS of delta/0.02 over the 21 samples
  for (int k = 0; k <= 20; ++k) g += (k / 20.0) * (k / 20.0);
  g = std::sqrt(g / 21.0);
  const SeriesIndex speed(c, "stages.lowering.speed");
  for (const auto& [id, v] : {std::pair<std::string, double>{"v2", 0.025}, {"v5", 0.05}, {"v10", 0.1}}) {
    SCOPED_TRACE(id);
    const std::optional<LimitEstimate> e = estimate_limit(c, speed, id);
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->key, "stages.lowering.speed");
    EXPECT_EQ(e->value, v);
    ASSERT_EQ(e->series.size(), 3u);            // v0 left out, v5b not counted beside v5
    EXPECT_EQ(e->series[0].id, "v2");           // the slowest first
    EXPECT_EQ(e->series[e->partner].id, "v5");  // twice its speed
    // An error linear in V is extrapolated exactly: 0.4 V g for the curve, 30 V for theta.
    EXPECT_NEAR(e->load.error(), 0.4 * v * g, 1e-13);
    ASSERT_EQ(e->metrics.size(), 1u);
    EXPECT_NEAR(e->metrics[0].estimate.error(), 30.0 * v, 1e-12);
  }
  // The dx series of these runs has one value, and E is not a limit the estimate extrapolates to,
  // though v2 has a companion along it.
  EXPECT_FALSE(estimate_limit(c, "scene.dx", "v2").has_value());
  EXPECT_EQ(companions(c, "v2", "material.E"), std::vector<std::string>{"v2stiff"});
  EXPECT_FALSE(estimate_limit(c, "material.E", "v2").has_value());
  EXPECT_FALSE(estimate_limit(c, speed, "v0").has_value());  // a speed of zero has no series
}

TEST_F(SeriesCatalog, AShortcutIsMeasuredAgainstTheRunTheSameButForItsKeyAtTheReference) {
  catalog::Catalog c(path_);
  // Runs of one scene: F/F0 = 1 + s delta/0.02 and theta = t, in a full and a half box, at two
  // CFL coefficients, two speeds and two E.
  const auto done = [&](const std::string& id, std::vector<catalog::ParameterRow> params, double s,
                        double t) {
    params.push_back({"scene.dx", 0.004, "real"});
    c.add_run({id, "s", "s.toml", "runs/" + id, params});
    catalog::Provenance me;
    me.pid = getpid();
    c.claim(id, me, 60);
    std::vector<catalog::LoadRow> curve;
    for (int k = 0; k <= 20; ++k) {
      catalog::LoadRow r;
      r.delta = 0.001 * k;
      r.fy = 100.0 * (1.0 + s * r.delta / 0.02);
      curve.push_back(r);
    }
    c.finish(id, "",
             {{"F0", 100.0, "N/m"},
              {"theta", t, "degrees"},
              {"snapshot_0.delta", 0.01, "m"},
              {"snapshot_0.theta", t + 1.0, "degrees"}},
             curve);
  };
  done("full", {{"scene.symmetry", std::string("full"), "text"}}, 0.0, 20.0);
  done("half", {{"scene.symmetry", std::string("half"), "text"}}, 0.01, 20.5);
  done("cfl1", {{"numerics.cfl", 0.1, "real"}, {"scene.H", 0.3, "real"}}, 0.0, 10.0);
  done("cfl5", {{"numerics.cfl", 0.5, "real"}, {"scene.H", 0.3, "real"}}, 0.02, 11.0);
  done("cfl9", {{"numerics.cfl", 0.9, "real"}, {"scene.H", 0.3, "real"}}, 0.04, 13.0);
  done("soft", {{"material.E", 1e6, "real"}, {"scene.H", 0.4, "real"}}, 0.03, 5.0);
  done("stiff", {{"material.E", 1e8, "real"}, {"scene.H", 0.4, "real"}}, 0.0, 4.0);

  double g = 0.0;  // the RMS of delta/0.02 over the 21 samples
  for (int k = 0; k <= 20; ++k) g += (k / 20.0) * (k / 20.0);
  g = std::sqrt(g / 21.0);

  const SeriesIndex symmetry(c, "scene.symmetry");
  const std::optional<ShortcutEstimate> half = estimate_shortcut(c, symmetry, "half");
  ASSERT_TRUE(half.has_value());
  EXPECT_EQ(half->reference, "full");
  EXPECT_EQ(std::get<std::string>(half->reference_value), "full");
  EXPECT_NEAR(half->load, 0.01 * g, 1e-14);
  ASSERT_EQ(half->metrics.size(), 2u);  // the default angles the reference has too
  EXPECT_EQ(half->metrics[0].name, "snapshot_0.theta");
  EXPECT_NEAR(half->metrics[0].difference, 0.5, 1e-12);
  EXPECT_EQ(half->metrics[1].name, "theta");
  EXPECT_NEAR(half->metrics[1].difference, 0.5, 1e-12);
  EXPECT_FALSE(estimate_shortcut(c, symmetry, "full").has_value());  // the reference itself

  // The CFL coefficient's reference is the smallest; E's the stiffest.
  const SeriesIndex cfl(c, "numerics.cfl");
  const std::optional<ShortcutEstimate> big = estimate_shortcut(c, cfl, "cfl9", {"theta"});
  ASSERT_TRUE(big.has_value());
  EXPECT_EQ(big->reference, "cfl1");
  EXPECT_NEAR(big->load, 0.04 * g, 1e-14);
  ASSERT_EQ(big->metrics.size(), 1u);
  EXPECT_NEAR(big->metrics[0].difference, 3.0, 1e-12);
  ASSERT_TRUE(estimate_shortcut(c, cfl, "cfl5").has_value());
  EXPECT_EQ(estimate_shortcut(c, cfl, "cfl5")->reference, "cfl1");
  EXPECT_FALSE(estimate_shortcut(c, cfl, "cfl1").has_value());
  const SeriesIndex stiffness(c, "material.E");
  ASSERT_TRUE(estimate_shortcut(c, stiffness, "soft").has_value());
  EXPECT_EQ(estimate_shortcut(c, stiffness, "soft")->reference, "stiff");
  EXPECT_NEAR(estimate_shortcut(c, stiffness, "soft")->metrics[1].difference, 1.0, 1e-12);
  EXPECT_FALSE(estimate_shortcut(c, stiffness, "stiff").has_value());
  // A run alone in its key has no reference; a key that is no shortcut has no estimate.
  EXPECT_FALSE(estimate_shortcut(c, SeriesIndex(c, "stages.lowering.speed"), "half").has_value());
  EXPECT_FALSE(estimate_shortcut(c, SeriesIndex(c, "scene.H"), "cfl9").has_value());
}

}  // namespace
}  // namespace caldera
