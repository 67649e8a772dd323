#include "study/execute.hpp"

#include <hdf5.h>
#include <sqlite3.h>
#include <toml++/toml.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "build_info.inc"
#include "catalog/paths.hpp"
#include "core/error.hpp"
#include "io/files.hpp"
#include "io/hdf5.hpp"
#include "io/results.hpp"
#include "study/identity.hpp"
#include "study/run_directory.hpp"
#include "study/run_state.hpp"
#include "study/signals.hpp"
#include "study/slurm.hpp"
#include "study/sync.hpp"

namespace caldera {

catalog::Provenance build_provenance() {
  catalog::Provenance p;
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  p.host = host;
  p.pid = static_cast<std::int64_t>(getpid());
  p.git_commit = CALDERA_GIT_COMMIT;
  p.git_dirty = CALDERA_GIT_DIRTY != 0;
  p.build_type = CALDERA_BUILD_TYPE;
  p.compiler = CALDERA_COMPILER;
  unsigned major = 0, minor = 0, release = 0;
  H5get_libversion(&major, &minor, &release);
  p.libraries =
      "hdf5 " + std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(release) +
      ", sqlite " + sqlite3_libversion() + ", toml++ " + std::to_string(TOML_LIB_MAJOR) + "." +
      std::to_string(TOML_LIB_MINOR) + "." + std::to_string(TOML_LIB_PATCH) + ", nlohmann-json " +
      std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." + std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
      std::to_string(NLOHMANN_JSON_VERSION_PATCH);
  p.code_version = CALDERA_VERSION;
  return p;
}

catalog::ParameterRow parameter_row(const std::string& key, const ParamValue& value) {
  catalog::ParameterRow r{key, {}, ""};
  if (const auto* d = std::get_if<double>(&value)) {
    r.value = *d;
    r.kind = "real";
  } else if (const auto* i = std::get_if<std::int64_t>(&value)) {
    r.value = *i;
    r.kind = "integer";
  } else if (const auto* b = std::get_if<bool>(&value)) {
    r.value = std::int64_t{*b};
    r.kind = "boolean";
  } else if (const auto* s = std::get_if<std::string>(&value)) {
    r.value = *s;
    r.kind = "text";
  } else {
    r.value = format_value(value);
    r.kind = "list";
  }
  return r;
}

catalog::Value stored_default(const ParamSpec& spec) {
  if (!spec.fallback) return {};
  return parameter_row(spec.key, *spec.fallback).value;
}

std::vector<catalog::ParameterRow> parameter_rows(const ParamSet& params) {
  std::vector<catalog::ParameterRow> rows;
  for (const auto& [key, value] : params.resolved()) rows.push_back(parameter_row(key, value));
  return rows;
}

std::string run_written_for(const std::string& text) {
  const std::string line = std::string("\n") + kRunLine;
  const std::size_t at = text.find(line);
  if (at == std::string::npos) return "";
  const std::size_t from = at + line.size();
  return text.substr(from, text.find('\n', from) - from);
}

std::string run_study_file(const Study& run) {
  std::string text =
      "# The resolved parameters of one run, written by caldera when the run started; `caldera resume`\n"
      "# reads it back. Its run id is the run's.\n";
  text += std::string(kRunLine) + run_id(run.params) + "\n";
  text += "study.name = " + format_value(ParamValue{run.name}) + "\n";
  for (const auto& [key, value] : run.params.resolved()) {
    if (key == "study.name") continue;
    text += key + " = " + format_value(value) + "\n";
  }
  return text;
}

namespace {

/// Forwards progress and hands it to `beat` on the first update (so that `caldera status`
/// shows a run's stage from its start) and then every `every` (the heartbeat).
class Heartbeat final : public stage::ProgressSink {
 public:
  using Beat = std::function<void(const stage::ProgressInfo&)>;
  Heartbeat(Beat beat, std::chrono::seconds every, stage::ProgressSink* next)
      : beat_(std::move(beat)), every_(every), next_(next) {}
  void update(const stage::ProgressInfo& info) override {
    if (next_ != nullptr) next_->update(info);
    const auto now = std::chrono::steady_clock::now();
    if (beat_ && (first_ || now - last_ > every_)) {
      first_ = false;
      last_ = now;
      beat_(info);
    }
  }

