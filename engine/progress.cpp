#include "engine/progress.hpp"

#include <ctime>
#include <iomanip>
#include <sstream>
#include <stdexcept>

namespace xcsfarm::engine {
namespace {

std::string format_duration(double seconds) {
  if (!(seconds >= 0.0) || seconds > 1e8) return "?";
  const auto s = static_cast<long>(seconds + 0.5);
  std::ostringstream out;
  if (s >= 3600)
    out << s / 3600 << "h" << std::setw(2) << std::setfill('0') << (s % 3600) / 60 << "m";
  else if (s >= 60)
    out << s / 60 << "m" << std::setw(2) << std::setfill('0') << s % 60 << "s";
  else
    out << s << "s";
  return out.str();
}

}  // namespace

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

Progress::Progress(const std::string& log_path, std::ostream* out, bool live,
                   std::int64_t total_iterations, std::int64_t done_iterations, int trials)
    : log_(log_path, std::ios::app),
      out_(out),
      live_(live),
      total_(total_iterations),
      trials_(trials),
      started_(Clock::now()),
      at_start_(done_iterations) {
  if (!log_) throw std::runtime_error("cannot open the run log " + log_path);
  iterations_ = done_iterations;
  if (live_ && out_ != nullptr) monitor_ = std::thread([this] { redraw_loop(); });
}

Progress::~Progress() {
  stop();
}

void Progress::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) return;
    stopped_ = true;
  }
  wake_.notify_all();
  if (monitor_.joinable()) monitor_.join();
  if (live_ && out_ != nullptr) {
    std::lock_guard<std::mutex> lock(mutex_);
    *out_ << "\r" << status_line() << "\n" << std::flush;
  }
}

void Progress::line(const std::string& text, bool important) {
  std::lock_guard<std::mutex> lock(mutex_);
  log_ << utc_now() << " " << text << "\n" << std::flush;
  if (out_ == nullptr) return;
  if (!live_) {
    *out_ << text << "\n" << std::flush;
  } else if (important) {
    *out_ << "\r\033[K" << text << "\n" << std::flush;
  }
}

std::string Progress::status_line() const {
  const double elapsed = std::chrono::duration<double>(Clock::now() - started_).count();
  const double rate = elapsed > 0.0 ? static_cast<double>(iterations_ - at_start_) / elapsed : 0.0;
  const double eta = rate > 0.0 ? static_cast<double>(total_ - iterations_) / rate : -1.0;
  std::ostringstream s;
  s << "trials: " << done_ << "/" << trials_ << " done, " << running_ << " running, " << failed_
    << " failed | " << fixed(rate / 1000.0, 1) << "k it/s | elapsed " << format_duration(elapsed)
    << " | ETA " << (done_ + failed_ == trials_ ? "0s" : format_duration(eta)) << "\033[K";
  return s.str();
}

void Progress::redraw_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stopped_) {
    *out_ << "\r" << status_line() << std::flush;
    wake_.wait_for(lock, std::chrono::seconds(1));
  }
}

}  // namespace xcsfarm::engine
