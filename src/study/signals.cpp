#include "study/signals.hpp"

#include <csignal>

namespace caldera {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop(int signal) { g_signal = signal; }

}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_stop);
  std::signal(SIGTERM, on_stop);
  // The reader of the standard output went away (`caldera verify ... | head`, a pager quit): a
  // stop like the others, so that the run checkpoints and the reruns' temporary folder goes,
  // rather than the process dying in its next printf.
  std::signal(SIGPIPE, on_stop);
  // A write past RLIMIT_FSIZE then fails with EFBIG and is reported like a full disk, instead of
  // killing the process before it can say so.
  std::signal(SIGXFSZ, SIG_IGN);
}

int pending_stop_signal() { return g_signal; }

void clear_stop_signal() { g_signal = 0; }

const char* signal_name(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    case SIGPIPE:
      return "SIGPIPE (the output's reader went away)";
    default: return "a signal";
  }
}

}  // namespace caldera
