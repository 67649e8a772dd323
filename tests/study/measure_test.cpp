// Measuring a run's shear bands again from its results file (study/measure.hpp): with the run's
// own settings every angle is the one the run recorded, bit for bit; other settings change what
// they should and nothing else; bad settings and files are refused by name.

#include "study/measure.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.hpp"
#include "io/results.hpp"
#include "study/runner.hpp"
#include "support/study.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

class MeasureTest : public ::testing::Test {
 protected:
  // One short associative run with a snapshot on the way and the final state, written once for
  // the suite's tests in this process.
  static void SetUpTestSuite() {
    // Each test may run in a process of its own (ctest), all at once: a directory each.
    dir_ =
        new fs::path(fs::path(::testing::TempDir()) / ("caldera_measure_test_" + std::to_string(getpid())));
    fs::remove_all(*dir_);
    fs::create_directories(*dir_);
    const Study s = testing::make_study(
        "measure", {{"scene.L", 0.3},
                    {"scene.H", 0.1},
                    {"scene.B", 0.1},
                    {"scene.dx", 0.005},
                    {"material.model", std::string("drucker-prager")},
                    {"material.E", 1e6},
                    {"material.phi0", 20.0},
                    {"material.psi0", 20.0},
                    {"stages.lowering.speed", 0.05},
                    {"stages.lowering.delta_max", 0.004},
                    {"output.snapshots", RealList{0.003}}});  // past the ramp (2 mm at 5 cm/s)
    RunOptions options;
    options.results_dir = dir_->string();
    result_ = new RunResult(run_study(s, options));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete result_;
    delete dir_;
  }
  static fs::path* dir_;
  static RunResult* result_;
};

fs::path* MeasureTest::dir_ = nullptr;
RunResult* MeasureTest::result_ = nullptr;

TEST_F(MeasureTest, TheRunsOwnSettingsGiveTheAnglesItRecordedBitForBit) {
  const Measured m = measure_results(result_->results_file, {});
  ASSERT_EQ(m.snapshots.size(), 2u);
  EXPECT_EQ(m.settings.count, 20u);
  EXPECT_EQ(m.settings.extent_fraction, 0.25);
  const stage::Metrics& r = result_->metrics;
  for (const SnapshotBands& s : m.snapshots) {
    const std::string k = "snapshot_" + std::to_string(s.index) + ".";
    EXPECT_EQ(s.delta, r.at(k + "delta"));
    EXPECT_EQ(s.door_speed, 0.05);
    EXPECT_EQ(s.bands.left.angle, r.at(k + "theta_left")) << k;
    EXPECT_EQ(s.bands.right.angle, r.at(k + "theta_right")) << k;
    EXPECT_EQ(s.bands.extent_left.angle, r.at(k + "theta_extent_left")) << k;
    EXPECT_EQ(s.bands.extent_right.angle, r.at(k + "theta_extent_right")) << k;
    EXPECT_EQ(s.bands.velocity_left.angle, r.at(k + "theta_velocity_left")) << k;
    EXPECT_EQ(s.bands.velocity_right.angle, r.at(k + "theta_velocity_right")) << k;
  }
  // The last snapshot is the final state, which the analysis stage measured on its own.
  const stage::ShearBands& last = m.snapshots.back().bands;
  EXPECT_EQ(last.theta(), r.at("theta"));
  EXPECT_EQ(last.theta_extent(), r.at("theta_extent"));
  EXPECT_EQ(last.theta_velocity(), r.at("theta_velocity"));
}

