#pragma once
// Copies of this program as worker processes: `caldera run --jobs` (the copies share the
// catalogue and claim runs from it) and `caldera verify --jobs` (each copy verifies the runs it
// is given and writes one line of JSON a run).

#include <sys/types.h>

#include <functional>
#include <string>
#include <vector>

namespace caldera::cli {

/// This process's arguments without the options named in `drop`, each with its one value,
/// whether given as `--opt VALUE` or `--opt=VALUE` (a short name such as "-j" as `-j VALUE` or
/// `-jVALUE`).
std::vector<std::string> arguments_without(char** argv, const std::vector<std::string>& drop);

/// One worker: its arguments (argv[0] first), the file its standard output goes to, created or
/// truncated ("" for /dev/null), and the file its standard error goes to ("" for this process's).
struct WorkerSpec {
  std::vector<std::string> words;
  std::string stdout_path;
  std::string stderr_path;
};

/// Starts each worker as a copy of this program (/proc/self/exe). The copies share the cores:
/// unless OMP_NUM_THREADS is set, each gets OMP_NUM_THREADS = max(1, cores / workers), which a
/// run whose numerics.threads is 0 (every core) takes instead of every core. An explicit
/// numerics.threads still wins; the thread count never changes a run's bits. Throws RunError
/// when one cannot start, after stopping (SIGTERM) and waiting for those already started.
std::vector<pid_t> start_workers(const std::vector<WorkerSpec>& workers);

struct WorkersEnded {
  bool all_ok = true;         ///< every worker exited 0 (or was stopped by the signal forwarded to it)
  int stop_signal = 0;        ///< the stop signal this process received meanwhile, 0 if none
  std::vector<int> statuses;  ///< each worker's wait status, in the order started (-1: not known)
};

/// How a worker ended, from its wait status: "exited with status 2", "was killed by SIGKILL".
std::string describe_end(int status);

/// Waits for every worker, calling `poll` (when given) every tenth of a second and once after
/// the last has exited. A blocking waitpid would not see a stop signal, since the stop handlers
/// restart it; so a stop signal that comes meanwhile is forwarded to every worker still running
/// (a scheduler or `kill PID` may have signalled only this process), once, and this waits for
/// them to stop.
WorkersEnded wait_workers(std::vector<pid_t> workers, const std::function<void()>& poll = {});

}  // namespace caldera::cli
