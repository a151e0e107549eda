#pragma once
// Stop requests for running studies: SIGINT and SIGTERM (e.g. from a batch scheduler before its
// time limit) ask every running trial to checkpoint and stop at its next check.

namespace xcsfarm::engine {

// Asks every running study to stop at its next check (async-signal-safe: it only stores a flag).
void request_stop(int signal_number) noexcept;
// The signal that requested the stop, 0 when none.
int stop_signal() noexcept;
// Clears a stop request (for tests and for long-lived callers).
void clear_stop() noexcept;
// Installs handlers for SIGINT and SIGTERM that call request_stop().
void install_stop_handlers();

}  // namespace xcsfarm::engine