TEST_F(MeasureTest, AChosenSnapshotIsMeasuredAsItIsAmongAllOfThem) {
  const Measured all = measure_results(result_->results_file, {});
  ASSERT_EQ(all.snapshots.size(), 2u);
  const auto same = [](const SnapshotBands& a, const SnapshotBands& b) {
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.delta, b.delta);
    EXPECT_EQ(a.bands.theta(), b.bands.theta());
    EXPECT_EQ(a.bands.theta_extent(), b.bands.theta_extent());
    EXPECT_EQ(a.bands.extent_left.count, b.bands.extent_left.count);
    EXPECT_EQ(a.bands.theta_velocity(), b.bands.theta_velocity());
  };
  SnapshotChoice last;
  last.kind = SnapshotChoice::Kind::last;
  const Measured end = measure_results(result_->results_file, {}, last);
  ASSERT_EQ(end.snapshots.size(), 1u);
  same(end.snapshots[0], all.snapshots[1]);

  // Nearest: the snapshot at 3 mm for 2.9 mm, the final one (4 mm) for 3.8 mm.
  SnapshotChoice near;
  near.kind = SnapshotChoice::Kind::nearest;
  const double d0 = all.snapshots[0].delta, d1 = all.snapshots[1].delta;
  ASSERT_NEAR(d0, 0.003, 2e-4);
  ASSERT_NEAR(d1, 0.004, 2e-4);
  for (const auto& [at, want] : {std::pair{0.0029, 0}, std::pair{0.0038, 1}}) {
    near.delta = at;
    const Measured m = measure_results(result_->results_file, {}, near);
    ASSERT_EQ(m.snapshots.size(), 1u) << at;
    same(m.snapshots[0], all.snapshots[want]);
  }

  const std::vector<io::SnapshotHeader> headers = io::read_snapshot_headers(result_->results_file);
  ASSERT_EQ(headers.size(), 2u);
  EXPECT_EQ(headers[1].delta, d1);
  EXPECT_EQ(chosen_snapshots(headers, {}), (std::vector<int>{0, 1}));
  EXPECT_TRUE(chosen_snapshots({}, last).empty());
  // Of two as near, the earlier (the distances here are exact in binary).
  std::vector<io::SnapshotHeader> spaced(3);
  for (int k = 0; k < 3; ++k) {
    spaced[k].index = k;
    spaced[k].delta = 0.25 * (k + 1);
  }
  near.delta = 0.625;
  EXPECT_EQ(chosen_snapshots(spaced, near), std::vector<int>{1});
  near.delta = 2.0;
  EXPECT_EQ(chosen_snapshots(spaced, near), std::vector<int>{2});
}

