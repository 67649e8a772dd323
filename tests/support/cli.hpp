#pragma once
// Test helper: the `caldera` binary run as a child process in a fresh temporary folder, with
// stdout and stderr captured separately (the end-to-end tests of tests/cli/).

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace caldera::testing {

namespace fs = std::filesystem;

/// A small Drucker-Prager box lowered 3 mm: a few seconds, checkpointing every 100 steps, with
/// two snapshots, for the tests that stop a run midway and resume it.
const char* const kLowering = R"([study]
name = "lowering"
[scene]
L = 0.1
H = 0.05
B = 0.04
dx = 0.005
[material]
model = "drucker-prager"
E = 1.0e6
softening = true
phi0 = 40.0
phir = 30.0
psi0 = 10.0
[stages.lowering]
speed = 0.01
delta_max = 0.003
[numerics]
threads = 1
[output]
snapshots = [0.001, 0.002]
checkpoint_steps = 100
)";


struct Outcome {
  int status = -1;  ///< the exit status; 128 + the signal if the child was killed
  std::string out;
  std::string err;
};

inline std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Every entry under `dir`, recursively, sorted.
inline std::vector<fs::path> listing(const fs::path& dir) {
  std::vector<fs::path> entries;
  for (const auto& e : fs::recursive_directory_iterator(dir)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  return entries;
}

// Each test gets a directory for the study (the child's cwd) and one for the captured output,
// so that the study directory holds nothing but what the test and the child put there.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::path(::testing::TempDir()) /
            (std::string("caldera_") + info->test_suite_name() + "_" + info->name());
    fs::remove_all(root_);
    dir_ = root_ / "study";
    capture_ = root_ / "capture";
    fs::create_directories(dir_);
    fs::create_directories(capture_);
    path_ = (dir_ / "study.toml").string();
  }
  void TearDown() override { fs::remove_all(root_); }

  std::string write(const std::string& text) {
    std::ofstream(path_) << text;
    return path_;
  }

  /// Runs `caldera args...` in `dir_` with stdin from /dev/null and waits for it.
  Outcome run(const std::vector<std::string>& args) {
    const pid_t pid = start(args, "run");
    Outcome o;
    if (pid < 0) return o;
    o.status = wait_exit(pid);
    o.out = slurp(capture_ / "run.out");
    o.err = slurp(capture_ / "run.err");
    return o;
  }

  /// Starts `caldera args...` in `dir_` without waiting; its stdout and stderr go to
  /// capture_/<tag>.out and .err.
  pid_t start(const std::vector<std::string>& args, const std::string& tag, long file_limit = 0,
              const std::vector<std::pair<std::string, std::string>>& env = {}) {
    const std::string out_path = (capture_ / (tag + ".out")).string();
    const std::string err_path = (capture_ / (tag + ".err")).string();
    const std::string cwd = dir_.string();
    std::vector<std::string> words = {CALDERA_BINARY};
    words.insert(words.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      const int in = open("/dev/null", O_RDONLY);
      const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (in < 0 || out < 0 || err < 0 || chdir(cwd.c_str()) != 0) _exit(126);
      dup2(in, STDIN_FILENO);
      dup2(out, STDOUT_FILENO);
      dup2(err, STDERR_FILENO);
      for (const auto& [key, value] : env) setenv(key.c_str(), value.c_str(), 1);
      if (file_limit > 0) {  // no file may grow past this: a full disk, as the process sees it
        const rlimit r{static_cast<rlim_t>(file_limit), static_cast<rlim_t>(file_limit)};
        setrlimit(RLIMIT_FSIZE, &r);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
    return pid;
  }

  /// Waits for a child started by start(): its exit status, 128 + the signal that killed it,
  /// or -1.
  static int wait_exit(pid_t pid) {
    int status = 0;
    if (waitpid(pid, &status, 0) != pid) return -1;
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  }

  /// Runs `caldera run <file> extra...` (file: path_ unless given) and checks that it is refused
  /// as bad input with `message`, printing nothing on stdout and writing nothing: afterwards the
  /// child's working directory holds the study file written by the test, if any, and no more.
  void expect_refused(const std::vector<std::string>& extra, const std::string& message,
                      const std::string& file = "") {
    std::vector<std::string> args = {"run", file.empty() ? path_ : file};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<fs::path> only;
    if (fs::exists(path_)) only.push_back(path_);
    const Outcome o = run(args);
    EXPECT_EQ(o.status, 2);
    EXPECT_EQ(o.err, "caldera: error: " + message + "\n");
    EXPECT_EQ(o.out, "");
    EXPECT_EQ(listing(dir_), only) << "the run wrote into its working directory";
  }

  fs::path root_;
  fs::path dir_;      ///< the study's folder and the child's working directory
  fs::path capture_;  ///< where the child's stdout and stderr go
  std::string path_;  ///< the study file, for the expected messages
};

}  // namespace caldera::testing
