// Setting a rerun beside its catalogued run (study/verify.hpp): equal values pass bit for bit,
// any other value, a missing one or a length that differs is found and located, and what a run
// cost (wall time, threads, checkpoints) is left out.

#include "study/verify.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace caldera {
namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<catalog::MetricRow> some_metrics() {
  return {{"F0", 176.5, "N/m"},
          {"theta", 29.000000000000004, "degrees"},
          {"theta_velocity", kNaN, "degrees"},
          {"wall_seconds", 12.0, "s"},
          {"threads", 2.0, ""},
          {"checkpoint.count", 3.0, ""}};
}

TEST(VerifyTest, TheSameMetricsAreIdenticalWhateverTheyCost) {
  std::vector<catalog::MetricRow> now = some_metrics();
  now[3].value = 15.5;  // another machine's wall time
  now[4].value = 1.0;   // on one thread
  now[5].value = 0.0;
  now[2].value = -kNaN;  // a NaN with other bits: the catalogue keeps none of them
  std::vector<catalog::MetricRow> catalogued = some_metrics();
  catalogued.push_back({"asymmetry", 0.0, ""});  // SQLite gives back -0.0 as 0.0
  now.push_back({"asymmetry", -0.0, ""});
  Comparison c;
  compare_metrics(catalogued, now, c);
  EXPECT_TRUE(c.identical());
  EXPECT_EQ(c.metrics, 4u);
  EXPECT_EQ(c.values, 4u);
  EXPECT_TRUE(c.new_metrics.empty());
}

TEST(VerifyTest, AMetricOneUlpAwayIsADifference) {
  std::vector<catalog::MetricRow> now = some_metrics();
  now[1].value = std::nextafter(now[1].value, 100.0);
  now[2].value = 3.0;  // a band found now where the catalogued run had none
  Comparison c;
  compare_metrics(some_metrics(), now, c);
  ASSERT_EQ(c.differences.size(), 2u);
  EXPECT_EQ(c.differences[0].what, "metric theta");
  EXPECT_EQ(c.differences[0].catalogued, 29.000000000000004);
  EXPECT_EQ(c.differences[0].now, now[1].value);
  EXPECT_EQ(c.differences[1].what, "metric theta_velocity");
  EXPECT_TRUE(std::isnan(c.differences[1].catalogued));
  EXPECT_FALSE(c.identical());
}

TEST(VerifyTest, AMetricNoLongerComputedDiffersAndANewOneIsOnlyListed) {
  std::vector<catalog::MetricRow> now = some_metrics();
  now.erase(now.begin());  // F0 gone
  now.push_back({"lowering.energy_created_max", -1e-5, ""});
  Comparison c;
  compare_metrics(some_metrics(), now, c);
  ASSERT_EQ(c.differences.size(), 1u);
  EXPECT_EQ(c.differences[0].what, "metric F0 (no longer computed)");
  EXPECT_EQ(c.new_metrics, std::vector<std::string>{"lowering.energy_created_max"});
}

std::vector<catalog::LoadRow> a_curve(double viscous) {
  return {{0.001, 100.0, 0.1, 0.2, 0.3, 0.05, 10, viscous},
          {0.002, 90.0, 0.1, 0.2, 0.3, 0.1, 20, viscous},
          {0.003, 95.0, 0.1, 0.2, 0.3, 0.15, 30, viscous}};
}

TEST(VerifyTest, LoadCurvesAreComparedColumnByColumnAndTheFirstDifferenceIsLocated) {
  Comparison same;
  compare_load_curves(a_curve(0.01), a_curve(0.01), same);
  EXPECT_TRUE(same.identical());
  EXPECT_EQ(same.samples, 3u);
  EXPECT_EQ(same.values, 24u);

  std::vector<catalog::LoadRow> now = a_curve(0.01);
  now[1].fy = 90.5;
  now[2].fy = 95.5;
  Comparison c;
  compare_load_curves(a_curve(0.01), now, c);
  ASSERT_EQ(c.differences.size(), 1u);
  EXPECT_EQ(c.differences[0].what, "load curve fy");
  EXPECT_EQ(c.differences[0].count, 2u);
  EXPECT_EQ(c.differences[0].of, 3u);
  EXPECT_EQ(c.differences[0].first, 1u);
  EXPECT_EQ(c.differences[0].catalogued, 90.0);
  EXPECT_EQ(c.differences[0].now, 90.5);
}

