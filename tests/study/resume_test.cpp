// Checkpoints and exact resume, in one process: a checkpoint round trip, resuming from a
// checkpoint in every stage, damaged and incompatible checkpoints.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "core/error.hpp"
#include "io/checkpoint.hpp"
#include "io/files.hpp"
#include "study/runner.hpp"
#include "support/error_of.hpp"
#include "support/h5_datasets.hpp"
#include "support/small_box.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;

/// A tiny critical-state trapdoor box: geostatic, lowering with one snapshot, analysis.
/// `variant`: the time step's name, or "separating" or "separating-symplectic" (the contact below).
Study tiny_study(int threads = 1, const std::string& variant = "paper") {
  Study s;
  s.name = "tiny";
  s.path = "(test)";
  const ParamOrigin o{"test", 0};
  testing::set_small_box(s.params);
  s.params.set("material.phi0", 40.0, o);
  s.params.set("material.psi0", 10.0, o);
  s.params.set("material.softening", true, o);
  s.params.set("material.phir", 30.0, o);
  s.params.set("stages.lowering.delta_max", 0.0015, o);
  s.params.set("output.snapshots", RealList{0.0005, 0.001}, o);
  s.params.set("output.checkpoint_steps", std::int64_t{150}, o);
  s.params.set("output.checkpoints_kept", std::int64_t{1000}, o);
  s.params.set("numerics.threads", std::int64_t{threads}, o);
  if (variant.starts_with("separating")) {
    // A cohesive soil that hangs over the trapdoor, the contact opening under it (scene.contact),
    // so that dummy particles drop out of steps and come back; "separating-symplectic" with
    // the symplectic step, which opens them before its kinematics.
    s.params.set("material.c", 1000.0, o);
    s.params.set("scene.contact", std::string("separating"), o);
    if (variant == "separating-symplectic") s.params.set("numerics.integrator", std::string("symplectic"), o);
  } else if (variant != "paper") {
    s.params.set("numerics.integrator", variant, o);
  }
  return s;
}

class ResumeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / (std::string("caldera_resume_") +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  RunResult run(const Study& s, const fs::path& dir, const io::Checkpoint* resume = nullptr) {
    RunOptions o;
    o.results_dir = dir.string();
    o.checkpoints = checkpoint_policy(s.params, dir.string(), "tiny-run");
    o.resume = resume;
    return run_study(s, o);
  }

  /// The last checkpoint inside the lowering of the run in `straight`, read; throws where there
  /// is none, which fails the test.
  static io::Checkpoint last_lowering_checkpoint(const fs::path& straight) {
    std::string pick;
    for (const std::string& p : list_checkpoints((straight / "checkpoints").string()))
      if (p.substr(p.size() - 5, 2) == "01") pick = p;
    if (pick.empty()) throw std::runtime_error(straight.string() + ": no checkpoint inside the lowering");
    return io::read_checkpoint(pick);
  }

  /// The run resumed from `c` in a new directory beside `straight`, its results file a copy of
  /// the finished one (an interrupted run leaves less).
  RunResult resume_beside(const Study& s, const fs::path& straight, const io::Checkpoint& c) {
    const fs::path again = dir_ / "resumed";
    fs::create_directories(again);
    fs::copy_file(straight / "results.h5", again / "results.h5");
    return run(s, again, &c);
  }

  static bool has_metric(const RunResult& r, const std::string& name) {
    return std::any_of(r.metrics.all().begin(), r.metrics.all().end(),
                       [&](const stage::Metric& m) { return m.name == name; });
  }

  fs::path dir_;
};

/// Every metric but the timings (and `threads`, when the thread counts differ on purpose).
void expect_same_metrics(const RunResult& a, const RunResult& b, bool skip_threads = false) {
  std::vector<std::pair<std::string, double>> ma, mb;
  const auto wanted = [&](const std::string& name) {
    return !testing::timing_metric(name) && !(skip_threads && name == "threads");
  };
  for (const auto& m : a.metrics.all())
    if (wanted(m.name)) ma.emplace_back(m.name, m.value);
  for (const auto& m : b.metrics.all())
    if (wanted(m.name)) mb.emplace_back(m.name, m.value);
  ASSERT_EQ(ma.size(), mb.size());
  for (std::size_t k = 0; k < ma.size(); ++k) {
    EXPECT_EQ(ma[k].first, mb[k].first);
    EXPECT_EQ(std::memcmp(&ma[k].second, &mb[k].second, sizeof(double)), 0)
        << ma[k].first << ": " << ma[k].second << " vs " << mb[k].second;
  }
}

