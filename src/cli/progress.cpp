#include "cli/progress.hpp"

#include <cmath>
#include <string>

namespace caldera::cli {

double eta_seconds(double elapsed, double fraction_at_start, double fraction) {
  if (!(fraction > fraction_at_start) || fraction > 1.0 || !(elapsed > 0.0)) return std::nan("");
  return elapsed * (1.0 - fraction) / (fraction - fraction_at_start);
}

TerminalProgress::TerminalProgress(bool enabled) : enabled_(enabled) {}

TerminalProgress::~TerminalProgress() { finish(); }

void TerminalProgress::update(const stage::ProgressInfo& info) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (stage_ != info.stage) {
    stage_ = std::string(info.stage);
    stage_start_ = now;
    fraction_at_start_ = info.fraction;  // a resumed stage starts part way
  }
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  char eta[32] = "--";
  if (const double left = eta_seconds(elapsed, fraction_at_start_, info.fraction); std::isfinite(left)) {
    std::snprintf(eta, sizeof eta, "%.0f s", left);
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
