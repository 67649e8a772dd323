#include "cli/workers.hpp"

#include <fcntl.h>
#include <omp.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>

#include "core/error.hpp"
#include "study/signals.hpp"

namespace caldera::cli {

std::vector<std::string> arguments_without(char** argv, const std::vector<std::string>& drop) {
  std::vector<std::string> words;
  for (char** a = argv; *a != nullptr; ++a) {
    const std::string w = *a;
    bool dropped = false;
    for (const std::string& d : drop) {
      if (w == d) {
        if (a[1] != nullptr) ++a;  // and its value
        dropped = true;
        break;
      }
      if (d.rfind("--", 0) == 0 && w.rfind(d + "=", 0) == 0) {
        dropped = true;
        break;
      }
      if (d.size() == 2 && d[0] == '-' && w.size() > 2 && w.rfind(d, 0) == 0) {  // -j4: a short one joined
        dropped = true;
        break;
      }
    }
    if (!dropped) words.push_back(w);
  }
  return words;
}

std::vector<pid_t> start_workers(const std::vector<WorkerSpec>& workers) {
  // Everything a child needs is built before forking: it only redirects and execs.
  std::vector<std::string> env_words;
  for (char** e = environ; *e != nullptr; ++e) env_words.emplace_back(*e);
  if (std::getenv("OMP_NUM_THREADS") == nullptr) {
    const int each = std::max(1, omp_get_num_procs() / std::max<int>(1, static_cast<int>(workers.size())));
    env_words.push_back("OMP_NUM_THREADS=" + std::to_string(each));
  }
  std::vector<char*> env;
  for (auto& w : env_words) env.push_back(w.data());
  env.push_back(nullptr);

  std::vector<pid_t> started;
  const auto give_up = [&](const std::string& why) {
    for (const pid_t pid : started) kill(pid, SIGTERM);
    for (const pid_t pid : started) {
      int status = 0;
      while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
      }
    }
    throw RunError("cannot start the worker processes: " + why);
  };
  for (const WorkerSpec& spec : workers) {
    std::vector<std::string> words = spec.words;
    std::vector<char*> args;
    for (auto& w : words) args.push_back(w.data());
    args.push_back(nullptr);
    const char* out = spec.stdout_path.empty() ? "/dev/null" : spec.stdout_path.c_str();
    const int fd = open(out, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) give_up(std::string(out) + ": " + std::strerror(errno));
    int err = -1;
    if (!spec.stderr_path.empty()) {
      err = open(spec.stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (err < 0) {
        close(fd);
        give_up(spec.stderr_path + ": " + std::strerror(errno));
      }
    }
    const pid_t pid = fork();
    if (pid == 0) {
      dup2(fd, STDOUT_FILENO);  // dup2 clears O_CLOEXEC on the copy
      if (err >= 0) dup2(err, STDERR_FILENO);
      execve("/proc/self/exe", args.data(), env.data());
      _exit(127);
    }
    const int fork_errno = errno;
    close(fd);
    if (err >= 0) close(err);
    if (pid < 0) give_up(std::string("fork: ") + std::strerror(fork_errno));
    started.push_back(pid);
  }
  return started;
}

WorkersEnded wait_workers(std::vector<pid_t> workers, const std::function<void()>& poll) {
  WorkersEnded ended;
  ended.statuses.assign(workers.size(), -1);
  bool forwarded = false;
  std::size_t running = workers.size();
  while (running > 0) {
    if (const int sig = pending_stop_signal(); sig != 0 && !forwarded) {
      for (const pid_t child : workers)
        if (child > 0) kill(child, sig);
      forwarded = true;
      ended.stop_signal = sig;
    }
    for (std::size_t w = 0; w < workers.size(); ++w) {
      pid_t& child = workers[w];
      if (child <= 0) continue;
      int status = 0;
      const pid_t r = waitpid(child, &status, WNOHANG);
      if (r == child || (r < 0 && errno != EINTR)) {  // it exited (or is not ours to wait for)
        if (r == child) ended.statuses[w] = status;
        if (r == child && WIFEXITED(status) && WEXITSTATUS(status) != 0) ended.all_ok = false;
        if (r == child && WIFSIGNALED(status) && !forwarded) ended.all_ok = false;  // killed, not stopped
        child = 0;
        --running;
      }
    }
    if (poll) poll();
    if (running == 0) break;
    const timespec tenth{0, 100'000'000};
    nanosleep(&tenth, nullptr);  // a signal ends it early
  }
  if (ended.stop_signal == 0) ended.stop_signal = pending_stop_signal();
  return ended;
}

std::string describe_end(int status) {
  if (status < 0) return "ended, and how is not known";
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const char* name = sigabbrev_np(WTERMSIG(status));
    return std::string("was killed by ") +
           (name != nullptr ? std::string("SIG") + name : "signal " + std::to_string(WTERMSIG(status)));
  }
  return "ended with wait status " + std::to_string(status);
}

}  // namespace caldera::cli