TEST_F(ResumeTest, ACheckpointReadsBackBitForBit) {
  const Study s = tiny_study();
  Assembled a = assemble(s.params);
  for (int k = 0; k < 30; ++k) a.sim->step();  // a state with motion, stress and sorting in it
  io::Checkpoint c;
  c.code_version = "9.9.9";
  c.run_id = "abc";
  c.stage_index = 1;
  c.stage = "lowering";
  c.step = a.sim->steps();
  c.time = a.sim->time();
  c.damping = 0.125;
  c.wall_seconds = 1.5;
  c.snapshots = 2;
  c.progress = {{"delta", 1e-4, ""}, {"steps", 30, ""}};
  c.metrics = {{"F0", 123.25, "N/m"}, {"geostatic.K0", 0.4, ""}};
  c.series = {{"delta", "m", {1e-5, 2e-5}}, {"fy", "N/m", {3.0, 4.0}}};
  c.particles = a.sim->particles();
  for (const sph::Body& b : a.sim->bodies()) c.bodies.push_back({b.name, b.vx, -0.01, b.fx, b.fy});
  const std::string path = (dir_ / "ckpt.h5").string();
  const std::string digest = io::write_checkpoint(path, c);
  EXPECT_EQ(digest, io::file_sha256(path));
  EXPECT_FALSE(fs::exists(io::temporary_name(path)));

  const io::Checkpoint r = io::read_checkpoint(path);
  EXPECT_EQ(r.code_version, "9.9.9");
  EXPECT_EQ(r.run_id, "abc");
  EXPECT_EQ(r.stage_index, 1);
  EXPECT_EQ(r.stage, "lowering");
  EXPECT_EQ(r.step, c.step);
  EXPECT_EQ(r.time, c.time);
  EXPECT_EQ(r.damping, 0.125);
  EXPECT_EQ(r.snapshots, 2);
  ASSERT_EQ(r.progress.size(), 2u);
  EXPECT_EQ(r.progress[1].name, "steps");
  ASSERT_EQ(r.metrics.size(), 2u);
  EXPECT_EQ(r.metrics[0].unit, "N/m");
  ASSERT_EQ(r.series.size(), 2u);
  EXPECT_EQ(r.series[1].values, c.series[1].values);
  ASSERT_EQ(r.bodies.size(), c.bodies.size());
  for (std::size_t k = 0; k < c.bodies.size(); ++k) {
    EXPECT_EQ(r.bodies[k].name, c.bodies[k].name);
    EXPECT_EQ(r.bodies[k].vy, -0.01);
    EXPECT_EQ(std::memcmp(&r.bodies[k].fy, &c.bodies[k].fy, sizeof(double)), 0);
  }
  // Every particle array, bit for bit, read into a fresh simulation.
  Assembled fresh = assemble(s.params);
  fresh.sim->restore(r.particles, static_cast<long>(r.step), r.time);
  const sph::Particles& p = fresh.sim->particles();
  const sph::Particles& q = a.sim->particles();
  EXPECT_EQ(p.n_soil, q.n_soil);
  std::size_t arrays = 0;
  p.for_each_array([&](const char* name, const std::vector<double>& v) {
    std::vector<double> w;
    q.for_each_array([&](const char* other, const std::vector<double>& u) {
      if (std::strcmp(name, other) == 0) w = u;
    });
    ASSERT_EQ(v.size(), w.size()) << name;
    EXPECT_EQ(std::memcmp(v.data(), w.data(), v.size() * sizeof(double)), 0) << name;
    ++arrays;
  });
  EXPECT_EQ(arrays, 13u);
  EXPECT_EQ(p.body, q.body);
  EXPECT_EQ(p.id, q.id);
  EXPECT_EQ(p.state_names, q.state_names);
  EXPECT_EQ(p.state_units, q.state_units);
  ASSERT_EQ(p.state.size(), q.state.size());
  EXPECT_EQ(std::memcmp(p.state.data(), q.state.data(), p.state.size() * sizeof(double)), 0);
  EXPECT_EQ(fresh.sim->steps(), a.sim->steps());
}