TEST_F(MeasureTest, AFileWithoutTheDoorSpeedTakesTheLoweringsSpeedPastTheRamp) {
  // Results files written before snapshots recorded the trapdoor's speed.
  const fs::path old = *dir_ / "old.h5";
  fs::copy_file(result_->results_file, old, fs::copy_options::overwrite_existing);
  {
    const hid_t f = H5Fopen(old.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    for (const char* g : {"snapshots/0000", "snapshots/0001"}) {
      const hid_t group = H5Gopen2(f, g, H5P_DEFAULT);
      ASSERT_GE(group, 0) << g;
      EXPECT_GE(H5Adelete(group, "door_speed"), 0) << g;
      H5Gclose(group);
    }
    H5Fclose(f);
  }
  const Measured own = measure_results(result_->results_file, {});
  const Measured m = measure_results(old.string(), {});
  ASSERT_EQ(m.snapshots.size(), own.snapshots.size());
  for (std::size_t k = 0; k < m.snapshots.size(); ++k) {
    EXPECT_EQ(m.snapshots[k].door_speed, 0.05);
    EXPECT_EQ(m.snapshots[k].bands.theta_velocity(), own.snapshots[k].bands.theta_velocity()) << k;
  }
}

TEST_F(MeasureTest, OtherSettingsChangeTheirOwnFitOnly) {
  const Measured own = measure_results(result_->results_file, {});
  MeasureSettings wider;
  wider.extent_fraction = 0.5;
  wider.theta_count = 40;
  const Measured other = measure_results(result_->results_file, wider);
  ASSERT_EQ(other.snapshots.size(), own.snapshots.size());
  EXPECT_EQ(other.settings.count, 40u);
  EXPECT_EQ(other.settings.extent_fraction, 0.5);
  for (std::size_t k = 0; k < own.snapshots.size(); ++k) {
    const stage::ShearBands &a = own.snapshots[k].bands, &b = other.snapshots[k].bands;
    EXPECT_EQ(b.left.count, 40u);
    // A higher threshold takes fewer particles into the extent fit, never more.
    EXPECT_LT(b.extent_left.count, a.extent_left.count) << k;
    EXPECT_LT(b.extent_right.count, a.extent_right.count) << k;
    EXPECT_EQ(b.velocity_left.angle, a.velocity_left.angle) << k;
  }
}

TEST_F(MeasureTest, TheXyStrainRanksParticlesByTheirShearComponent) {
  const Measured own = measure_results(result_->results_file, {});
  MeasureSettings xy;
  xy.strain = StrainMeasure::xy;
  const Measured m = measure_results(result_->results_file, xy);
  EXPECT_EQ(m.strain, StrainMeasure::xy);
  EXPECT_STREQ(strain_measure_name(m.strain), "xy");
  const std::vector<io::SnapshotRead> snaps = io::read_snapshots(result_->results_file);
  ASSERT_EQ(m.snapshots.size(), snaps.size());
  bool moved = false;
  for (std::size_t k = 0; k < snaps.size(); ++k) {
    // The extent fit takes the soil above the base on each side whose |exy| passes a quarter of
    // that side's largest: counted here from the snapshot's own exy.
    const sph::Particles& p = snaps[k].particles;
    const double centre = 0.15;
    double largest[2] = {0.0, 0.0};
    for (std::size_t i = 0; i < p.n_soil; ++i) {
      if (p.y[i] >= 0.0)
        largest[p.x[i] < centre ? 0 : 1] = std::max(largest[p.x[i] < centre ? 0 : 1], std::abs(p.exy[i]));
    }
    std::size_t above[2] = {0, 0};
    for (std::size_t i = 0; i < p.n_soil; ++i) {
      const int side = p.x[i] < centre ? 0 : 1;
      if (p.y[i] >= 0.0 && std::abs(p.exy[i]) > 0.25 * largest[side]) ++above[side];
    }
    const stage::ShearBands &a = own.snapshots[k].bands, &b = m.snapshots[k].bands;
    EXPECT_EQ(b.extent_left.count, above[0]) << k;
    EXPECT_EQ(b.extent_right.count, above[1]) << k;
    EXPECT_EQ(b.left.count, 20u);
    moved = moved || b.theta() != a.theta() || b.theta_extent() != a.theta_extent();
    // The kinematic band reads the velocity, not the strain.
    EXPECT_EQ(b.theta_velocity(), a.theta_velocity()) << k;
  }
  EXPECT_TRUE(moved) << "ranking by |exy| gave every angle that eps_s gives";
}

TEST(StrainMeasureName, EachNameReadsBackAndAnyOtherIsRefusedByTheOption) {
  for (StrainMeasure m : {StrainMeasure::equivalent, StrainMeasure::xy})
    EXPECT_EQ(strain_measure(strain_measure_name(m)), m);
  try {
    strain_measure("principal");
    FAIL() << "an unknown strain measure was taken";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--strain: expected equivalent or xy, got 'principal'");
  }
}

TEST_F(MeasureTest, AHalfBoxIsMeasuredAsItsRunMeasuredIt) {
  // Only the left half is modelled; the right bands are the left ones' mirror image.
  const Study s = testing::make_study("measure-half", {{"scene.L", 0.3},
                                                       {"scene.H", 0.1},
                                                       {"scene.B", 0.1},
                                                       {"scene.dx", 0.005},
                                                       {"scene.symmetry", std::string("half")},
                                                       {"material.model", std::string("drucker-prager")},
                                                       {"material.E", 1e6},
                                                       {"material.phi0", 20.0},
                                                       {"material.psi0", 20.0},
                                                       {"stages.lowering.speed", 0.05},
                                                       {"stages.lowering.delta_max", 0.003}});
  RunOptions options;
  options.results_dir = (*dir_ / "half").string();
  const RunResult r = run_study(s, options);
  const Measured m = measure_results(r.results_file, {});
  ASSERT_EQ(m.snapshots.size(), 1u);
  EXPECT_TRUE(m.settings.half);
  const stage::ShearBands& b = m.snapshots.back().bands;
  EXPECT_EQ(b.theta(), r.metrics.at("theta"));
  EXPECT_EQ(b.theta_extent(), r.metrics.at("theta_extent"));
  EXPECT_EQ(b.theta_velocity(), r.metrics.at("theta_velocity"));
  EXPECT_EQ(b.left.angle, b.right.angle);
}

TEST_F(MeasureTest, ASettingOutOfRangeIsRefusedByItsOption) {
  MeasureSettings s;
  s.extent_fraction = 1.0;
  try {
    measure_results(result_->results_file, s);
    FAIL() << "an extent fraction of 1 was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--extent-fraction: expected a share between 0 and 1"),
              std::string::npos)
        << e.what();
  }
  MeasureSettings few;
  few.theta_count = 1;
  EXPECT_THROW(measure_results(result_->results_file, few), InputError);
}

TEST_F(MeasureTest, AFileThatIsNotAResultsFileIsRefusedByName) {
  const fs::path text = *dir_ / "notes.h5";
  std::ofstream(text) << "not HDF5\n";
  try {
    measure_results(text.string(), {});
    FAIL() << "a text file was measured";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("notes.h5: not a caldera results file"), std::string::npos)
        << e.what();
  }
  try {
    measure_results((*dir_ / "missing.h5").string(), {});
    FAIL() << "a missing file was measured";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5: no such results file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace caldera
