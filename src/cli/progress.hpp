#pragma once
// A one-line progress display on a terminal (stderr); silent when stderr is not a terminal.

#include <chrono>
#include <cstdio>

#include "stage/stage.hpp"

namespace caldera::cli {

/// Seconds left of a stage that has gone from `fraction_at_start` (where this process took it
/// up: above 0 after a resume) to `fraction` in `elapsed` seconds, at that pace; NaN until it
/// has moved.
double eta_seconds(double elapsed, double fraction_at_start, double fraction);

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
  double fraction_at_start_ = 0.0;
  std::string stage_;
};

}  // namespace caldera::cli