class ResumeEveryStageTest : public ResumeTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(ResumeEveryStageTest, AResumedRunEndsWithTheUninterruptedRunsBytesFromEveryStage) {
  const Study s = tiny_study(1, GetParam());
  const fs::path straight = dir_ / "straight";
  const RunResult whole = run(s, straight);
  const auto expected = testing::h5_results((straight / "results.h5").string());
  ASSERT_GT(expected.size(), 50u);
  const std::vector<std::string> all = list_checkpoints((straight / "checkpoints").string());
  // One checkpoint inside the geostatic stage, one inside the lowering (between the two
  // snapshots), and the one between lowering and analysis.
  std::vector<std::string> picks;
  const auto stage_of = [](const std::string& p) { return p.substr(p.size() - 5, 2); };
  for (const std::string& p : all) {
    if (stage_of(p) == "00" && picks.empty()) picks.push_back(p);
  }
  std::vector<std::string> lowering;
  for (const std::string& p : all)
    if (stage_of(p) == "01") lowering.push_back(p);
  ASSERT_GE(lowering.size(), 4u);
  picks.push_back(lowering[lowering.size() * 2 / 3]);
  picks.push_back(all.back());
  ASSERT_EQ(picks.size(), 3u) << "no checkpoint inside the geostatic stage";
  EXPECT_EQ(stage_of(picks[2]), "02");
  EXPECT_EQ(io::read_checkpoint(picks[0]).stage, "geostatic");
  EXPECT_EQ(io::read_checkpoint(picks[2]).stage, "analysis");

  for (std::size_t k = 0; k < picks.size(); ++k) {
    SCOPED_TRACE(picks[k]);
    // The run directory as the interrupted run left it: results so far (here, the finished
    // file, which is more than that), and the checkpoint to continue from.
    const fs::path again = dir_ / ("resumed_" + std::to_string(k));
    fs::create_directories(again);
    fs::copy_file(straight / "results.h5", again / "results.h5");
    const io::Checkpoint c = io::read_checkpoint(picks[k]);
    const RunResult resumed = run(s, again, &c);
    expect_same_metrics(whole, resumed);
    EXPECT_EQ(testing::h5_results((again / "results.h5").string()), expected);
  }
}

INSTANTIATE_TEST_SUITE_P(Integrators, ResumeEveryStageTest,
                         ::testing::Values("paper", "symplectic", "separating", "separating-symplectic"));

TEST_F(ResumeTest, ALoweringCheckpointWithoutTheViscousWorkResumesWithItUnknown) {
  // A checkpoint of a build before the viscous work: no work_viscous in the stage's progress nor
  // in the load curve's columns. The run resumes, its other metrics as an uninterrupted run's,
  // and says nothing of the viscous work rather than a part of it.
  const Study s = tiny_study();
  const fs::path straight = dir_ / "straight";
  const RunResult whole = run(s, straight);
  io::Checkpoint c = last_lowering_checkpoint(straight);
  ASSERT_EQ(c.stage, "lowering");
  ASSERT_FALSE(c.series.empty());
  ASSERT_EQ(c.series.back().name, "work_viscous");
  c.series.pop_back();
  std::erase_if(c.progress, [](const io::NamedValue& v) { return v.name == "work_viscous"; });
  const RunResult resumed = resume_beside(s, straight, c);
  EXPECT_TRUE(has_metric(whole, "lowering.viscous_work"));
  EXPECT_FALSE(has_metric(resumed, "lowering.viscous_work"));
  EXPECT_FALSE(has_metric(resumed, "lowering.viscous_work_ratio"));
  EXPECT_EQ(resumed.metrics.at("Fy_final"), whole.metrics.at("Fy_final"));
  EXPECT_EQ(resumed.metrics.at("theta"), whole.metrics.at("theta"));
  ASSERT_EQ(resumed.curve.samples.size(), whole.curve.samples.size());
  for (const stage::LoadSample& x : resumed.curve.samples) EXPECT_TRUE(std::isnan(x.work_viscous));
}

