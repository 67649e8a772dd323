// `caldera submit`, `task` and `sync`: a study's runs as a Slurm job array, each task recording
// its run in the run directory, and the catalogue taking in what finished.
//
// The SlurmTest cases run against a real single-node Slurm (scripts/slurm-local.sh, which
// scripts/test.sh starts). Where none answers they are skipped with a message, unless
// CALDERA_REQUIRE_SLURM=1 (scripts/test.sh sets it once Slurm is up), where they fail. The
// SyncTest cases need no Slurm: a stand-in `sbatch` accepts the script, a stand-in `scontrol`
// knows no job, and the test runs the array task itself, with the environment Slurm would give
// it.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "catalog/sqlite.hpp"
#include "support/cli.hpp"
#include "support/h5_datasets.hpp"

namespace caldera {
namespace {

namespace fs = std::filesystem;
using testing::CliTest;
using testing::Outcome;
using testing::slurp;
using testing::kLowering;

/// A shell command's stdout (stderr dropped) and exit status.
int sh(const std::string& command, std::string* out = nullptr) {
  FILE* p = popen((command + " 2>/dev/null").c_str(), "r");
  if (p == nullptr) return -1;
  std::string text;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) text.append(buf, n);
  const int status = pclose(p);
  if (out != nullptr) *out = text;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// A 6-run sweep that stops after its geostatic stage (a fraction of a second per run); the
/// lowering run is testing::kLowering.
const char* const kSweep = R"([study]
name = "six"
[scene]
L = 0.1
H = 0.05
B = 0.04
dx = 0.005
[material]
model = "elastic"
[stages.lowering]
enabled = false
[numerics]
threads = 1
[sweep]
material.nu = [0.2, 0.3]
material.E = [1.0e6, 2.0e6, 3.0e6]
)";


class ClusterTest : public CliTest {
 protected:
  /// The job id `caldera submit` printed.
  static std::string job_of(const Outcome& o) {
    std::smatch m;
    const std::regex re("submitted job ([0-9]+):");
    return std::regex_search(o.out, m, re) ? m[1].str() : "";
  }
  struct Row {
    std::string status, slurm_job;
    std::int64_t slurm_task = -1, attempts = 0, restarts = 0, metrics = 0;
  };
  std::vector<Row> rows() {
    catalog::Database db((dir_ / "caldera.db").string());
    catalog::Statement q = db.prepare(
        "SELECT status, slurm_job, slurm_task, attempts, slurm_restarts, "
        "(SELECT count(*) FROM metrics WHERE run_id = r.id) FROM runs r ORDER BY slurm_task, id");
    std::vector<Row> out;
    while (q.step()) {
      out.push_back({q.text(0), q.text(1), q.is_null(2) ? -1 : q.integer(2), q.integer(3), q.integer(4), q.integer(5)});
    }
    return out;
  }
  /// The run directories under runs/, sorted.
  std::vector<fs::path> run_dirs() {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir_ / "runs", ec)) out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
  }
  static bool has_checkpoint_of_lowering(const fs::path& run) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(run / "checkpoints", ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("ckpt_", 0) == 0 && name.find("_01.h5") != std::string::npos &&
          name.find(".tmp") == std::string::npos)
        return true;
    }
    return false;
  }
};

// --- against a real Slurm ----------------------------------------------------------------------

