#pragma once
// A one-line progress display on a terminal (stderr); silent when stderr is not a terminal.

#include <chrono>
#include <cstdio>

#include "stage/stage.hpp"

namespace caldera::cli {

class TerminalProgress final : public stage::ProgressSink {
 public:
  /// Active only when `enabled` (normally: stderr is a terminal).
  explicit TerminalProgress(bool enabled);
  ~TerminalProgress() override;
  void update(const stage::ProgressInfo& info) override;
  /// Clears the line so that what follows starts at column 0.
  void finish();

 private:
  bool enabled_;
  bool dirty_ = false;
  std::chrono::steady_clock::time_point stage_start_;
  std::string stage_;
};

}  // namespace caldera::cli