TEST_F(ResumeTest, ALoweringCheckpointWithoutTheStartingEnergyResumesWithTheEnergyCheckOff) {
  // A checkpoint of a build before the energy check: no energy0 in the stage's progress. The
  // energy the soil started the lowering with cannot be known any more, so the resumed run
  // neither makes the check nor reports its metric; the rest is the uninterrupted run's.
  const Study s = tiny_study();
  const fs::path straight = dir_ / "straight";
  const RunResult whole = run(s, straight);
  io::Checkpoint c = last_lowering_checkpoint(straight);
  const auto before = c.progress.size();
  std::erase_if(c.progress,
                [](const io::NamedValue& v) { return v.name == "energy0" || v.name == "energy_ratio_max"; });
  ASSERT_EQ(c.progress.size() + 2, before);
  const RunResult resumed = resume_beside(s, straight, c);
  EXPECT_TRUE(has_metric(whole, "lowering.energy_created_max"));
  EXPECT_FALSE(has_metric(resumed, "lowering.energy_created_max"));
  EXPECT_EQ(resumed.metrics.at("Fy_final"), whole.metrics.at("Fy_final"));
  EXPECT_EQ(resumed.metrics.at("lowering.viscous_work"), whole.metrics.at("lowering.viscous_work"));
}

TEST_F(ResumeTest, ANewCheckpointIsRecordedBeforeTheOldOnesGo) {
  // Killed between the two, the record names only files that exist.
  Study s = tiny_study();
  s.params.set("output.checkpoints_kept", std::int64_t{2}, {"test", 0});
  RunOptions o;
  o.results_dir = (dir_ / "run").string();
  o.checkpoints = checkpoint_policy(s.params, o.results_dir, "tiny-run");
  int saves = 0, with_removals = 0;
  o.checkpoints.saved = [&](const CheckpointRecord& added, const std::vector<std::string>& removed) {
    ++saves;
    EXPECT_TRUE(fs::exists(added.path)) << added.path;
    if (!removed.empty()) ++with_removals;
    for (const std::string& r : removed) {
      EXPECT_TRUE(fs::exists(r)) << r << " went before " << added.path << " was recorded";
      EXPECT_TRUE(fs::exists(io::checksum_name(r))) << r;
    }
  };
  run_study(s, o);
  EXPECT_GT(with_removals, 0) << saves << " saves";
  EXPECT_EQ(list_checkpoints(o.checkpoints.directory).size(), 2u);
}

TEST_F(ResumeTest, TwoThreadsGiveTheSameBytesAsOne) {
  for (const char* integrator : {"paper", "symplectic", "separating", "separating-symplectic"}) {
    SCOPED_TRACE(integrator);
    const fs::path d = dir_ / integrator;
    const RunResult one = run(tiny_study(1, integrator), d / "one");
    const RunResult two = run(tiny_study(2, integrator), d / "two");
    // The cohesive block hangs: the contact has opened under it.
    if (std::string(integrator).starts_with("separating")) {
      EXPECT_LT(one.metrics.at("Fy_final_ratio"), 0.05);
    }
    expect_same_metrics(one, two, /*skip_threads=*/true);
    auto a = testing::h5_results((d / "one" / "results.h5").string());
    auto b = testing::h5_results((d / "two" / "results.h5").string());
    a.erase("metrics/threads");
    b.erase("metrics/threads");
    EXPECT_EQ(a, b);
  }
}

TEST_F(ResumeTest, TheIntegratorKeyReachesTheStep) {
  // The key selects another step: the same run with it gives another load.
  const RunResult paper = run(tiny_study(1, "paper"), dir_ / "paper");
  const RunResult symplectic = run(tiny_study(1, "symplectic"), dir_ / "symplectic");
  EXPECT_NE(paper.metrics.at("Fy_final"), symplectic.metrics.at("Fy_final"));
}