class SlurmTest : public ClusterTest {
 protected:
  void SetUp() override {
    ClusterTest::SetUp();
    std::string out;
    const bool up = sh("sinfo -h -o %T", &out) == 0 &&
                    std::regex_search(out, std::regex("^(idle|mixed|allocated)", std::regex::multiline));
    if (!up) {
      const char* require = std::getenv("CALDERA_REQUIRE_SLURM");
      if (require != nullptr && std::string(require) == "1") {
        FAIL() << "CALDERA_REQUIRE_SLURM=1 but no Slurm node answers `sinfo` (SLURM_CONF="
               << (std::getenv("SLURM_CONF") ? std::getenv("SLURM_CONF") : "unset") << ")";
      }
      GTEST_SKIP() << "no Slurm answers here (sinfo): start one with `bash scripts/slurm-local.sh start` and "
                      "export the SLURM_CONF it prints; scripts/test.sh does both";
    }
  }
  /// Slurm's states of the job's tasks, one per line, from the controller's own record
  /// (`scontrol show job`; the test Slurm keeps finished jobs for an hour). squeue is not asked:
  /// a task between its requeue and its next start may be missing from its listing.
  static std::string queue_of(const std::string& job) {
    std::string out, states;
    sh("scontrol show job -o " + job, &out);
    const std::regex state(" JobState=([A-Z_]+)");
    for (auto it = std::sregex_iterator(out.begin(), out.end(), state); it != std::sregex_iterator(); ++it)
      states += (*it)[1].str() + "\n";
    return states;
  }
  /// Waits up to `seconds` for every task of the job to reach an end state. `history`, when
  /// given, gets each distinct answer in turn, for the failure message.
  static bool wait_gone(const std::string& job, int seconds = 180, std::string* history = nullptr) {
    const std::regex live("PENDING|RUNNING|REQUEUE|CONFIGURING|COMPLETING|SUSPENDED|RESIZING|SIGNALING|STAGE_OUT");
    std::string last;
    for (int k = 0; k < seconds * 4; ++k) {
      const std::string states = queue_of(job);
      if (history != nullptr && states != last) *history += "[" + states + "] ";
      last = states;
      if (!states.empty() && !std::regex_search(states, live)) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
    return false;
  }
  template <typename F>
  static bool wait_until(F ready, int seconds = 120) {
    for (int k = 0; k < seconds * 50; ++k) {
      if (ready()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
};

TEST_F(SlurmTest, ASixRunSweepEndsDoneWithEachRunExecutedOnceAndItsSlurmIds) {
  write(kSweep);
  const Outcome o = run({"submit", path_});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string job = job_of(o);
  ASSERT_FALSE(job.empty()) << o.out;
  EXPECT_NE(o.out.find("6 runs in 6 array tasks"), std::string::npos) << o.out;
  ASSERT_TRUE(wait_gone(job)) << "the array did not finish";

  const Outcome st = run({"status"});  // syncs first
  ASSERT_EQ(st.status, 0) << st.err;
  EXPECT_NE(st.out.find("6 runs: 6 done"), std::string::npos) << st.out;
  const std::vector<Row> all = rows();
  ASSERT_EQ(all.size(), 6u);
  for (std::size_t k = 0; k < all.size(); ++k) {
    EXPECT_EQ(all[k].status, "done");
    EXPECT_EQ(all[k].attempts, 1) << "a run executed more than once";
    EXPECT_EQ(all[k].slurm_job, job);
    EXPECT_EQ(all[k].slurm_task, static_cast<std::int64_t>(k));
    EXPECT_GT(all[k].metrics, 0);
  }
  // Nothing is left to submit.
  const Outcome again = run({"submit", path_});
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.out.find("nothing to submit: of 6 runs, 6 done"), std::string::npos) << again.out;
}

TEST_F(SlurmTest, ATaskSentSigtermRequeuesItselfAndResumesToTheSameBytes) {
  write(kLowering);
  const Outcome straight = run({"run", path_, "--catalog", "none", "--output", "straight"});
  ASSERT_EQ(straight.status, 0) << straight.err;

  const Outcome o = run({"submit", path_});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string job = job_of(o);
  ASSERT_FALSE(job.empty()) << o.out;
  ASSERT_TRUE(wait_until([&] { return run_dirs().size() == 1 && has_checkpoint_of_lowering(run_dirs()[0]); }))
      << "no checkpoint of the lowering appeared";
  ASSERT_EQ(sh("scancel --batch --signal=TERM " + job + "_0"), 0);
  // The task checkpoints, requeues itself and waits in the queue. Slurm holds a requeued job for
  // its credential lifetime before it may start again (scripts/slurm-local.sh sets 10 s; 120 s
  // is Slurm's default, which the waits below also cover). The test does not shorten the hold
  // with `scontrol update StartTime=now`: a start in the same second as the kill is refused by
  // slurmd ("Job credential revoked") and the task ends FAILED, which is what the hold prevents.
  ASSERT_TRUE(wait_until([&] { return queue_of(job).find("PENDING") != std::string::npos; }, 60))
      << "the task was not requeued: " << queue_of(job);
  const Outcome mid = run({"status"});
  EXPECT_NE(mid.out.find("interrupted"), std::string::npos) << mid.out;
  EXPECT_NE(mid.out.find("requeued 1x"), std::string::npos) << mid.out;
  std::string history;
  ASSERT_TRUE(wait_gone(job, 240, &history)) << "the requeued task did not finish: " << history;

  ASSERT_EQ(run({"sync"}).status, 0);
  const std::vector<Row> all = rows();
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].status, "done") << "Slurm's states of the task: " << history;
  EXPECT_EQ(all[0].attempts, 2);  // the first attempt, and its resume
  EXPECT_EQ(all[0].restarts, 1);
  const fs::path submission = fs::directory_iterator(dir_ / "slurm")->path();  // the only one
  const std::string log = slurp(submission / "logs" / (job + "_0.out"));
  EXPECT_NE(log.find("requeued to resume from its checkpoint"), std::string::npos) << log;
  EXPECT_NE(log.find("resuming from"), std::string::npos) << log;
  const auto expected = testing::h5_results((dir_ / "straight" / "results.h5").string());
  const auto got = testing::h5_results((run_dirs()[0] / "results.h5").string());
  ASSERT_FALSE(expected.empty());
  EXPECT_EQ(got, expected) << "the requeued run's results differ from an uninterrupted run's";
}

TEST_F(SlurmTest, ATaskCancelledForGoodLeavesItsRunInterruptedAndTheNextSubmitFinishesIt) {
  write(kLowering);
  const Outcome o = run({"submit", path_});
  ASSERT_EQ(o.status, 0) << o.err;
  const std::string job = job_of(o);
  ASSERT_TRUE(wait_until([&] { return run_dirs().size() == 1 && has_checkpoint_of_lowering(run_dirs()[0]); }));
  ASSERT_EQ(sh("scancel " + job), 0);
  ASSERT_TRUE(wait_gone(job, 60));

  const Outcome st = run({"status"});
  ASSERT_EQ(st.status, 0) << st.err;
  EXPECT_NE(st.out.find("interrupted"), std::string::npos) << st.out;
  EXPECT_NE(st.out.find("checkpoint at step"), std::string::npos) << st.out;
  std::vector<Row> all = rows();
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].status, "interrupted");
  EXPECT_EQ(all[0].metrics, 0);  // nothing partial is a result

  const Outcome again = run({"submit", path_});
  ASSERT_EQ(again.status, 0) << again.err;
  const std::string job2 = job_of(again);
  ASSERT_FALSE(job2.empty()) << again.out;
  EXPECT_NE(again.out.find("1 runs in 1 array tasks"), std::string::npos) << again.out;
  ASSERT_TRUE(wait_gone(job2));
  ASSERT_EQ(run({"sync"}).status, 0);
  all = rows();
  EXPECT_EQ(all[0].status, "done");
  EXPECT_EQ(all[0].slurm_job, job2);
  EXPECT_EQ(all[0].attempts, 2);
}

