// `caldera verify` end to end: a catalogued run that this build reproduces passes bit for bit,
// with the catalogue and the run's folder untouched and the temporary reruns gone; a catalogue
// that says otherwise is caught and the difference named; a study with nothing done verifies
// nothing and says so; bad arguments are refused.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"
#include "catalog/sqlite.hpp"
#include "io/files.hpp"
#include "support/cli.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::Outcome;

class CliVerifyTest : public testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    write(testing::kLowering);
    tmp_ = root_ / "tmp";
    fs::create_directories(tmp_);
  }

  /// `caldera args...` with TMPDIR pointing at tmp_, so that a test sees the temporary reruns.
  Outcome run_in_tmp(const std::vector<std::string>& args) {
    const pid_t pid = start(args, "verify", 0, {{"TMPDIR", tmp_.string()}});
    Outcome o;
    o.status = wait_exit(pid);
    o.out = testing::slurp(capture_ / "verify.out");
    o.err = testing::slurp(capture_ / "verify.err");
    return o;
  }

  /// Runs the study into the catalogue and returns the run's id.
  std::string run_study() {
    const Outcome o = run({"run", path_, "--format", "json", "--no-progress"});
    EXPECT_EQ(o.status, 0) << o.err;
    return json::parse(o.out)["id"];
  }

  /// Waits (up to a minute) for a rerun's results file to appear under tmp_.
  bool a_rerun_started() const {
    for (int waited = 0; waited < 60'000; waited += 5) {
      std::error_code ec;
      for (auto e = fs::recursive_directory_iterator(tmp_, ec);
           !ec && e != fs::recursive_directory_iterator(); e.increment(ec))
        if (e->path().filename() == "results.h5") return true;
      usleep(5000);
    }
    return false;
  }

  fs::path tmp_;
};