TEST(VerifyTest, AShorterCurveDiffersInEveryColumnAndAnUnrecordedViscousWorkIsNotCompared) {
  std::vector<catalog::LoadRow> now = a_curve(0.01);
  now.pop_back();
  Comparison c;
  compare_load_curves(a_curve(kNaN), now, c);  // catalogued before the viscous work was kept
  ASSERT_EQ(c.differences.size(), 7u);         // every column but work_viscous
  for (const Difference& d : c.differences) {
    EXPECT_NE(d.what, "load curve work_viscous");
    EXPECT_EQ(d.count, 1u) << d.what;
    EXPECT_EQ(d.first, 2u) << d.what;
    EXPECT_TRUE(std::isnan(d.now)) << d.what;
  }
}

io::SnapshotFields a_snapshot(int index) {
  io::SnapshotFields s;
  s.header.index = index;
  s.header.delta = 0.001 * index;
  s.header.step = 100 * index;
  s.header.attributes = {{"theta", 12.5, "degrees"}};
  s.fields = {{"eps_acc", {0.0, 0.1, 0.2, 0.3}}, {"exy", {0.0, 0.01, 0.02, 0.03}}, {"id", {3, 1, 2, 0}}};
  return s;
}

TEST(VerifyTest, SnapshotsAreComparedDatasetByDatasetToTheParticle) {
  Comparison same;
  compare_snapshots({a_snapshot(0), a_snapshot(1)}, {a_snapshot(0), a_snapshot(1)}, same);
  EXPECT_TRUE(same.identical());
  EXPECT_EQ(same.snapshots, 2u);

  std::vector<io::SnapshotFields> now = {a_snapshot(0), a_snapshot(1)};
  now[1].fields[1].second[3] = 1e-300;
  now[1].fields[1].second[0] = -0.0;  // a results file keeps the sign of a zero: a difference
  now[1].header.attributes[0].value = 12.25;
  now[0].fields.push_back({"omega_xy", {1, 2, 3, 4}});  // a newer build's dataset: not compared
  Comparison c;
  compare_snapshots({a_snapshot(0), a_snapshot(1)}, now, c);
  ASSERT_EQ(c.differences.size(), 2u);
  EXPECT_EQ(c.differences[0].what, "snapshot 1 theta");
  EXPECT_EQ(c.differences[1].what, "snapshot 1 exy");
  EXPECT_EQ(c.differences[1].count, 2u);
  EXPECT_EQ(c.differences[1].first, 0u);
  EXPECT_TRUE(std::signbit(c.differences[1].now));
  EXPECT_EQ(c.differences[1].of, 4u);

  now = {a_snapshot(0), a_snapshot(1)};
  now[0].fields.erase(now[0].fields.begin());  // the state variable no longer written
  Comparison fewer;
  compare_snapshots({a_snapshot(0), a_snapshot(1)}, {now[0]}, fewer);
  ASSERT_EQ(fewer.differences.size(), 2u);
  EXPECT_EQ(fewer.differences[0].what, "snapshots (their number)");
  EXPECT_EQ(fewer.differences[1].what, "snapshot 0 eps_acc");
  EXPECT_EQ(fewer.differences[1].count, 4u);
}

TEST(VerifyTest, CostMetricsAreTheOnesThatSayWhatARunCost) {
  for (const char* name : {"wall_seconds", "ns_per_particle_step", "threads", "checkpoint.count",
                           "checkpoint.seconds", "checkpoint.share"})
    EXPECT_TRUE(is_cost_metric(name)) << name;
  for (const char* name : {"steps", "particles", "F0", "theta", "lowering.steps", "geostatic.steps"})
    EXPECT_FALSE(is_cost_metric(name)) << name;
}

}  // namespace
}  // namespace caldera
