#pragma once
// A run's directory: what an earlier attempt left there, the lock a process holds while it runs
// the run, and the record of a run kept there instead of in the catalogue (a Slurm task's,
// study/run_state.hpp).

#include <chrono>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"
#include "stage/stage.hpp"
#include "study/run_state.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

namespace caldera {

/// What a run directory holds that an attempt left there: its results file's status and the run
/// it belongs to, by the id of the parameters it records; both empty when there is none, and
/// the status "unreadable" when a file is there that cannot be read as one.
struct LeftBehind {
  std::string status, run;
};
LeftBehind left_behind(const std::string& dir);

/// Why run `id` may not start in `dir` over what another attempt left there, or "" when it may:
/// finished results of this run, or anything of another run's.
std::string overwrite_problem(const LeftBehind& left, const std::string& dir, const std::string& id);

/// An exclusive flock on a run directory's ".lock", held while this process runs the run: the
/// run-directory side of "no run executes twice" (the catalogue's claim is the other side).
class DirectoryLock {
 public:
  DirectoryLock() = default;
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

  /// False when another process holds the lock. Throws RunError where the filesystem cannot
  /// lock (some parallel filesystems without flock support): the run directories must be on
  /// one that can. Once taken, the lock file holds `run`, the id of the run this process runs
  /// there (nothing when it is ""), for holder() to read.
  bool take(const std::string& dir, const std::string& run = "");

  /// take, tried again every 20 ms for up to `wait` while another process holds the lock.
  bool take_within(const std::string& dir, std::chrono::milliseconds wait, const std::string& run = "");

  /// The run the holder of `dir`'s lock named, which it runs there; "" when it named none (or
  /// is of a build before holders named their run), when nobody holds it (a holder empties the
  /// file as it lets go), or when the file cannot be read. A holder that was killed keeps its
  /// name there until the next one replaces it.
  static std::string holder(const std::string& dir);

 private:
  int fd_ = -1;
};

/// A run's record kept in its run directory (ExecuteOptions::record_in_run_dir). Each change
/// replaces state.json durably; the directory stays locked from the claim to the end.
class RunDirectoryLedger {
 public:
  RunDirectoryLedger(std::string dir, const Study& run, std::string id);
  RunDirectoryLedger(const RunDirectoryLedger&) = delete;
  RunDirectoryLedger& operator=(const RunDirectoryLedger&) = delete;

  /// Takes the run unless it is done (its record and results check out) or another process
  /// holds its directory. `prior` receives the last attempt's status ("" if none).
  catalog::Claim claim(const catalog::Provenance& who, std::string& prior,
                       std::vector<catalog::MetricRow>& metrics, std::vector<catalog::LoadRow>& curve,
                       std::string& results_file);
  void heartbeat(const stage::ProgressInfo& info);
  void checkpoint(const CheckpointRecord& added, const std::vector<std::string>& removed);
  void forget_checkpoints();
  void stop(const std::string& status, const std::string& error);
  /// The results file is complete on disk before the record says done, with its digest.
  void finish(const std::string& results_file, const std::vector<catalog::MetricRow>& metrics,
              const std::vector<catalog::LoadRow>& curve);

 private:
  std::string dir_;
  RunState state_;
  DirectoryLock lock_;
};

}  // namespace caldera