class ResumePointTest : public ResumeTest {
 protected:
  /// A run stopped inside the lowering, as a signal leaves it: two checkpoints.
  void SetUp() override {
    ResumeTest::SetUp();
    Study s = tiny_study();
    s.params.set("output.checkpoints_kept", std::int64_t{2}, {"test", 0});
    s.params.set("stages.lowering.delta_max", 0.0004, {"test", 0});
    run(s, dir_ / "run");
    ckdir_ = (dir_ / "run" / "checkpoints").string();
    files_ = list_checkpoints(ckdir_);
    ASSERT_EQ(files_.size(), 2u);
  }
  /// The resume point must be the older checkpoint, the newest set aside as damaged and named.
  void expect_newest_set_aside() {
    const ResumePoint p = find_resume_point(ckdir_, "tiny-run");
    ASSERT_TRUE(p.checkpoint);
    EXPECT_EQ(p.path, files_.front());
    ASSERT_EQ(p.notices.size(), 1u);
    EXPECT_NE(p.notices[0].find("skipping a damaged checkpoint: " + files_.back()), std::string::npos)
        << p.notices[0];
    EXPECT_TRUE(fs::exists(files_.back() + ".damaged"));  // kept for inspection, not retried
    EXPECT_EQ(list_checkpoints(ckdir_), std::vector<std::string>{files_.front()});
  }
  std::string ckdir_;
  std::vector<std::string> files_;
};

TEST_F(ResumePointTest, TheNewestUsableCheckpointIsChosen) {
  const ResumePoint p = find_resume_point(ckdir_, "tiny-run");
  ASSERT_TRUE(p.checkpoint);
  EXPECT_EQ(p.path, files_.back());
  EXPECT_TRUE(p.notices.empty());
}

TEST_F(ResumePointTest, ATruncatedNewestCheckpointIsSkippedAndNamed) {
  fs::resize_file(files_.back(), fs::file_size(files_.back()) / 2);
  expect_newest_set_aside();
}

TEST_F(ResumePointTest, ADamagedCheckpointSetAsideIsNeverOverwrittenNorDiscarded) {
  // An earlier attempt set aside a damaged file of the same name: the new one goes beside it.
  // --fresh (remove_checkpoints) then discards the checkpoints but keeps both for inspection.
  { std::ofstream(files_.back() + ".damaged") << "an earlier attempt's damaged checkpoint"; }
  fs::resize_file(files_.back(), fs::file_size(files_.back()) / 2);
  const ResumePoint p = find_resume_point(ckdir_, "tiny-run");
  ASSERT_TRUE(p.checkpoint);
  EXPECT_EQ(p.path, files_.front());
  ASSERT_TRUE(fs::exists(files_.back() + ".damaged.1"));
  {
    std::ifstream earlier(files_.back() + ".damaged");
    std::string text;
    std::getline(earlier, text);
    EXPECT_EQ(text, "an earlier attempt's damaged checkpoint");
  }
  remove_checkpoints(ckdir_);
  EXPECT_TRUE(list_checkpoints(ckdir_).empty());
  EXPECT_FALSE(fs::exists(files_.front()));
  EXPECT_FALSE(fs::exists(io::checksum_name(files_.front())));
  EXPECT_TRUE(fs::exists(files_.back() + ".damaged"));
  EXPECT_TRUE(fs::exists(files_.back() + ".damaged.1"));
}

TEST_F(ResumePointTest, AFlippedByteIsDetected) {
  {
    std::fstream f(files_.back(), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(files_.back()) / 2));
    char c = 0;
    f.read(&c, 1);
    c = static_cast<char>(c ^ 0x10);
    f.seekp(static_cast<std::streamoff>(fs::file_size(files_.back()) / 2));
    f.write(&c, 1);
  }
  EXPECT_THROW(io::read_checkpoint(files_.back()), RunError);
  const ResumePoint p = find_resume_point(ckdir_, "tiny-run");
  ASSERT_TRUE(p.checkpoint);
  EXPECT_EQ(p.path, files_.front());
  ASSERT_EQ(p.notices.size(), 1u);
  EXPECT_NE(p.notices[0].find("its SHA-256 does not match"), std::string::npos) << p.notices[0];
}