// --- without Slurm: a stand-in sbatch, and the task run by the test -------------------------------

class SyncTest : public ClusterTest {
 protected:
  void SetUp() override {
    ClusterTest::SetUp();
    // An sbatch that keeps the script it is given and answers with job id 4242.
    fs::create_directories(root_ / "bin");
    std::ofstream(root_ / "bin" / "sbatch") << "#!/bin/sh\nfor a; do last=$a; done\ncp \"$last\" " << (root_ / "submitted.sbatch").string()
                                            << "\necho 4242\n";
    fs::permissions(root_ / "bin" / "sbatch", fs::perms::owner_all);
    // An scontrol whose controller has forgotten every job, as Slurm's does some time after the
    // job ended.
    std::ofstream(root_ / "bin" / "scontrol") << "#!/bin/sh\necho 'slurm_load_jobs error: Invalid job id specified' >&2\nexit 1\n";
    fs::permissions(root_ / "bin" / "scontrol", fs::perms::owner_all);
    env_ = {{"PATH", (root_ / "bin").string() + ":" + std::getenv("PATH")}};
  }
  Outcome run_env(const std::vector<std::string>& args, const std::vector<std::pair<std::string, std::string>>& env,
                  const std::string& tag) {
    const pid_t pid = start(args, tag, 0, env);
    int w = 0;
    waitpid(pid, &w, 0);
    return {WIFEXITED(w) ? WEXITSTATUS(w) : 128 + WTERMSIG(w), slurp(capture_ / (tag + ".out")),
            slurp(capture_ / (tag + ".err"))};
  }
  /// Runs task `k` of the stand-in job as Slurm would.
  Outcome task(const fs::path& run_dir, int k) {
    return run_env({"task", run_dir.string()},
                   {{"SLURM_ARRAY_JOB_ID", "4242"}, {"SLURM_ARRAY_TASK_ID", std::to_string(k)}, {"SLURM_JOB_ID", "5000"}},
                   "task" + std::to_string(k));
  }
  std::vector<std::pair<std::string, std::string>> env_;
};

