#pragma once
// Handing a study's runs to Slurm: the batch script of a job array whose tasks each run a few
// runs with `caldera task`, its submission, and the state Slurm reports for each task. Slurm is
// reached only through its commands (sbatch, squeue, scontrol, scancel), as a user would.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace caldera::slurm {

struct ArrayJob {
  std::string caldera;        ///< the binary the tasks run (absolute)
  std::string workdir;        ///< the tasks' working directory (absolute)
  std::string manifest;       ///< one line per task: the run directories it runs
  std::string log_dir;        ///< where each task's stdout and stderr go
  std::string name;           ///< the job's name
  std::size_t tasks = 0;
  std::string time = "60";    ///< sbatch --time (minutes, or [D-]HH:MM:SS)
  int cpus = 1;               ///< cpus per task; OMP_NUM_THREADS follows it
  std::string memory;         ///< sbatch --mem; empty: the partition's default
  int signal_lead = 120;      ///< SIGTERM this many seconds before the time limit
  std::vector<std::string> options;  ///< further sbatch options, each its own #SBATCH line
  std::vector<std::string> prologue; ///< shell lines each task runs first (module loads, ...)
};

/// The job array's batch script. Each task runs its runs with `caldera task`, forwarding
/// SIGTERM to it; a task that stopped on SIGTERM while its job was still running (the time
/// limit is near, or `scancel --batch --signal=TERM`) requeues itself to resume from its
/// checkpoint, while a cancelled one, or one at its time limit, is left alone.
std::string batch_script(const ArrayJob& job);

/// sbatch exited with an error: it took no job.
struct SbatchRefused : RunError {
  using RunError::RunError;
};

/// Submits the script with `sbatch --parsable`; returns the job id, which sbatch prints once
/// Slurm has the job (`notice`, if given, receives what else it said, or how it ended badly).
/// Without a job id: throws SbatchRefused with what sbatch said when it exited with an error,
/// and RunError when it exited 0 or was killed (the job may then be queued).
std::string submit(const std::string& script_path, std::string* notice = nullptr);

struct TaskState {
  std::string state;  ///< PENDING, RUNNING, COMPLETED, CANCELLED, TIMEOUT, FAILED, ...
  std::int64_t restarts = 0;
};

/// The state Slurm holds of every task of these array jobs, keyed "JOB_TASK", from
/// `scontrol show job` (jobs the controller has forgotten are absent). When scontrol fails for
/// another reason (no Slurm here, a controller that does not answer), `error` (if given)
/// receives what it said and the job's tasks are absent too.
std::map<std::string, TaskState> task_states(const std::vector<std::string>& jobs, std::string* error = nullptr);

/// Seconds of a time limit written as sbatch --time takes it ("minutes", "minutes:seconds",
/// "hours:minutes:seconds", "days-hours", "days-hours:minutes", "days-hours:minutes:seconds");
/// -1 when it is none of these.
long time_limit_seconds(const std::string& text);

/// Whether a task in this state will still run (or runs): pending, running, requeued, ...
bool active(const std::string& state);

/// Runs a command line through the shell; its exit status and stdout (stderr joined to it).
int shell(const std::string& command, std::string& output);

/// The text quoted for a POSIX shell.
std::string shell_quote(const std::string& text);

}  // namespace caldera::slurm
