#include "engine/stop.hpp"

#include <atomic>
#include <csignal>

namespace xcsfarm::engine {
namespace {

std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the stop flag must be signal-safe");

}  // namespace

void request_stop(int signal_number) noexcept {
  int expected = 0;
  g_stop_signal.compare_exchange_strong(expected, signal_number == 0 ? SIGTERM : signal_number);
}

int stop_signal() noexcept {
  return g_stop_signal.load();
}

void clear_stop() noexcept {
  g_stop_signal.store(0);
}

void throw_if_stop_requested() {
  if (const int signal = g_stop_signal.load(std::memory_order_relaxed); signal != 0) {
    throw StopRequested{signal};
  }
}

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = [](int signal_number) { request_stop(signal_number); };
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace xcsfarm::engine
