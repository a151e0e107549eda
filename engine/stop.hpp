#pragma once
// Stop requests for running studies and commands: SIGINT and SIGTERM (e.g. from a batch scheduler
// before its time limit) ask every running trial to checkpoint and stop at its next check. Every
// loop that can run longer than a second checks: the scheduler between a trial's learning
// stretches (engine/study.hpp) and, through throw_if_stop_requested(), learning, drawing the test
// tasks, the offline test, the single movement, merging and exporting results, and the fit and
// reach commands' loops.

namespace xcsfarm::engine {

// Asks every running study to stop at its next check (async-signal-safe: it only stores a flag).
void request_stop(int signal_number) noexcept;
// The signal that requested the stop, 0 when none.
int stop_signal() noexcept;
// Clears a stop request (for tests and for long-lived callers).
void clear_stop() noexcept;
// Installs handlers for SIGINT and SIGTERM that call request_stop().
void install_stop_handlers();

// What a long loop throws when it finds a stop request. Deliberately not a std::exception: code
// that turns failures into messages (catch (const std::exception&)) must not mistake a stop for
// one; whoever can checkpoint catches it, and the command line turns it into exit code 128 + the
// signal.
struct StopRequested {
  int signal = 0;
};

// Throws StopRequested when a stop was requested (one relaxed atomic load otherwise).
void throw_if_stop_requested();

// The same every `period`-th call of a loop, as `count % period == 0` (period a power of two):
// cheap enough for the innermost loops.
inline void check_stop_every(long long count, long long period) {
  if ((count & (period - 1)) == 0) throw_if_stop_requested();
}

}  // namespace xcsfarm::engine
