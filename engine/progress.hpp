#pragma once
// A study run's progress and its log (DIR/run.log): every line goes to the log with a UTC time
// stamp; on the terminal either the same lines or one live line redrawn every second (trials done,
// running, failed, iterations per second, ETA).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <fstream>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

namespace xcsfarm::engine {

// The time now as "YYYY-MM-DDTHH:MM:SSZ".
std::string utc_now();
// `v` with `digits` digits after the point.
std::string fixed(double v, int digits);

class Progress {
 public:
  // Appends to the log at `log_path`; prints on `out` (null: nothing), live when `live`.
  // `total_iterations` of the run's trials, `done_iterations` of them done before it starts.
  Progress(const std::string& log_path, std::ostream* out, bool live, std::int64_t total_iterations,
           std::int64_t done_iterations, int trials);
  ~Progress();

  // Ends the live line (idempotent).
  void stop();
  // One line; `important` ones also interrupt the live line.
  void line(const std::string& text, bool important = false);

  void add_iterations(std::int64_t n) { iterations_ += n; }
  void started() { ++running_; }
  void finished(bool ok) {
    --running_;
    ++(ok ? done_ : failed_);
  }
  void interrupted() { --running_; }

 private:
  using Clock = std::chrono::steady_clock;
  std::string status_line() const;
  void redraw_loop();

  std::mutex mutex_;
  std::condition_variable wake_;
  std::ofstream log_;
  std::ostream* out_;
  bool live_;
  std::int64_t total_;
  int trials_;
  Clock::time_point started_;
  std::int64_t at_start_;
  std::atomic<std::int64_t> iterations_{0};
  std::atomic<int> running_{0}, done_{0}, failed_{0};
  bool stopped_ = false;
  std::thread monitor_;
};

}  // namespace xcsfarm::engine
