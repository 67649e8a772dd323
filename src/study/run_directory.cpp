// A run's directory: what an earlier attempt left there, its lock, and the record of a run
// kept there instead of in the catalogue.

#include "study/run_directory.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

#include "core/error.hpp"
#include "io/files.hpp"
#include "io/hdf5.hpp"
#include "io/results.hpp"
#include "study/identity.hpp"

namespace caldera {

namespace {

/// The status a results file records ("running", "done", ...), or "" when there is none.
std::string results_status(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "results.h5").string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return "";
  try {
    io::quiet_hdf5_errors();
    const io::Handle f = io::open_file_read(path);
    return io::read_string_attribute(f.get(), "status", path);
  } catch (const RunError&) {
    return "";
  }
}

/// The Slurm ids of this process, from the environment a batch job runs in.
void slurm_ids(catalog::RunRecord& r) {
  const auto env = [](const char* name) {
    const char* v = std::getenv(name);
    return std::string(v == nullptr ? "" : v);
  };
  r.slurm_job = env("SLURM_ARRAY_JOB_ID").empty() ? env("SLURM_JOB_ID") : env("SLURM_ARRAY_JOB_ID");
  r.slurm_task = env("SLURM_ARRAY_TASK_ID").empty() ? -1 : std::atoll(env("SLURM_ARRAY_TASK_ID").c_str());
  r.slurm_restarts = std::atoll(env("SLURM_RESTART_COUNT").c_str());
}

}  // namespace

LeftBehind left_behind(const std::string& dir) {
  const std::string path = (std::filesystem::path(dir) / "results.h5").string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return {};
  try {
    ParamSet params;
    for (auto& [key, value] : io::read_parameters(path))
      params.set(key, std::move(value), ParamOrigin{path, 0});
    return {results_status(dir), run_id(params)};
  } catch (const std::exception&) {
    return {"unreadable", ""};  // a file there that is no run's results, as far as can be told
  }
}

/// Why a run may not start in `dir` over what another attempt left there, or "" when it may:
/// finished results of this run, or anything of another run's.
std::string overwrite_problem(const LeftBehind& left, const std::string& dir, const std::string& id) {
  if (left.status.empty()) return "";
  if (left.status == "unreadable") return dir + "/results.h5 cannot be read as the results of a run";
  if (left.run != id) {
    return dir + "/results.h5 holds the results of another run, " + left.run + " (" + left.status +
           "), not of run " + id;
  }
  if (left.status == "done") return dir + "/results.h5 holds the finished results of run " + id;
  return "";
}

DirectoryLock::~DirectoryLock() {
  if (fd_ < 0) return;
  // The run it names is no longer running there: a later reader finds none rather than a
  // holder that is gone (one killed keeps its name until the next holder replaces it).
  static_cast<void>(ftruncate(fd_, 0));
  close(fd_);  // releases the flock
}

bool DirectoryLock::take(const std::string& dir, const std::string& run) {
  if (fd_ >= 0) return true;  // held already
  const std::string path = (std::filesystem::path(dir) / ".lock").string();
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw RunError(path + ": cannot open the run's lock file: " + std::strerror(errno));
  if (flock(fd, LOCK_EX | LOCK_NB) == 0) {
    fd_ = fd;
    // The holder's run replaces the last holder's, as a line: holder() takes an id without its
    // newline (a write a full disk cut short) for none. It only words another process's
    // message, so a write that fails is let go; the lock is as good.
    if (ftruncate(fd, 0) == 0 && !run.empty()) {
      const std::string line = run + "\n";
      static_cast<void>(pwrite(fd, line.data(), line.size(), 0));
    }
    return true;
  }
  const int error = errno;
  close(fd);
  if (error == EWOULDBLOCK) return false;
  throw RunError(path + ": cannot lock the run directory (" + std::strerror(error) +
                 "); run directories must be on a filesystem with flock support");
}