TEST_F(SyncTest, DryRunPrintsTheScriptAndSubmitsNothing) {
  write(kSweep);
  const Outcome o = run_env({"submit", path_, "--dry-run", "--runs-per-task", "4", "--time", "30", "--cpus", "2",
                             "--slurm-option=--partition=long", "--slurm-option=--account=geo", "--prologue",
                             "module load hdf5"},
                            env_, "dry");
  ASSERT_EQ(o.status, 0) << o.err;
  for (const char* line : {"#SBATCH --array=0-1\n", "#SBATCH --time=30\n", "#SBATCH --cpus-per-task=2\n",
                           "#SBATCH --signal=B:TERM@120\n", "#SBATCH --requeue\n", "#SBATCH --partition=long\n",
                           "#SBATCH --account=geo\n", "\nmodule load hdf5\ndirs=", "6 runs in 2 array tasks"}) {
    EXPECT_NE(o.out.find(line), std::string::npos) << line << " missing from:\n" << o.out;
  }
  EXPECT_FALSE(fs::exists(root_ / "submitted.sbatch"));
  EXPECT_EQ(testing::listing(dir_), std::vector<fs::path>{path_}) << "a dry run wrote files";
}

TEST_F(SyncTest, SyncTakesInWhatFinishedOnceAndASecondSyncIngestsNothing) {
  write(kSweep);
  const Outcome o = run_env({"submit", path_, "--runs-per-task", "3"}, env_, "submit");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(job_of(o), "4242");
  EXPECT_TRUE(fs::exists(root_ / "submitted.sbatch"));
  const std::vector<fs::path> dirs = run_dirs();
  ASSERT_EQ(dirs.size(), 6u);
  for (const Row& r : rows()) {
    EXPECT_EQ(r.status, "pending");
    EXPECT_EQ(r.slurm_job, "4242");
  }
  // The catalogue learns nothing until a sync: the tasks never touch it.
  const std::string before = slurp(dir_ / "caldera.db");
  for (std::size_t k = 0; k < dirs.size(); ++k) ASSERT_EQ(task(dirs[k], static_cast<int>(k / 3)).status, 0);
  EXPECT_EQ(slurp(dir_ / "caldera.db"), before);

  const Outcome first = run({"sync"});
  ASSERT_EQ(first.status, 0) << first.err;
  EXPECT_NE(first.out.find("sync: 6 ingested"), std::string::npos) << first.out;
  const Outcome second = run({"sync"});
  ASSERT_EQ(second.status, 0) << second.err;
  EXPECT_NE(second.out.find("sync: 0 ingested"), std::string::npos) << second.out;
  for (const Row& r : rows()) {
    EXPECT_EQ(r.status, "done");
    EXPECT_EQ(r.attempts, 1);
    EXPECT_EQ(r.slurm_job, "4242");
    EXPECT_GT(r.metrics, 0);
  }
  // A task run again finds its run done and does not execute it.
  const Outcome repeat = task(dirs[0], 0);
  ASSERT_EQ(repeat.status, 0) << repeat.err;
  EXPECT_NE(repeat.out.find("done before; not run again"), std::string::npos) << repeat.out;
}

