#pragma once
// `caldera run` and `caldera resume`: a study's runs in this process, or in `--jobs` worker
// processes that share the catalogue.

#include <string>
#include <vector>

namespace caldera::cli {

struct RunArgs {
  std::string path;
  std::vector<std::string> overrides;
  std::string format = "text";
  std::string output;
  std::string catalog = "caldera.db";
  bool dry_run = false;
  int jobs = 1;
  bool progress = true;
  bool fresh = false;        ///< discard checkpoints, start over
  bool resume_any = false;   ///< `caldera resume`: continue whatever the status
  bool without_slurm = false;  ///< run the runs given to Slurm without asking it (ExecuteOptions)
  std::string failed_since;  ///< a `--jobs` worker's: runs failed since then are not retried
};

/// `caldera run STUDY`: runs (or resumes) the study's runs that are not done and reports them.
/// `argv` is this process's own command line, which `--jobs` starts again for each worker.
int run_command(const RunArgs& args, char** argv);

/// `caldera resume RUN`: the run's own study file (run.toml in its directory), resumed from its
/// newest usable checkpoint.
int resume_command(RunArgs args, const std::string& id, char** argv);

}  // namespace caldera::cli
