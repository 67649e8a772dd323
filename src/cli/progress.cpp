#include "cli/progress.hpp"

#include <cmath>
#include <string>

namespace caldera::cli {

TerminalProgress::TerminalProgress(bool enabled) : enabled_(enabled) {}

TerminalProgress::~TerminalProgress() { finish(); }

void TerminalProgress::update(const stage::ProgressInfo& info) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (stage_ != info.stage) {
    stage_ = std::string(info.stage);
    stage_start_ = now;
  }
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  char eta[32] = "--";
  if (info.fraction > 0.0 && info.fraction <= 1.0) {
    std::snprintf(eta, sizeof eta, "%.0f s", elapsed * (1.0 - info.fraction) / info.fraction);
  }
  std::fprintf(stderr, "\r\033[K[%s] step %ld  delta %.4g m  F_y %.6g N/m  %s  ETA %s", stage_.c_str(),
               info.step, info.delta, info.fy, info.detail.c_str(), eta);
  std::fflush(stderr);
  dirty_ = true;
}

void TerminalProgress::finish() {
  if (enabled_ && dirty_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    dirty_ = false;
  }
}

}  // namespace caldera::cli