TEST_F(SyncTest, AHalfWrittenRunDirectoryIsNeverTakenAsDone) {
  write(kSweep);
  ASSERT_EQ(run_env({"submit", path_}, env_, "submit").status, 0);
  const std::vector<fs::path> dirs = run_dirs();
  ASSERT_EQ(dirs.size(), 6u);
  for (std::size_t k = 0; k < 4; ++k) ASSERT_EQ(task(dirs[k], static_cast<int>(k)).status, 0);
  // 0: the results file cut short after its record said done.
  {
    const fs::path results = dirs[0] / "results.h5";
    fs::resize_file(results, fs::file_size(results) / 2);
  }
  // 3: the results file changed after its record said done: it still opens and says done, but
  // it is not the file the record's digest names.
  std::ofstream(dirs[3] / "results.h5", std::ios::app) << 'x';
  // 1: the record itself torn (as no atomic replacement leaves it, but a copy by hand might).
  {
    const std::string text = slurp(dirs[1] / "state.json");
    std::ofstream(dirs[1] / "state.json", std::ios::trunc) << text.substr(0, text.size() / 2);
  }
  // 2: a task killed while replacing its record leaves the temporary file beside the old record,
  // here the record of the run while it was running.
  {
    nlohmann::json state = nlohmann::json::parse(slurp(dirs[2] / "state.json"));
    std::ofstream(dirs[2] / "state.json.tmp") << state.dump();
    state["status"] = "running";
    state["metrics"] = nlohmann::json::array();
    std::ofstream(dirs[2] / "state.json", std::ios::trunc) << state.dump();
  }
  const Outcome s = run({"sync"});
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_NE(s.out.find("sync: 1 ingested, 0 unchanged, 3 not taken in"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find(dirs[0].filename().string() + ": recorded done, but "), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("does not have the SHA-256 its record names; not taken as done"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("not a readable run state"), std::string::npos) << s.out;
  std::map<std::string, int> statuses;
  for (const Row& r : rows()) {
    ++statuses[r.status];
    if (r.status != "done") {
      EXPECT_EQ(r.metrics, 0);
    }
  }
  EXPECT_EQ(statuses["done"], 0);
  EXPECT_EQ(statuses["running"], 1);  // what its last complete record says
  EXPECT_EQ(statuses["pending"], 5);
}

TEST_F(SyncTest, ALocalRunAfterATaskFinishedIsACacheHitNotASecondExecution) {
  write(kSweep);
  ASSERT_EQ(run_env({"submit", path_}, env_, "submit").status, 0);
  const std::vector<fs::path> dirs = run_dirs();
  for (std::size_t k = 0; k < dirs.size(); ++k) ASSERT_EQ(task(dirs[k], static_cast<int>(k)).status, 0);
  const std::string before = slurp(dirs[0] / "results.h5");
  // No sync in between: `caldera run` takes in what the tasks recorded before it claims.
  const Outcome o = run({"run", path_});
  ASSERT_EQ(o.status, 0) << o.err;
  std::size_t hits = 0;
  for (std::size_t at = o.out.find("cache hit"); at != std::string::npos; at = o.out.find("cache hit", at + 1)) ++hits;
  EXPECT_EQ(hits, 6u) << o.out;
  for (const Row& r : rows()) EXPECT_EQ(r.attempts, 1) << "a run executed twice";
  EXPECT_EQ(slurp(dirs[0] / "results.h5"), before);
}

TEST_F(SyncTest, ALocalRunLeavesRunsGivenToSlurmAloneWhileSlurmHasThemOrCannotSay) {
  write(kSweep);
  ASSERT_EQ(run_env({"submit", path_}, env_, "submit").status, 0);
  const auto scontrol = [&](const std::string& body) {
    std::ofstream(root_ / "bin" / "scontrol", std::ios::trunc) << "#!/bin/sh\n" << body;
  };
  // Every task still queued: each run is skipped, saying where it is.
  scontrol("echo 'JobId=4243 ArrayJobId=4242 ArrayTaskId=0-5 JobState=PENDING Restarts=0'\n");
  const Outcome queued = run_env({"run", path_}, env_, "queued");
  EXPECT_EQ(queued.status, 0) << queued.err;
  EXPECT_NE(queued.out.find(": queued or running in Slurm as task 4242_0 (PENDING); skipped"),
            std::string::npos)
      << queued.out;
  // A controller that does not answer: whether the tasks run is not known, so nothing runs, and
  // the run says so and fails.
  scontrol(
      "echo 'slurm_load_jobs error: Unable to contact slurm controller (connect failure)' >&2\nexit 1\n");
  const Outcome unknown = run_env({"run", path_}, env_, "unknown");
  EXPECT_EQ(unknown.status, 1);
  EXPECT_NE(
      unknown.err.find("given to Slurm as task 4242_0, and Slurm does not answer (scontrol show job 4242: "
                       "slurm_load_jobs error: Unable to contact slurm controller"),
      std::string::npos)
      << unknown.err;
  EXPECT_NE(unknown.err.find("`caldera run --without-slurm`"), std::string::npos) << unknown.err;
  // With --jobs the workers, whose reports go nowhere, say it themselves.
  const Outcome jobs = run_env({"run", path_, "--jobs", "2"}, env_, "unknown_jobs");
  EXPECT_EQ(jobs.status, 1);
  EXPECT_NE(jobs.err.find(": not run: given to Slurm as task 4242_"), std::string::npos) << jobs.err;
  for (const Row& r : rows()) {
    EXPECT_EQ(r.attempts, 0) << "a run given to Slurm was run";
    EXPECT_EQ(r.status, "pending") << "recorded though its task may yet run it";
  }
  // Taken off the cluster: --without-slurm runs them.
  const Outcome off = run_env({"run", path_, "--without-slurm"}, env_, "off");
  EXPECT_EQ(off.status, 0) << off.err;
  for (const Row& r : rows()) {
    EXPECT_EQ(r.status, "done");
    EXPECT_EQ(r.attempts, 1);
  }
}

TEST_F(SyncTest, ASubmitSbatchRefusesTakesBackWhatItAdded) {
  write(kSweep);
  std::ofstream(root_ / "bin" / "sbatch", std::ios::trunc)
      << "#!/bin/sh\necho 'sbatch: error: invalid partition specified: long' >&2\nexit 1\n";
  const Outcome o = run_env({"submit", path_}, env_, "refused");
  EXPECT_EQ(o.status, 1);
  EXPECT_NE(o.err.find("invalid partition specified: long"), std::string::npos) << o.err;
  EXPECT_NE(
      o.err.find(
          "nothing was submitted; the catalogue's runs and the folders this submit had made are taken back"),
      std::string::npos)
      << o.err;
  EXPECT_TRUE(rows().empty());
  // Nothing it made is left: not the runs' folders, nor the folders above them and the
  // submission's, which it made too.
  EXPECT_FALSE(fs::exists(dir_ / "runs")) << "the runs' folder is left";
  EXPECT_FALSE(fs::exists(dir_ / "slurm")) << "the submissions' folder is left";
  // An sbatch that exits 0 naming no job may have queued one: nothing is taken back, and the
  // error says to look.
  std::ofstream(root_ / "bin" / "sbatch", std::ios::trunc)
      << "#!/bin/sh\necho 'sbatch: the controller is slow'\n";
  const Outcome unclear = run_env({"submit", path_}, env_, "unclear");
  EXPECT_EQ(unclear.status, 1);
  EXPECT_NE(unclear.err.find("exited 0 but named no job id"), std::string::npos) << unclear.err;
  EXPECT_NE(unclear.err.find("the job may be queued: see squeue"), std::string::npos) << unclear.err;
  EXPECT_EQ(rows().size(), 6u);
  EXPECT_EQ(run_dirs().size(), 6u);
  std::error_code ec;
  EXPECT_FALSE(fs::is_empty(dir_ / "slurm", ec));
  // A job id among warnings, or before a bad end, is the job Slurm took: the runs are its.
  std::ofstream(root_ / "bin" / "sbatch", std::ios::trunc)
      << "#!/bin/sh\necho 'sbatch: warning: the partition is busy' >&2\necho 4243\nkill -TERM $$\n";
  const Outcome named = run_env({"submit", path_}, env_, "named");
  EXPECT_EQ(named.status, 0) << named.err;
  EXPECT_NE(named.err.find("caldera: note: sbatch "), std::string::npos) << named.err;
  EXPECT_NE(named.out.find("submitted job 4243: 6 runs"), std::string::npos) << named.out;
  for (const Row& r : rows()) EXPECT_EQ(r.slurm_job, "4243");
}

TEST_F(SyncTest, ADryRunShowsWhatASubmitWouldSubmitAndLeavesTheCatalogueAsItWas) {
  write(kSweep);
  ASSERT_EQ(run_env({"submit", path_}, env_, "submit").status, 0);
  const std::vector<fs::path> dirs = run_dirs();
  ASSERT_EQ(task(dirs[0], 0).status, 0);  // one task's run finishes, not yet taken in
  const std::string before = slurp(dir_ / "caldera.db");
  const Outcome dry = run_env({"submit", path_, "--dry-run"}, env_, "dry");
  ASSERT_EQ(dry.status, 0) << dry.err;
  EXPECT_NE(dry.out.find("# 5 runs in 5 array tasks (1 done, "), std::string::npos) << dry.out;
  EXPECT_EQ(slurp(dir_ / "caldera.db"), before) << "a dry run wrote the catalogue";
  const Outcome real = run_env({"submit", path_}, env_, "real");
  ASSERT_EQ(real.status, 0) << real.err;
  EXPECT_NE(real.out.find(": 5 runs in 5 array tasks (1 done, "), std::string::npos) << real.out;
}

TEST_F(SyncTest, RunWithJobsCallsWhatATaskFinishedACacheHit) {
  write(kSweep);
  ASSERT_EQ(run_env({"submit", path_}, env_, "submit").status, 0);
  const std::vector<fs::path> dirs = run_dirs();
  for (std::size_t k = 0; k < dirs.size(); ++k) ASSERT_EQ(task(dirs[k], static_cast<int>(k)).status, 0);
  // Not synced yet: the --jobs process takes the tasks' records in before it looks.
  const Outcome o = run_env({"run", path_, "--jobs", "2", "--format", "json"}, env_, "jobs");
  ASSERT_EQ(o.status, 0) << o.err;
  const nlohmann::json runs = nlohmann::json::parse(o.out);
  ASSERT_EQ(runs.size(), 6u) << o.out;
  for (const auto& r : runs) EXPECT_EQ(r["cache_hit"], true) << r["id"];
  for (const Row& r : rows()) EXPECT_EQ(r.attempts, 1) << "a run executed twice";
}

TEST_F(SyncTest, ARunDirectoryThatStartsOverIsStillTakenIn) {
  write(kLowering);
  ASSERT_EQ(run_env({"submit", path_}, env_, "submit").status, 0);
  const fs::path dir = run_dirs().at(0);
  // The task stopped by SIGTERM after a checkpoint: the catalogue takes in "interrupted".
  const pid_t pid = start({"task", dir.string()}, "first", 0, {{"SLURM_ARRAY_JOB_ID", "4242"}, {"SLURM_ARRAY_TASK_ID", "0"}});
  for (int k = 0; k < 3000 && !has_checkpoint_of_lowering(dir); ++k) usleep(10000);
  ASSERT_TRUE(has_checkpoint_of_lowering(dir));
  kill(pid, SIGTERM);
  int w = 0;
  waitpid(pid, &w, 0);
  ASSERT_TRUE(WIFEXITED(w) && WEXITSTATUS(w) == 128 + SIGTERM) << slurp(capture_ / "first.err");
  ASSERT_NE(run({"sync"}).out.find("sync: 1 ingested"), std::string::npos);
  EXPECT_EQ(rows().at(0).status, "interrupted");
  // Submitted again with --fresh: the directory's record starts over from sequence 1, and the
  // finished run's record is taken in all the same.
  const Outcome again = run_env({"submit", path_, "--fresh"}, env_, "again");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_FALSE(fs::exists(dir / "state.json"));
  ASSERT_EQ(task(dir, 0).status, 0);
  const Outcome s = run({"sync"});
  EXPECT_NE(s.out.find("sync: 1 ingested"), std::string::npos) << s.out;
  EXPECT_EQ(rows().at(0).status, "done");
}

TEST_F(SyncTest, TwoSubmitsInOneSecondKeepTheirOwnFolders) {
  std::ofstream(path_) << "[study]\nname = \"one\"\n[scene]\nL = 0.1\nH = 0.05\nB = 0.04\ndx = 0.005\n"
                          "[material]\nmodel = \"elastic\"\n[stages.lowering]\nenabled = false\n";
  ASSERT_EQ(run_env({"submit", path_, "--set", "material.E=1e6"}, env_, "a").status, 0);
  ASSERT_EQ(run_env({"submit", path_, "--set", "material.E=2e6"}, env_, "b").status, 0);
  std::vector<std::string> manifests;
  for (const auto& e : fs::directory_iterator(dir_ / "slurm")) manifests.push_back(slurp(e.path() / "tasks.txt"));
  ASSERT_EQ(manifests.size(), 2u);
  EXPECT_NE(manifests[0], manifests[1]);
}

TEST_F(SyncTest, ATimeLimitWithinTheSignalLeadIsRefused) {
  write(kSweep);
  const Outcome o = run_env({"submit", path_, "--time", "2"}, env_, "short");
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(o.err, "caldera: error: --time: expected more than --signal-lead + 60 s = 180 s, got '2' (120 s)\n");
  const Outcome bad = run_env({"submit", path_, "--time", "1:xx"}, env_, "bad");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("--time: expected a time limit as sbatch takes it"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir_ / "caldera.db"));
}

}  // namespace
}  // namespace caldera
