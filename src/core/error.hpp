#pragma once
// Errors thrown by library code. Only `main` catches them and turns them into messages and exit
// codes: InputError → exit 2 (nothing was run or written), RunError → exit 1, Interrupted →
// 128 + the signal.

#include <stdexcept>
#include <string>

namespace caldera {

/// Bad input: a study file, a `--set` override or a command-line value that cannot be used.
/// The message already names the source (file, and line where known), the key and what was
/// expected, e.g. "quick.toml:7: scene.dx: expected a number > 0 (m), got -0.004".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run that started and could not finish (no convergence, numerical failure, I/O failure).
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A run stopped by a signal (SIGINT, SIGTERM) after writing a checkpoint to resume from.
/// `main` exits with 128 + the signal number.
class Interrupted : public std::runtime_error {
 public:
  Interrupted(int signal, const std::string& what) : std::runtime_error(what), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

}  // namespace caldera
