#pragma once
// SIGINT, SIGTERM and SIGPIPE as requests to stop: the handler only records the signal; the running
// stage finishes its step, the runner writes a checkpoint and throws Interrupted. A repeated
// signal changes nothing (`caldera run --jobs` forwards its own to its workers, which may have
// had it already); SIGKILL stops a process at once, and its last checkpoint stays.

namespace caldera {

/// Installs the handlers (idempotent).
void install_stop_handlers();

/// The signal number received and not yet cleared, or 0.
int pending_stop_signal();

/// Forgets a received signal (for tests).
void clear_stop_signal();

/// "SIGTERM", "SIGINT", "SIGPIPE (...)", or "a signal".
const char* signal_name(int signal);

}  // namespace caldera
