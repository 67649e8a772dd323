#pragma once
// Executing a study's runs against the catalogue: each run is registered (pending), claimed
// atomically, run, and recorded as done or failed, with a heartbeat while it runs. A run that
// is already done is a cache hit and does not execute; one that another live process runs is
// left to it. Many processes may execute the same study at once.

#include <functional>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"
#include "stage/stage.hpp"
#include "study/runner.hpp"
#include "study/study.hpp"

namespace caldera {

/// Where this build came from: git commit and dirty flag, build type, compiler, libraries.
catalog::Provenance build_provenance();

/// The typed catalogue rows of a run's resolved parameters.
std::vector<catalog::ParameterRow> parameter_rows(const ParamSet& params);

enum class Outcome { executed, cache_hit, running_elsewhere, failed };

struct RunReport {
  const Study* run = nullptr;
  std::string id;
  Outcome outcome = Outcome::executed;
  RunResult result;                         ///< when executed
  std::vector<catalog::MetricRow> metrics;  ///< the catalogued metrics (executed or cache hit)
  std::string results_file;
  std::string error;  ///< when failed
};

struct ExecuteOptions {
  std::string catalog_path;   ///< empty: no catalogue (every run executes)
  std::string output;         ///< "" runs/<id>; "none" no files; else DIR (DIR/<id> for a sweep)
  double stale_seconds = 60;  ///< a running run with an older heartbeat may be taken over
  /// Makes the progress sink for one run (may return null); called before each execution.
  std::function<stage::ProgressSink*(const Study&, const std::string& id)> progress;
  /// Called after each run, in order.
  std::function<void(const RunReport&)> report;
};

/// Executes every run of `runs` not yet done. A run that fails is recorded as failed; a study of
/// one run then throws its RunError, a sweep goes on with its other runs and throws a RunError
/// listing the failed ones at the end.
void execute_study(const std::vector<Study>& runs, const ExecuteOptions& options);

}  // namespace caldera