 private:
  Beat beat_;
  std::chrono::seconds every_;
  stage::ProgressSink* next_;
  bool first_ = true;
  std::chrono::steady_clock::time_point last_;
};

/// Marks the run stopped in the catalogue or its run directory. When that fails too (the same
/// full disk), the run's own error must still reach the user: the record stays "running" with a
/// dead process, which the next `caldera run` (or `caldera submit`) takes over and resumes.
void record_stop(catalog::Catalog* catalog, RunDirectoryLedger* ledger, const std::string& id,
                 const std::string& status, const std::string& error) {
  try {
    if (catalog != nullptr) catalog->stop(id, status, error);
    if (ledger != nullptr) ledger->stop(status, error);
  } catch (const std::exception&) {
  }
}

/// Why a run may not start in `dir`, which another process holds for run `other`: two one-run
/// studies given the same --output DIR.
std::string another_runs_directory(const std::string& dir, const std::string& other) {
  return dir + " is the run directory of another run, " + other +
         ", which another process is running there; nothing was run. Write this run elsewhere (--output DIR)";
}

/// The run another process holds `dir` for, when that is not run `id`, or "". The holder names
/// its run in the lock file. One that names another run, or none, is given a second to let go
/// first: it may be a process that locked the directory for a moment to look at it. When it
/// does, `lock` takes the directory for this process (`taken`). A holder of an earlier build
/// names no run; another run's results file there says whose the directory is then.
std::string other_holder(const std::string& dir, DirectoryLock& lock, bool& taken, const std::string& id) {
  if (DirectoryLock::holder(dir) == id) return "";
  if (lock.take_within(dir, std::chrono::seconds(1), id)) {
    taken = true;
    return "";
  }
  std::string other = DirectoryLock::holder(dir);
  if (other.empty()) other = left_behind(dir).run;
  return other == id ? "" : other;
}

}  // namespace

std::vector<catalog::MetricRow> metric_rows(const stage::Metrics& m) {
  std::vector<catalog::MetricRow> rows;
  for (const stage::Metric& x : m.all()) rows.push_back({x.name, x.value, x.unit});
  return rows;
}

std::vector<catalog::LoadRow> load_rows(const stage::LoadCurve& c) {
  std::vector<catalog::LoadRow> rows;
  for (const stage::LoadSample& s : c.samples) {
    rows.push_back(
        {s.delta, s.fy, s.kinetic, s.work_trapdoor, s.work_gravity, s.time, s.step, s.work_viscous});
  }
  return rows;
}

std::string run_directory(const std::string& output, std::size_t runs, const std::string& id) {
  if (output == "none") return "";
  if (output.empty()) return "runs/" + id;
  return runs == 1 ? output : output + "/" + id;
}

namespace {

/// Whether `a` and `b` name one folder (the same path, or the same folder on disk).
bool same_folder(const std::string& a, const std::string& b) {
  if (a == b) return true;
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

/// Whether the folder holds a checkpoint (a sidecar, a set-aside or a half-written file is not one).
bool holds_checkpoints(const std::string& dir) {
  return !list_checkpoints((std::filesystem::path(dir) / "checkpoints").string()).empty();
}

/// Where a run that is not done goes on: in the folder its row records (`row.run_dir`, found as
/// recorded_path finds it) when its last attempt left checkpoints there and this one would write
/// elsewhere (another --output, another working folder), so that no attempt's work is left
/// behind. Returns that folder, as an absolute path (a relative one recorded from another working
/// folder is not found from this one), or "" to stay in `dir`.
std::string recorded_directory_to_follow(const ExecuteOptions& options, const catalog::RunRow& row,
                                         const std::string& dir) {
  const std::string there = catalog::recorded_path(options.catalog_path, row.run_dir);
  if (options.fresh || same_folder(there, dir) || !holds_checkpoints(there)) return "";
  // Only this run's own folder: a refused attempt records the folder of the run it found there.
  if (left_behind(there).run != row.id) return "";
  std::error_code ec;
  const std::filesystem::path absolute = std::filesystem::absolute(there, ec);
  return ec ? there : absolute.lexically_normal().string();
}

}  // namespace

std::string directory_problem(const std::string& dir, const std::string& id) {
  return dir.empty() ? "" : overwrite_problem(left_behind(dir), dir, id);
}

void execute_study(const std::vector<Study>& runs, const ExecuteOptions& options) {
  const auto notify = [&](const std::string& text) {
    if (options.notice) options.notice(text);
  };
  std::optional<catalog::Catalog> catalog;
  if (!options.catalog_path.empty()) catalog.emplace(options.catalog_path);
  catalog::Provenance who = build_provenance();
  std::vector<std::string> failures;
  // A --jobs worker: the --jobs process reports from the catalogue what its workers did.
  const bool worker = !options.failed_since.empty();
  // A run stopped before its attempt began: it counts as a failure, recorded failed with the
  // reason and no attempt (so that a --jobs process reports it once and its siblings do not
  // take it again), unless `record` is false (its row may belong to a live attempt, or to a
  // Slurm task).
  const auto not_run = [&](RunReport& report, const std::string& msg, bool record = true) {
    if (catalog && record) catalog->stop(report.id, "failed", msg);
    // A --jobs worker's reports go nowhere, and the --jobs process reads what the catalogue
    // holds: what is not recorded there, the worker says itself.
    if (!record && worker) notify(report.id + ": not run: " + msg);
    if (runs.size() == 1 && !worker) throw RunError(msg);
    report.outcome = Outcome::not_run;
    report.error = msg;
    failures.push_back(report.id + " (" + msg + ")");
    if (options.report) options.report(report);
  };
  // A run that may not start over what another attempt left in its directory.
  const auto refuse = [&](RunReport& report, const std::string& problem, const std::string& why) {
    not_run(report, problem + ", and " + why +
                        "; nothing was run or overwritten. Write this run elsewhere (--output DIR), or run "
                        "it over them with `caldera run --fresh`");
  };
  // The run directory's lock; a lock file that cannot be opened (an unwritable folder) or
  // locked fails the run before its attempt. Sets `taken`; false when the run was reported not run.
  // A run another process may be running (its row says running) is reported, not recorded.
  const auto lock_dir = [&](RunReport& report, const std::string& dir, DirectoryLock& lock, bool& taken,
                            bool record) {
    try {
      taken = lock.take(dir, report.id);
      return true;
    } catch (const RunError& e) {
      not_run(report, e.what(), record);
      return false;
    }
  };
  // What Slurm said of each job that runs of this study were given to (asked when first met):
  // its tasks' states, or what scontrol said when it could not answer.
  struct SlurmJob {
    std::map<std::string, slurm::TaskState> tasks;
    std::string error;
  };
  std::map<std::string, SlurmJob> slurm_jobs;
  for (const Study& run : runs) {
    // A stop signal that came after the last run finished, or before the first began, stops the
    // study here, before another run is claimed.
    if (const int sig = pending_stop_signal(); sig != 0 && options.execute) {
      throw Interrupted(sig, std::string("interrupted by ") + signal_name(sig) + " before run " +
                                 run_id(run.params) + " began");
    }
    who.threads = make_numerics(run.params).threads;
    RunReport report;
    report.run = &run;
    report.id = run_id(run.params);
    std::string dir = run_directory(options.output, runs.size(), report.id);
    if (catalog && !options.execute) {
      const std::optional<catalog::RunRow> row = catalog->find(report.id);
      const std::string status = row ? row->status : "absent";
      report.outcome = status == "done"     ? (options.done_before.count(report.id) != 0 ? Outcome::cache_hit
                                                                                         : Outcome::catalogued)
                       : status == "failed" ? Outcome::failed
                                            : Outcome::not_run;
      if (row) report.error = status == "failed" ? row->error : status;
      if (status == "done") {
        report.metrics = catalog->metrics_of(report.id);
        report.curve = catalog->load_curve_of(report.id);
        report.parameters = catalog->parameters_of(report.id);
        report.results_file = row->results_file;
      }
      if (status == "failed") failures.push_back(report.id + " (" + report.error + ")");
      if (options.report) options.report(report);
      continue;
    }
    std::string prior;  // the status of the run's last attempt
    std::optional<RunDirectoryLedger> ledger;
    if (options.record_in_run_dir) {
      if (dir.empty()) throw RunError(report.id + ": a run recorded in its run directory needs one");
      // A directory without a task's record may hold what a `caldera run` left there: finished
      // results are refused, an unfinished attempt of the run resumed.
      LeftBehind left;
      if (!options.fresh && !read_run_state(dir)) {
        left = left_behind(dir);
        if (const std::string problem = overwrite_problem(left, dir, report.id); !problem.empty()) {
          refuse(report, problem, "no task has recorded an attempt of it there");
          continue;
        }
      }
      ledger.emplace(dir, run, report.id);
      const catalog::Claim claim =
          ledger->claim(who, prior, report.metrics, report.curve, report.results_file);
      if (claim != catalog::Claim::claimed) {
        report.outcome = claim == catalog::Claim::done ? Outcome::cache_hit : Outcome::running_elsewhere;
        if (options.report) options.report(report);
        continue;
      }
      if (prior.empty() && left.run == report.id) prior = left.status;
    }
    DirectoryLock dir_lock;
    bool dir_locked = false;
    if (catalog) {
      catalog->add_run({report.id, run.name, run.path, dir, parameter_rows(run.params)});
      std::optional<catalog::RunRow> row = catalog->find(report.id);
      // What a Slurm task recorded in the run directory first: a run it finished is a cache hit.
      if (row && !row->run_dir.empty() && row->status != "done") {
        SyncReport taken;
        sync_run(*catalog, *row, taken);
        for (const std::string& p : taken.problems) notify(p);
        row = catalog->find(report.id);
      }
      if (row) prior = row->status;
      // The row names another folder than this attempt's: where the last attempt's checkpoints
      // are, this one goes on (recorded once it has claimed the run); else the row is made to
      // name this folder, without the last attempt's checkpoints, once it has.
      bool move_row = false;
      std::string followed;
      if (row && row->status != "done" && !ledger && row->slurm_job.empty() && !dir.empty() &&
          !row->run_dir.empty() &&
          !same_folder(catalog::recorded_path(options.catalog_path, row->run_dir), dir)) {
        move_row = true;
        followed = recorded_directory_to_follow(options, *row, dir);
        if (!followed.empty()) std::swap(dir, followed);  // `followed`: the folder not taken
      }
      bool elsewhere = false;
      if (row && row->status != "done" && !row->slurm_job.empty() && !options.without_slurm) {
        // Given to Slurm: not while its task is queued or running, nor while Slurm cannot say.
        // Each job is asked once, on its own, so that one job Slurm cannot answer for holds
        // back only its own runs.
        auto known = slurm_jobs.find(row->slurm_job);
        if (known == slurm_jobs.end()) {
          SlurmJob job;
          job.tasks = slurm::task_states({row->slurm_job}, &job.error);
          known = slurm_jobs.emplace(row->slurm_job, std::move(job)).first;
        }
        const std::string task = row->slurm_job + "_" + std::to_string(row->slurm_task);
        if (!known->second.error.empty()) {
          // Not recorded: the task may yet run it, and Slurm's answer decides.
          not_run(report,
                  "given to Slurm as task " + task + ", and Slurm does not answer (" + known->second.error +
                      "), so whether that task is queued or running is not known; run it once Slurm answers, "
                      "or, if no task of that job will run again (a catalogue taken off its cluster), with "
                      "`caldera run --without-slurm`",
                  false);
          continue;
        }
        const auto it = known->second.tasks.find(task);
        elsewhere = it != known->second.tasks.end() && slurm::active(it->second.state);
        if (elsewhere) {
          report.outcome = Outcome::running_elsewhere;
          report.error = "queued or running in Slurm as task " + task + " (" + it->second.state + ")";
          if (options.report) options.report(report);
          continue;
        }
      }
      std::error_code exists_ec;
      if (!elsewhere && row && row->status != "done" && !dir.empty() && std::filesystem::exists(dir, exists_ec)) {
        if (!lock_dir(report, dir, dir_lock, dir_locked, row->status != "running")) continue;
        elsewhere = !dir_locked;  // a task on this host has it
        // The catalogue does not say this run is running: the holder may be running another
        // run there (two one-run studies given the same --output DIR), and this one is then
        // refused with the reason rather than skipped as if it were running.
        if (elsewhere && row->status != "running") {
          const std::string other = other_holder(dir, dir_lock, dir_locked, report.id);
          if (!other.empty()) {
            not_run(report, another_runs_directory(dir, other));
            continue;
          }
          elsewhere = !dir_locked;
        }
      }
      if (elsewhere) {
        report.outcome = Outcome::running_elsewhere;
        if (options.report) options.report(report);
        continue;
      }
      // A run this catalogue never attempted may have a run directory another attempt left:
      // another catalogue's beside the same runs/ folder, or one without a catalogue. Its
      // finished results are not run over (below), and its checkpoints are resumed.
      // (A sibling --jobs worker that refused it already recorded it: claim() leaves it failed.)
      const bool refused_since = worker && row && row->status == "failed" && !row->ended_at.empty() &&
                                 row->ended_at >= options.failed_since;
      if (row && row->attempts == 0 && row->status != "done" && !dir.empty() && !refused_since) {
        const LeftBehind left = left_behind(dir);
        if (const std::string problem = overwrite_problem(left, dir, report.id);
            !problem.empty() && !options.fresh) {
          refuse(report, problem, "this catalogue (" + options.catalog_path + ") has no attempt of it");
          continue;
        }
        if (left.run == report.id && !left.status.empty()) prior = left.status;  // resumed
      }
      const catalog::Claim claim = catalog->claim(report.id, who, options.stale_seconds, options.failed_since);
      if (claim == catalog::Claim::claimed && move_row) {
        if (followed.empty()) {
          catalog->forget_checkpoints(report.id);
        } else {
          notify(report.id + ": its last attempt left its checkpoints in " + dir +
                 "; it goes on there, not in " + followed);
        }
        catalog->move_run_dir(report.id, dir);
      }
      if (claim == catalog::Claim::failed_since) {
        report.outcome = Outcome::failed;
        report.error = catalog->find(report.id)->error;
        failures.push_back(report.id + " (" + report.error + ")");
        if (options.report) options.report(report);
        continue;
      }
      if (claim != catalog::Claim::claimed) {
        report.outcome = claim == catalog::Claim::done ? Outcome::cache_hit : Outcome::running_elsewhere;
        if (claim == catalog::Claim::done) {
          report.metrics = catalog->metrics_of(report.id);
          report.curve = catalog->load_curve_of(report.id);
          report.parameters = catalog->parameters_of(report.id);
          report.results_file = catalog->find(report.id)->results_file;
          // The snapshots do not make another run: a cache hit has those it was run with.
          const catalog::Value asked =
              parameter_row("output.snapshots", run.params.real_list("output.snapshots")).value;
          for (const catalog::ParameterRow& p : report.parameters) {
            if (p.key != "output.snapshots" || p.value == asked ||
                !std::holds_alternative<std::string>(p.value))
              continue;
            notify(report.id + ": a cache hit, with the snapshots it was run with, output.snapshots = " +
                   std::get<std::string>(p.value) + ", not this study's " + std::get<std::string>(asked) +
                   " (snapshots do not change a run's id); to write those, run it again into another folder "
                   "without the catalogue (`--catalog none --output DIR`)");
          }
        }
        if (options.report) options.report(report);
        continue;
      }
    }
    if (!catalog && !ledger && !dir.empty()) {
      // Without a catalogue the directory's lock is all that keeps two processes out of it.
      std::error_code exists_ec;
      if (std::filesystem::exists(dir, exists_ec)) {
        if (!lock_dir(report, dir, dir_lock, dir_locked, true)) continue;
        const std::string other = dir_locked ? "" : other_holder(dir, dir_lock, dir_locked, report.id);
        if (!other.empty()) {
          not_run(report, another_runs_directory(dir, other));
          continue;
        }
        if (!dir_locked) {  // still held, by a process running this run
          report.outcome = Outcome::running_elsewhere;
          if (options.report) options.report(report);
          continue;
        }
      }
      const LeftBehind left = left_behind(dir);
      if (const std::string problem = overwrite_problem(left, dir, report.id);
          !problem.empty() && !options.fresh) {
        refuse(report, problem, "a run without a catalogue does not run over them");
        continue;
      }
      if (left.run == report.id) prior = left.status;
    }
    stage::ProgressSink* progress = options.progress ? options.progress(run, report.id) : nullptr;
    // The catalogue's heartbeat every 5 s; a run directory's record, a durable file write that
    // may go over a network filesystem, every 30 s.
    Heartbeat::Beat beat_to;
    if (catalog) {
      beat_to = [c = &*catalog, id = report.id](const stage::ProgressInfo& info) {
        c->heartbeat(id, std::string(info.stage), info.delta, info.fraction);
      };
    } else if (ledger) {
      beat_to = [l = &*ledger](const stage::ProgressInfo& info) { l->heartbeat(info); };
    }
    Heartbeat beat(beat_to, std::chrono::seconds(ledger ? 30 : 5), progress);
    RunOptions ro;
    ro.progress = &beat;
    ro.results_dir = dir;
    ro.checkpoints = checkpoint_policy(run.params, dir, report.id);
    if (catalog) {
      catalog::Catalog* c = &*catalog;
      const std::string id = report.id;
      ro.checkpoints.saved = [c, id](const CheckpointRecord& added, const std::vector<std::string>& removed) {
        // Records of files gone by other ways (set aside as damaged, or removed by a build that
        // deleted before it recorded) go with the ones this save removes.
        std::vector<std::string> gone = removed;
        for (const catalog::Catalog::CheckpointRow& row : c->checkpoints_of(id)) {
          if (io::gone_beside(row.path, added.path) &&
              std::find(gone.begin(), gone.end(), row.path) == gone.end())
            gone.push_back(row.path);
        }
        c->record_checkpoint(id, added.path, added.step, added.sha256, gone);
      };
    } else if (ledger) {
      ro.checkpoints.saved = [l = &*ledger](const CheckpointRecord& added, const std::vector<std::string>& removed) {
        l->checkpoint(added, removed);
      };
    }
    std::optional<io::Checkpoint> from;
    bool keep_interrupted = false;  // a refused checkpoint leaves the run resumable
    try {
      if (!dir.empty()) {
        const std::string ckdir = ro.checkpoints.directory;
        // A failed run resumes too: a full disk then costs nothing, and a numerical failure
        // recurs from its last checkpoint as it would from the start. Only --fresh, or a run
        // never attempted, starts over.
        const bool resumable = !options.fresh && (options.resume_any || prior == "running" ||
                                                  prior == "interrupted" || prior == "failed");
        if (resumable) {
          keep_interrupted = true;
          ResumePoint point = find_resume_point(ckdir, report.id);
          keep_interrupted = false;
          for (const std::string& n : point.notices) notify(report.id + ": " + n);
          if (point.checkpoint) {
            from = std::move(point.checkpoint);
            std::ostringstream msg;
            msg << report.id << ": resuming from " << point.path << " (stage " << from->stage << ", step "
                << from->step << ")";
            notify(msg.str());
          } else {
            notify(report.id + ": no usable checkpoint; starting from the first stage");
          }
        } else {
          // The records first, then the files: no record may name a file gone.
          if (catalog) catalog->forget_checkpoints(report.id);
          if (ledger) ledger->forget_checkpoints();
          remove_checkpoints(ckdir);
        }
        if (!from) {
          io::create_directories_durably(dir, "run directory");
          // Another process of this catalogue may hold the lock for a moment: one that found the
          // directory and locked it to learn whether a task on this host has the run, before its
          // claim told it that this process has. Wait for it to let go before taking the lock
          // for another process running the run (a run executed twice, or failed for that).
          if (!ledger && !dir_locked && !dir_lock.take_within(dir, std::chrono::seconds(10), report.id)) {
            const std::string other = DirectoryLock::holder(dir);
            if (!other.empty() && other != report.id) throw RunError(another_runs_directory(dir, other));
            throw RunError(dir + ": another process took the run directory meanwhile");
          }
          io::write_file_durably((std::filesystem::path(dir) / "run.toml").string(), run_study_file(run));
        }
      }
      ro.resume = from ? &*from : nullptr;
      report.result = run_study(run, ro);
    } catch (const Interrupted& e) {
      record_stop(catalog ? &*catalog : nullptr, ledger ? &*ledger : nullptr, report.id, "interrupted", e.what());
      throw;
    } catch (const std::exception& e) {
      record_stop(catalog ? &*catalog : nullptr, ledger ? &*ledger : nullptr, report.id,
                  keep_interrupted ? "interrupted" : "failed", e.what());
      if (runs.size() == 1 && !worker) throw;
      report.outcome = Outcome::failed;
      report.error = e.what();
      failures.push_back(report.id + " (" + report.error + ")");
      if (options.report) options.report(report);
      continue;
    }
    report.metrics = metric_rows(report.result.metrics);
    report.curve = load_rows(report.result.curve);
    report.results_file = report.result.results_file;
    try {
      if (catalog) catalog->finish(report.id, report.results_file, report.metrics, report.curve);
      if (ledger) ledger->finish(report.results_file, report.metrics, report.curve);
    } catch (const RunError& e) {
      // The run's results file is whole and marked done; its record is not. The study stops
      // here (the next runs could not be recorded either), with the run named: run again, it
      // resumes from its last checkpoint and is recorded then.
      const std::string why = (report.results_file.empty()
                                   ? std::string("finished")
                                   : std::string("finished, with its results in ") + report.results_file) +
                              ", but not recorded: " + e.what();
      record_stop(catalog ? &*catalog : nullptr, ledger ? &*ledger : nullptr, report.id, "failed", why);
      throw RunError(report.id + ": " + why +
                     "; `caldera run` again resumes it from its last checkpoint and records it");
    }
    if (options.report) options.report(report);
  }
  if (!failures.empty()) {
    std::string msg =
        std::to_string(failures.size()) + " of " + std::to_string(runs.size()) + " runs failed:";
    for (const std::string& f : failures) msg += "\n  " + f;
    throw RunsFailed(msg);
  }
}

}  // namespace caldera
