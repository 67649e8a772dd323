#pragma once
// Executing a study's runs against the catalogue: each run is registered (pending), claimed
// atomically, run, and recorded as done or failed, with a heartbeat while it runs. A run that
// is already done is a cache hit and does not execute; one that another live process runs is
// left to it. Many processes may execute the same study at once.

#include <functional>
#include <set>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"
#include "core/error.hpp"
#include "stage/stage.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

namespace caldera {

/// Where this build came from: git commit and dirty flag, build type, compiler, libraries.
catalog::Provenance build_provenance();

/// The typed catalogue row of one parameter's value (a boolean as 0 or 1, a list as its TOML).
catalog::ParameterRow parameter_row(const std::string& key, const ParamValue& value);

/// A declared parameter's plain default as the catalogue stores it; empty (monostate) for a
/// derived default.
catalog::Value stored_default(const ParamSpec& spec);

/// The typed catalogue rows of a run's resolved parameters.
std::vector<catalog::ParameterRow> parameter_rows(const ParamSet& params);

/// A run's metrics and load curve as the catalogue records them.
std::vector<catalog::MetricRow> metric_rows(const stage::Metrics& m);
std::vector<catalog::LoadRow> load_rows(const stage::LoadCurve& c);

/// executed: here; cache_hit: done before, not executed; running_elsewhere: another live process
/// has it; failed; catalogued: report-only mode found it done; not_run: report-only mode found
/// it neither done nor failed.
enum class Outcome { executed, cache_hit, running_elsewhere, failed, catalogued, not_run };

/// The summary of a study whose runs failed (each failure is in the catalogue too); thrown by
/// execute_study after the last run.
class RunsFailed : public RunError {
 public:
  using RunError::RunError;
};

struct RunReport {
  const Study* run = nullptr;
  std::string id;
  Outcome outcome = Outcome::executed;
  RunResult result;                         ///< when executed
  std::vector<catalog::MetricRow> metrics;  ///< the catalogued metrics (executed or cache hit)
  std::vector<catalog::LoadRow> curve;      ///< the load curve (executed, or catalogued)
  std::vector<catalog::ParameterRow> parameters;  ///< a catalogued run's, as it was catalogued
  std::string results_file;
  std::string error;  ///< when failed
};

/// The directory a run writes into: runs/<id> by default (`output` empty), `output` itself for
/// a study of one run and `output`/<id> for a sweep, none for "none".
std::string run_directory(const std::string& output, std::size_t runs, const std::string& id);

/// Why run `id` may not start in `dir` over what another attempt left there (finished results
/// of this run, anything of another run's), or "" when it may. A catalogue that has attempted
/// the run itself may: its own results are its to resume over.
std::string directory_problem(const std::string& dir, const std::string& id);

struct ExecuteOptions {
  std::string catalog_path;   ///< empty: no catalogue (every run executes)
  std::string output;         ///< "" runs/<id>; "none" no files; else DIR (DIR/<id> for a sweep)
  double stale_seconds = 60;  ///< a running run with an older heartbeat may be taken over
  /// Makes the progress sink for one run (may return null); called before each execution.
  std::function<stage::ProgressSink*(const Study&, const std::string& id)> progress;
  /// Called after each run, in order.
  std::function<void(const RunReport&)> report;
  /// False: execute nothing, only report what the catalogue holds for each run (done runs as
  /// cache hits, failed ones with their error, others as not run).
  bool execute = true;
  /// Discard a run's checkpoints and start it from its first stage.
  bool fresh = false;
  /// Resume from the newest usable checkpoint whatever the run's status (unless done);
  /// otherwise only interrupted runs and stale running ones resume.
  bool resume_any = false;
  /// Run the runs given to Slurm without asking it whether their tasks are queued or running (a
  /// catalogue taken off its cluster); otherwise such a run is left alone while its task is, or
  /// while Slurm does not answer.
  bool without_slurm = false;
  /// In report-only mode (execute false): the runs that were done before the workers started,
  /// reported as cache hits; the others done since as catalogued.
  std::set<std::string> done_before;
  /// Receives what a user should be told on the side (resumed from, checkpoint skipped, ...).
  std::function<void(const std::string&)> notice;
  /// Record each run in its run directory (state.json, see study/run_state.hpp) instead of the
  /// catalogue: how a Slurm array task runs, away from the SQLite file. The run directory is
  /// locked while the run executes (flock), so a second process skips it; a done record whose
  /// results file checks out is a cache hit. Needs `output` to name the run directory.
  bool record_in_run_dir = false;
  /// A run that failed at or after this time (utc_now's format) is reported as failed and not
  /// taken again; `run --jobs` gives its workers the time they were started, so that a run one
  /// of them failed is not retried by the next. Empty: a failed run resumes, as on any rerun.
  std::string failed_since;
};

/// The resolved parameters of a run as a study file of its own (dotted keys), which
/// `caldera resume` reads back; its run id is the run's, and a comment line names it
/// (kRunLine), so that an edit that makes it another run's can be told.
std::string run_study_file(const Study& run);

/// The comment line of run_study_file that names the run it was written for.
inline constexpr const char* kRunLine = "# run ";

/// The run a run_study_file text was written for, or "" where it names none (an older build's).
std::string run_written_for(const std::string& text);

/// Executes every run of `runs` not yet done. A run whose previous attempt was interrupted, or
/// died while running, resumes from its newest usable checkpoint (see find_resume_point). A run
/// that fails is recorded as failed; a study of one run then throws its RunError, a sweep goes
/// on with its other runs and throws a RunError listing the failed ones at the end. A stop
/// signal marks the run interrupted and rethrows Interrupted at once.
void execute_study(const std::vector<Study>& runs, const ExecuteOptions& options);

}  // namespace caldera