// Bytes that match their digest but are no checkpoint (damaged before the digest was taken, or
// a sidecar written again over a damaged file): set aside as well, and the one before used.
TEST_F(ResumePointTest, ACheckpointThatMatchesItsDigestButDoesNotReadIsSetAside) {
  fs::resize_file(files_.back(), fs::file_size(files_.back()) / 2);
  std::ofstream(io::checksum_name(files_.back()), std::ios::trunc) << io::file_sha256(files_.back()) << "\n";
  ASSERT_EQ(io::checkpoint_damage(files_.back()), "");
  expect_newest_set_aside();
}

TEST_F(ResumePointTest, ACheckpointWithoutItsChecksumWasNeverCompleted) {
  fs::remove(io::checksum_name(files_.back()));
  const ResumePoint p = find_resume_point(ckdir_, "tiny-run");
  EXPECT_EQ(p.path, files_.front());
  ASSERT_EQ(p.notices.size(), 1u);
  EXPECT_NE(p.notices[0].find("no checksum sidecar"), std::string::npos) << p.notices[0];
}

TEST_F(ResumePointTest, ASidecarThatCannotBeReadStopsTheResumeAndSetsNothingAside) {
  // (A directory in its place: the tests run as root too, which no permission stops.)
  const std::string sidecar = io::checksum_name(files_.back());
  fs::remove(sidecar);
  fs::create_directory(sidecar);
  const std::string error = testing::error_of([&] { find_resume_point(ckdir_, "tiny-run"); });
  EXPECT_NE(error.find(sidecar + ": the checkpoint's checksum sidecar is not a file"), std::string::npos)
      << error;
  EXPECT_EQ(list_checkpoints(ckdir_), files_);
  EXPECT_FALSE(fs::exists(files_.back() + ".damaged"));
}

TEST_F(ResumePointTest, AnEmptySidecarIsDamage) {
  std::ofstream(io::checksum_name(files_.back()), std::ios::trunc).flush();
  expect_newest_set_aside();
}

TEST_F(ResumePointTest, NoUsableCheckpointMeansAFreshStart) {
  for (const std::string& f : files_) fs::resize_file(f, 100);
  std::ofstream(ckdir_ + "/ckpt_000000000099_01.h5.tmp") << "half written";
  const ResumePoint p = find_resume_point(ckdir_, "tiny-run");
  EXPECT_FALSE(p.checkpoint);
  EXPECT_EQ(p.notices.size(), 2u);
  EXPECT_FALSE(fs::exists(ckdir_ + "/ckpt_000000000099_01.h5.tmp"));
}

/// Rewrites one attribute of a checkpoint and its sidecar, as another build would have
/// written it: a sound file, only not this build's.
void rewrite(const std::string& path, const std::function<void(io::Checkpoint&)>& change) {
  io::Checkpoint c = io::read_checkpoint(path);
  change(c);
  io::write_checkpoint(path, c);
}

TEST_F(ResumePointTest, AnotherCodeVersionIsRefusedNotSkipped) {
  rewrite(files_.back(), [](io::Checkpoint& c) { c.code_version = "0.0.1"; });
  EXPECT_EQ(testing::error_of([&] { find_resume_point(ckdir_, "tiny-run"); }),
            files_.back() + ": checkpoint written by caldera 0.0.1 (checkpoint format " +
                std::to_string(io::kCheckpointFormatVersion) + "); this is caldera " + CALDERA_VERSION +
                " (format " + std::to_string(io::kCheckpointFormatVersion) +
                "), which cannot continue it. Resume with the build that wrote it, or rerun "
                "with --fresh to discard the run's checkpoints and start it over");
}

TEST_F(ResumePointTest, AnotherFormatIsRefused) {
  rewrite(files_.back(), [](io::Checkpoint& c) { c.format_version = 7; });
  EXPECT_THROW(find_resume_point(ckdir_, "tiny-run"), RunError);
}

TEST_F(ResumePointTest, ACheckpointOfOtherParametersIsRefused) {
  EXPECT_EQ(testing::error_of([&] { find_resume_point(ckdir_, "other-run"); }),
            files_.back() +
                ": checkpoint belongs to run tiny-run, not other-run (other parameters); "
                "refusing to resume from it. Rerun with --fresh to discard it");
}

}  // namespace
}  // namespace caldera
