#pragma once
// The commands that take a study beyond one machine: `caldera submit` (a Slurm job array of the
// runs not done), `caldera task` (what each array task runs), and `caldera sync` (the runs'
// own records into the catalogue).

#include <string>
#include <vector>

#include "catalog/catalog.hpp"

namespace caldera::cli {

struct SubmitArgs {
  std::string path;
  std::vector<std::string> overrides;
  std::string catalog = "caldera.db";
  std::string output;  ///< where the run directories go (default ./runs)
  std::vector<std::string> slurm_options;
  std::vector<std::string> prologue;
  int runs_per_task = 1;
  std::string time = "60";
  int cpus = 1;
  std::string memory;
  int signal_lead = 120;
  bool dry_run = false;
  bool fresh = false;  ///< discard the runs' checkpoints and records first
};

int submit_command(const SubmitArgs& args);

/// Runs each run directory's run (its run.toml), recording it in the directory. Exit status as
/// `caldera run`'s: 0 all done, 1 a run failed, 128 + the signal when one stopped it.
int task_command(const std::vector<std::string>& run_dirs);

int sync_command(const std::string& catalog, const std::string& study);

/// The sync that `status`, `query` and `table` do first, when the catalogue has runs in run
/// directories; what it could not take in is said on stderr.
void sync_quietly(catalog::Catalog& catalog, const std::string& study = "");

/// Refuses, as bad input, a study given to `caldera status` or `caldera sync` as a file's path
/// (it takes study.name) when no run belongs to a study of that name.
void check_study_name(catalog::Catalog& catalog, const std::string& study, const std::string& command);

/// Refuses, as bad input, a study name (not "") of which the catalogue at `path` holds no run,
/// naming the studies it does hold: a misspelt name, most likely.
void check_study_known(catalog::Catalog& catalog, const std::string& path, const std::string& study,
                       const std::string& command);

}  // namespace caldera::cli