bool DirectoryLock::take_within(const std::string& dir, std::chrono::milliseconds wait,
                                const std::string& run) {
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (!take(dir, run)) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

std::string DirectoryLock::holder(const std::string& dir) {
  std::ifstream in(std::filesystem::path(dir) / ".lock");
  std::string run;
  if (!in || !std::getline(in, run) || in.eof()) return "";  // none, or no newline after it
  return run;
}

RunDirectoryLedger::RunDirectoryLedger(std::string dir, const Study& run, std::string id)
    : dir_(std::move(dir)) {
  state_.record.id = std::move(id);
  state_.study = run.name;
  state_.study_file = run.path;
}

catalog::Claim RunDirectoryLedger::claim(const catalog::Provenance& who, std::string& prior,
                                         std::vector<catalog::MetricRow>& metrics,
                                         std::vector<catalog::LoadRow>& curve, std::string& results_file) {
  io::create_directories_durably(dir_, "run directory");
  if (!lock_.take(dir_, state_.record.id)) return catalog::Claim::running_elsewhere;
  catalog::RunRecord& r = state_.record;
  if (std::optional<RunState> old = read_run_state(dir_)) {
    if (old->record.id != r.id)
      throw RunError(run_state_path(dir_) + ": the record of run " + old->record.id + ", not " + r.id);
    prior = old->record.status;
    if (prior == "done") {
      if (done_record_problem(*old).empty()) {
        metrics = old->record.metrics;
        curve = old->record.curve;
        results_file = old->record.results_file;
        return catalog::Claim::done;
      }
      prior = "failed";  // its results are not what it recorded: run it again from its checkpoints
    }
    r.sequence = old->record.sequence;  // later records must outnumber it
    r.attempts = old->record.attempts;
    r.checkpoints = std::move(old->record.checkpoints);
  }
  r.status = "running";
  ++r.attempts;
  r.who = who;
  r.started_at = r.heartbeat_at = catalog::utc_now();
  r.ended_at.clear();
  r.error.clear();
  slurm_ids(r);
  write_run_state(dir_, state_);
  return catalog::Claim::claimed;
}

void RunDirectoryLedger::heartbeat(const stage::ProgressInfo& info) {
  catalog::RunRecord& r = state_.record;
  r.heartbeat_at = catalog::utc_now();
  r.stage = std::string(info.stage);
  r.delta = info.delta;
  r.fraction = info.fraction;
  write_run_state(dir_, state_);
}

void RunDirectoryLedger::checkpoint(const CheckpointRecord& added, const std::vector<std::string>& removed) {
  std::vector<catalog::CheckpointRow>& kept = state_.record.checkpoints;
  std::erase_if(kept, [&](const catalog::CheckpointRow& c) {
    return c.path == added.path || std::find(removed.begin(), removed.end(), c.path) != removed.end() ||
           io::gone_beside(c.path, added.path);
  });
  kept.push_back({added.path, added.step, added.sha256, catalog::utc_now()});
  write_run_state(dir_, state_);
}

void RunDirectoryLedger::forget_checkpoints() {
  state_.record.checkpoints.clear();
  write_run_state(dir_, state_);
}

void RunDirectoryLedger::stop(const std::string& status, const std::string& error) {
  state_.record.status = status;
  state_.record.error = error;
  state_.record.ended_at = catalog::utc_now();
  write_run_state(dir_, state_);
}

void RunDirectoryLedger::finish(const std::string& results_file,
                                const std::vector<catalog::MetricRow>& metrics,
                                const std::vector<catalog::LoadRow>& curve) {
  catalog::RunRecord& r = state_.record;
  r.status = "done";
  r.ended_at = r.heartbeat_at = catalog::utc_now();
  r.results_file = results_file;
  r.metrics = metrics;
  r.curve = curve;
  state_.results_sha256 = io::file_sha256(results_file);
  write_run_state(dir_, state_);
}

}  // namespace caldera