TEST_F(CliVerifyTest, ARunThisBuildReproducesPassesAndNothingIsWritten) {
  const std::string id = run_study();
  const std::string db = (dir_ / "caldera.db").string();
  const std::string before = io::file_sha256(db);
  const std::vector<fs::path> files = testing::listing(dir_);
  const std::string results = io::file_sha256((dir_ / "runs" / id / "results.h5").string());

  const Outcome o = run_in_tmp({"verify", path_, "--no-progress"});
  EXPECT_EQ(o.status, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("run     " + id + ": identical"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("bit for bit"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("1 identical, 0 differing, 0 failed now, 0 not done"), std::string::npos) << o.out;
  EXPECT_EQ(o.err, "");
  // Nothing written: not the catalogue, not the run's folder; the temporary reruns are gone.
  EXPECT_EQ(io::file_sha256(db), before);
  EXPECT_EQ(testing::listing(dir_), files);
  EXPECT_EQ(io::file_sha256((dir_ / "runs" / id / "results.h5").string()), results);
  EXPECT_TRUE(fs::is_empty(tmp_)) << testing::listing(tmp_).front();

  // What it compared, for scripts; every snapshot's datasets among it. The rerun writes the
  // catalogued run's snapshots, whatever the study (not physics, so not the id) asks for now.
  const Outcome j = run_in_tmp({"verify", path_, "--no-progress", "--format", "json", "--set",
                                "output.snapshots=[0.001]", "--run", id.substr(0, 6)});
  ASSERT_EQ(j.status, 0) << j.err;
  const json report = json::parse(j.out);
  ASSERT_EQ(report.size(), 1u);
  EXPECT_EQ(report[0]["verdict"], "identical");
  EXPECT_EQ(report[0]["compared"]["snapshots"], 3);
  EXPECT_GT(report[0]["compared"]["values"].get<long>(), 3 * 15 * 200);
  EXPECT_TRUE(report[0]["differences"].empty());

  // A relative results path is looked for beside the catalogue: the catalogue and the runs moved
  // together into another folder still find each other from here.
  fs::create_directories(dir_ / "moved");
  fs::copy(dir_ / "caldera.db", dir_ / "moved" / "caldera.db");
  fs::copy(dir_ / "runs", dir_ / "moved" / "runs", fs::copy_options::recursive);
  fs::remove_all(dir_ / "runs");
  const Outcome moved = run_in_tmp({"verify", path_, "--no-progress", "--catalog", "moved/caldera.db"});
  EXPECT_EQ(moved.status, 0) << moved.out << moved.err;
  EXPECT_NE(moved.out.find("and 3 snapshots"), std::string::npos) << moved.out;
  fs::rename(dir_ / "moved" / "runs", dir_ / "runs");

  // Without the results file, the catalogue's numbers are still compared, and it says so.
  fs::remove(dir_ / "runs" / id / "results.h5");
  const Outcome bare = run_in_tmp({"verify", path_, "--no-progress"});
  EXPECT_EQ(bare.status, 0) << bare.err;
  EXPECT_NE(bare.out.find("0 snapshots"), std::string::npos) << bare.out;
  EXPECT_NE(
      bare.out.find("results files not compared: its results file runs/" + id + "/results.h5 is not on disk"),
      std::string::npos)
      << bare.out;
}

TEST_F(CliVerifyTest, ACatalogueThatSaysOtherwiseIsCaughtAndTheDifferenceNamed) {
  const std::string id = run_study();
  double fy_min = 0.0;
  {
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement q = db.prepare("SELECT value FROM metrics WHERE run_id = ?1 AND name = 'Fy_min'");
    q.bind(1, id);
    ASSERT_TRUE(q.step());
    fy_min = q.real(0);
    catalog::Statement u = db.prepare("UPDATE metrics SET value = ?2 WHERE run_id = ?1 AND name = 'Fy_min'");
    u.bind(1, id).bind(2, std::nextafter(fy_min, 0.0)).run();
  }
  // And one particle's strain in the results file's second snapshot, by a unit in the last place.
  const std::string results = (dir_ / "runs" / id / "results.h5").string();
  {
    const hid_t f = H5Fopen(results.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t set = H5Dopen2(f, "snapshots/0001/exy", H5P_DEFAULT);
    ASSERT_GE(set, 0);
    const hid_t space = H5Dget_space(set);
    std::vector<double> exy(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    H5Sclose(space);
    ASSERT_GE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, exy.data()), 0);
    exy[7] = std::nextafter(exy[7], 1.0);
    ASSERT_GE(H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, exy.data()), 0);
    H5Dclose(set);
    H5Fclose(f);
  }
  const Outcome o = run_in_tmp({"verify", path_, "--no-progress", "--keep", "kept"});
  EXPECT_EQ(o.status, 1) << o.out << o.err;
  EXPECT_NE(o.out.find("run     " + id + ": differs"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("metric Fy_min"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("snapshot 1 exy"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("1 of "), std::string::npos) << o.out;
  EXPECT_NE(o.out.find(" differ; the first, [7]"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("rerun in kept/" + id), std::string::npos) << o.out;
  EXPECT_EQ(o.err,
            "caldera: verify failed: 1 of the 1 done runs differs from the catalogue and 0 failed now\n");
  // --keep keeps the rerun, whose metric is the one the catalogue had before.
  const std::string kept = (dir_ / "kept" / id / "results.h5").string();
  ASSERT_TRUE(fs::exists(kept));
  EXPECT_TRUE(fs::is_empty(tmp_));
  // A second verify into the same folder would mix two reruns: refused before anything runs.
  const Outcome again = run_in_tmp({"verify", path_, "--no-progress", "--keep", "kept"});
  EXPECT_EQ(again.status, 2);
  EXPECT_EQ(again.err,
            "caldera: error: --keep kept: kept/" + id +
                " exists already; expected a folder that holds no rerun of these runs (remove it, or "
                "keep the reruns elsewhere)\n");
  EXPECT_EQ(again.out, "");
}

TEST_F(CliVerifyTest, AStopSignalEndsTheVerifyAndLeavesNoTemporaryFolder) {
  run_study();
  const pid_t pid = start({"verify", path_, "--no-progress"}, "verify", 0, {{"TMPDIR", tmp_.string()}});
  ASSERT_TRUE(a_rerun_started());  // then stop it midway
  kill(pid, SIGINT);
  EXPECT_EQ(wait_exit(pid), 130);
  const std::string err = testing::slurp(capture_ / "verify.err");
  EXPECT_NE(err.find("caldera: interrupted by SIGINT"), std::string::npos) << err;
  EXPECT_NE(err.find("the catalogue was not written"), std::string::npos) << err;
  EXPECT_TRUE(fs::is_empty(tmp_));
}

TEST_F(CliVerifyTest, AReaderThatGoesAwayStopsTheVerifyLikeASignalAndLeavesNoTemporaryFolder) {
  run_study();
  // `caldera verify ... | head -0`: its standard output a pipe whose reading end is closed before
  // it writes, so that its first line raises SIGPIPE.
  int pipe_ends[2];
  ASSERT_EQ(pipe(pipe_ends), 0);
  close(pipe_ends[0]);
  std::string binary = CALDERA_BINARY, verb = "verify", path = path_, flag = "--no-progress";
  char* argv[] = {binary.data(), verb.data(), path.data(), flag.data(), nullptr};
  const std::string err_path = (capture_ / "pipe.err").string();
  const pid_t pid = fork();
  if (pid == 0) {
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (err < 0 || chdir(dir_.c_str()) != 0) _exit(126);
    dup2(pipe_ends[1], STDOUT_FILENO);
    dup2(err, STDERR_FILENO);
    setenv("TMPDIR", tmp_.c_str(), 1);
    execv(argv[0], argv);
    _exit(127);
  }
  close(pipe_ends[1]);
  EXPECT_EQ(wait_exit(pid), 128 + SIGPIPE);
  const std::string err = testing::slurp(err_path);
  EXPECT_NE(err.find("caldera: interrupted by SIGPIPE (the output's reader went away)"), std::string::npos)
      << err;
  EXPECT_TRUE(fs::is_empty(tmp_)) << testing::listing(tmp_).front();
}

TEST_F(CliVerifyTest, ARerunThatFailsIsReportedAsFailedNowWithItsError) {
  const std::string id = run_study();
  // No file of the verify may pass 50 kB, as on a full disk: the rerun's results file cannot take
  // its first snapshot.
  const pid_t pid = start({"verify", path_, "--no-progress"}, "verify", 50'000, {{"TMPDIR", tmp_.string()}});
  EXPECT_EQ(wait_exit(pid), 1);
  const std::string out = testing::slurp(capture_ / "verify.out");
  EXPECT_NE(out.find("run     " + id + ": failed now, done in the catalogue"), std::string::npos) << out;
  EXPECT_NE(out.find("0 identical, 0 differing, 1 failed now, 0 not done"), std::string::npos) << out;
  EXPECT_EQ(
      testing::slurp(capture_ / "verify.err"),
      "caldera: verify failed: 0 of the 1 done runs differ from the catalogue and 1 failed now (each one's "
      "error is above)\n");
  EXPECT_TRUE(fs::is_empty(tmp_));
}

TEST_F(CliVerifyTest, AStudyWithNothingDoneVerifiesNothingAndSaysSo) {
  { catalog::Catalog made((dir_ / "caldera.db").string()); }
  const Outcome o = run_in_tmp({"verify", path_, "--no-progress"});
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.out.find(": not verified: the catalogue does not hold it"), std::string::npos) << o.out;
  EXPECT_EQ(o.err, "caldera: verify failed: none of the 1 runs of " + path_ +
                       " is done in caldera.db; nothing was verified\n");
  EXPECT_TRUE(fs::is_empty(tmp_));
}

/// A sweep of three runs: two catalogued (one of them then altered in the catalogue by a unit in
/// the last place), the third added to the study after they ran, so not done.
class CliVerifyJobsTest : public CliVerifyTest {
 protected:
  void SetUp() override {
    CliVerifyTest::SetUp();
    write(std::string(testing::kLowering) + "[sweep]\n\"material.psi0\" = [5.0, 10.0]\n");
    const Outcome o = run({"run", path_, "--format", "json", "--no-progress"});
    ASSERT_EQ(o.status, 0) << o.err;
    const json runs = json::parse(o.out);
    ASSERT_EQ(runs.size(), 2u);
    altered_ = runs[1]["id"];
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement q = db.prepare("SELECT value FROM metrics WHERE run_id = ?1 AND name = 'Fy_min'");
    q.bind(1, altered_);
    ASSERT_TRUE(q.step());
    const double fy_min = q.real(0);
    catalog::Statement u = db.prepare("UPDATE metrics SET value = ?2 WHERE run_id = ?1 AND name = 'Fy_min'");
    u.bind(1, altered_).bind(2, std::nextafter(fy_min, 0.0)).run();
    write(std::string(testing::kLowering) + "[sweep]\n\"material.psi0\" = [5.0, 10.0, 15.0]\n");
  }
  std::string altered_;
};

TEST_F(CliVerifyJobsTest, WorkersReportWhatOneProcessReportsInTheStudysOrder) {
  const std::string db = (dir_ / "caldera.db").string();
  const std::string before = io::file_sha256(db);
  const Outcome one = run_in_tmp({"verify", path_, "--no-progress", "--format", "json"});
  const Outcome two = run_in_tmp({"verify", path_, "--no-progress", "--format", "json", "--jobs", "2"});
  EXPECT_EQ(one.status, 1) << one.err;
  EXPECT_EQ(two.status, 1) << two.err;
  EXPECT_EQ(two.out, one.out);  // the same report, byte for byte, in the study's order
  EXPECT_EQ(two.err, one.err);
  const json report = json::parse(two.out);
  ASSERT_EQ(report.size(), 3u);
  EXPECT_EQ(report[0]["verdict"], "identical");
  EXPECT_EQ(report[1]["verdict"], "differs");
  EXPECT_EQ(report[1]["id"], altered_);
  EXPECT_EQ(report[1]["differences"][0]["what"], "metric Fy_min");
  EXPECT_EQ(report[2]["verdict"], "not done");
  EXPECT_EQ(two.err,
            "caldera: verify failed: 1 of the 2 done runs differs from the catalogue and 0 failed now\n");

  // In text the same reports and summary; only the first line says the runs went in parallel.
  const Outcome text1 = run_in_tmp({"verify", path_, "--no-progress"});
  const Outcome text2 = run_in_tmp({"verify", path_, "--no-progress", "-j", "3"});
  EXPECT_EQ(text2.status, 1);
  const std::string head = "verify  " + path_ + ": 3 runs, catalogue caldera.db";
  ASSERT_EQ(text1.out.rfind(head + "\n", 0), 0u) << text1.out;
  ASSERT_EQ(text2.out.rfind(head + ", up to 3 at a time\n", 0), 0u) << text2.out;
  EXPECT_EQ(text2.out.substr(text2.out.find('\n')), text1.out.substr(text1.out.find('\n')));
  EXPECT_NE(text2.out.find("1 identical, 1 differing, 0 failed now, 1 not done"), std::string::npos)
      << text2.out;

  // --jobs and --run in the parser's other forms (-j2 joined; --run with two values) reach the
  // workers as what they mean.
  const Outcome forms = run_in_tmp({"verify", path_, "--no-progress", "--format", "json", "-j2", "--run",
                                    report[0]["id"], report[1]["id"]});
  EXPECT_EQ(forms.status, 1) << forms.err;
  const json two_runs = json::parse(forms.out);
  ASSERT_EQ(two_runs.size(), 2u) << forms.out << forms.err;
  EXPECT_EQ(two_runs[0], report[0]);
  EXPECT_EQ(two_runs[1], report[1]);

  // One line of JSON a run, as each is verified: the same objects.
  const Outcome lines = run_in_tmp({"verify", path_, "--no-progress", "--format", "jsonl", "--jobs", "2"});
  EXPECT_EQ(lines.status, 1);
  std::istringstream in(lines.out);
  std::size_t k = 0;
  for (std::string line; std::getline(in, line); ++k) {
    ASSERT_LT(k, report.size());
    EXPECT_EQ(json::parse(line), report[k]);
  }
  EXPECT_EQ(k, 3u);

  EXPECT_EQ(io::file_sha256(db), before);
  EXPECT_TRUE(fs::is_empty(tmp_)) << testing::listing(tmp_).front();
}

TEST_F(CliVerifyJobsTest, AStopSignalToTheParentStopsTheWorkersAndLeavesNoTemporaryFolder) {
  const pid_t pid = start({"verify", path_, "--no-progress", "--format", "json", "--jobs", "2"}, "verify", 0,
                          {{"TMPDIR", tmp_.string()}});
  ASSERT_TRUE(a_rerun_started());
  kill(pid, SIGTERM);  // the parent only: it passes the signal on
  EXPECT_EQ(wait_exit(pid), 143);
  const std::string err = testing::slurp(capture_ / "verify.err");
  EXPECT_NE(
      err.find(
          "caldera: interrupted by SIGTERM; the worker processes stopped; the catalogue was not written"),
      std::string::npos)
      << err;
  // The parent waited for its workers, which removed their reruns, and it removed their reports.
  EXPECT_TRUE(fs::is_empty(tmp_)) << testing::listing(tmp_).front();
  // The workers were stopped midway, not left to finish: no done run was verified.
  const json partial = json::parse(testing::slurp(capture_ / "verify.out"));
  ASSERT_TRUE(partial.is_array());
  for (const json& r : partial) EXPECT_EQ(r["verdict"], "not done") << r.dump();
}

TEST_F(CliVerifyTest, BadArgumentsAreRefused) {
  const Outcome none = run_in_tmp({"verify", path_});
  EXPECT_EQ(none.status, 2);
  EXPECT_EQ(none.err,
            "caldera: error: caldera.db: no catalogue here (run a study first, or give --catalog PATH)\n");
  EXPECT_FALSE(fs::exists(dir_ / "caldera.db"));
  const Outcome other = run_in_tmp({"verify", path_, "--run", "zz"});
  EXPECT_EQ(other.status, 2);
  EXPECT_EQ(other.err, "caldera: error: --run zz: no run of " + path_ +
                           " has an id that starts with it (`caldera run " + path_ +
                           " --dry-run` lists them)\n");
  std::ofstream(dir_ / "a_file") << "x";
  const Outcome file = run_in_tmp({"verify", path_, "--keep", "a_file"});
  EXPECT_EQ(file.status, 2);
  EXPECT_EQ(file.err, "caldera: error: --keep a_file: is a file; expected a folder for the reruns\n");
  const Outcome jobs = run_in_tmp({"verify", path_, "--jobs", "0"});
  EXPECT_EQ(jobs.status, 2);
  EXPECT_NE(jobs.err.find("--jobs"), std::string::npos) << jobs.err;
}

}  // namespace
}  // namespace caldera
