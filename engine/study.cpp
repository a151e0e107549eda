#include "engine/study.hpp"

#include <tbb/info.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>
#include <thread>

#include "core/errors.hpp"
#include "core/json_reader.hpp"
#include "engine/files.hpp"
#include "engine/results_h5.hpp"
#include "engine/trial.hpp"
#include "engine/version.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kStudySchema = 1;

std::atomic<int> g_stop_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the stop flag must be signal-safe");

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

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

std::string fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

const std::map<TrialState, std::string>& state_names() {
  static const std::map<TrialState, std::string> names = {
      {TrialState::kPending, "pending"},
      {TrialState::kRunning, "running"},
      {TrialState::kDone, "done"},
      {TrialState::kFailed, "failed"},
      {TrialState::kInterrupted, "interrupted"}};
  return names;
}

std::optional<TrialStatus> read_status(const std::string& path) {
  if (!fs::exists(path)) return std::nullopt;
  try {
    return trial_status_from_json(nlohmann::json::parse(read_file(path)));
  } catch (const std::exception&) {
    return std::nullopt;  // written atomically, so only a foreign file gets here: start afresh
  }
}

void write_status(const std::string& path, const TrialStatus& status) {
  write_file_atomically(path, to_json(status).dump(2) + "\n");
}

// A test aid: XCSFARM_FAIL_AT="<experiment>/<trial>@<iteration>" makes that trial throw once it
// has learnt at least that many iterations, to exercise failure isolation end to end.
struct InjectedFailure {
  std::string experiment;
  int trial = -1;
  std::int64_t iteration = 0;
};

std::optional<InjectedFailure> injected_failure() {
  const char* text = std::getenv("XCSFARM_FAIL_AT");
  if (text == nullptr || *text == '\0') return std::nullopt;
  const std::string s = text;
  const auto slash = s.rfind('/'), at = s.rfind('@');
  if (slash == std::string::npos || at == std::string::npos || at < slash) {
    throw InputError("XCSFARM_FAIL_AT",
                     "must be <experiment>/<trial>@<iteration>, not \"" + s + "\"");
  }
  InjectedFailure f;
  f.experiment = s.substr(0, slash);
  try {
    f.trial = std::stoi(s.substr(slash + 1, at - slash - 1));
    f.iteration = std::stoll(s.substr(at + 1));
  } catch (const std::exception&) {
    throw InputError("XCSFARM_FAIL_AT",
                     "must be <experiment>/<trial>@<iteration>, not \"" + s + "\"");
  }
  return f;
}

// Progress and the run log. Every line goes to run.log; on `out` either the same lines or, for a
// terminal, one live line redrawn every second.
class Progress {
 public:
  Progress(const std::string& log_path, const RunOptions& options, std::int64_t total_iterations,
           std::int64_t done_iterations, int trials)
      : log_(log_path, std::ios::app),
        out_(options.quiet ? nullptr : options.progress),
        live_(options.live),
        total_(total_iterations),
        trials_(trials),
        started_(Clock::now()),
        at_start_(done_iterations) {
    if (!log_) throw std::runtime_error("cannot open the run log " + log_path);
    iterations_ = done_iterations;
    if (live_ && out_ != nullptr) monitor_ = std::thread([this] { redraw_loop(); });
  }

  ~Progress() { stop(); }

  void stop() {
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

  void line(const std::string& text, bool important = false) {
    std::lock_guard<std::mutex> lock(mutex_);
    log_ << utc_now() << " " << text << "\n" << std::flush;
    if (out_ == nullptr) return;
    if (!live_) {
      *out_ << text << "\n" << std::flush;
    } else if (important) {
      *out_ << "\r\033[K" << text << "\n" << std::flush;
    }
  }

  void add_iterations(std::int64_t n) { iterations_ += n; }
  void started() { ++running_; }
  void finished(bool ok) {
    --running_;
    ++(ok ? done_ : failed_);
  }
  void interrupted() { --running_; }

 private:
  std::string status_line() const {
    const double elapsed = std::chrono::duration<double>(Clock::now() - started_).count();
    const double rate =
        elapsed > 0.0 ? static_cast<double>(iterations_ - at_start_) / elapsed : 0.0;
    const double eta = rate > 0.0 ? static_cast<double>(total_ - iterations_) / rate : -1.0;
    std::ostringstream s;
    s << "trials: " << done_ << "/" << trials_ << " done, " << running_ << " running, " << failed_
      << " failed | " << fixed(rate / 1000.0, 1) << "k it/s | elapsed " << format_duration(elapsed)
      << " | ETA " << (done_ + failed_ == trials_ ? "0s" : format_duration(eta)) << "\033[K";
    return s.str();
  }

  void redraw_loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!stopped_) {
      *out_ << "\r" << status_line() << std::flush;
      wake_.wait_for(lock, std::chrono::seconds(1));
    }
  }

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

struct WorkItem {
  const Experiment* experiment = nullptr;
  int trial = 0;
};

enum class Outcome { kDone, kFailed, kInterrupted };

struct TrialResult {
  Outcome outcome = Outcome::kDone;
  std::string message;
};

// HDF5 from Debian is not built thread-safe: every HDF5 call of the scheduler goes through here.
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

class TrialRunner {
 public:
  TrialRunner(const std::string& dir, const Manifest& manifest, const RunOptions& options,
              Progress& progress, const std::optional<InjectedFailure>& failure)
      : dir_(dir), manifest_(manifest), options_(options), progress_(progress), failure_(failure) {}

  TrialResult run(const WorkItem& item) const {
    const Experiment& e = *item.experiment;
    const std::string name = trial_name(e.name, item.trial);
    const std::string status_path = trial_path(dir_, e.name, item.trial, ".status.json");
    TrialStatus status = read_status(status_path).value_or(TrialStatus{});
    progress_.started();
    try {
      TrialResult result = run_trial(item, name, status_path, status);
      if (result.outcome == Outcome::kInterrupted)
        progress_.interrupted();
      else
        progress_.finished(true);
      return result;
    } catch (const std::exception& error) {
      status.state = TrialState::kFailed;
      status.message = error.what();
      try {
        write_status(status_path, status);
      } catch (const std::exception& nested) {
        progress_.line(name + ": cannot record the failure: " + nested.what(), true);
      }
      progress_.finished(false);
      progress_.line(name + " FAILED: " + status.message, true);
      return {Outcome::kFailed, status.message};
    }
  }

 private:
  TrialResult run_trial(const WorkItem& item, const std::string& name,
                        const std::string& status_path, TrialStatus& status) const {
    const Experiment& e = *item.experiment;
    TrialConfig config = e.config;
    config.seed = trial_seed(manifest_, e, item.trial);
    const std::string checkpoint = trial_path(dir_, e.name, item.trial, ".ckpt");

    status.state = TrialState::kRunning;
    status.attempts += 1;
    status.iterations = config.iterations;
    status.message.clear();
    status.pid = static_cast<long>(::getpid());
    status.host = host_name();

    // The newest checkpoint, else the one before it (kept until the next one is in place); an
    // unusable one (truncated, flipped bytes, another format version: Trial::restore checks the
    // checksum and version) is never loaded, and is set aside under .bad for inspection.
    const std::string previous = checkpoint + ".prev";
    std::unique_ptr<Trial> trial;
    for (const std::string& candidate : {checkpoint, previous}) {
      if (trial || !fs::exists(candidate)) continue;
      try {
        trial = Trial::restore(config, read_file(candidate), candidate);
        progress_.line(name + ": resumed from " +
                       (candidate == checkpoint ? std::string("its checkpoint")
                                                : "its previous checkpoint " + candidate) +
                       " at iteration " + std::to_string(trial->iteration()));
      } catch (const std::exception& error) {
        const bool last = candidate == previous || !fs::exists(previous);
        progress_.line("warning: " + name + ": checkpoint " + candidate + " is unusable, " +
                           (last ? "the trial restarts from iteration 0"
                                 : "falling back to the previous checkpoint " + previous) +
                           " (" + error.what() + "); set aside as " + candidate + ".bad",
                       true);
        rename_file(candidate, candidate + ".bad");
      }
    }
    if (!trial) {
      trial = std::make_unique<Trial>(config);
      status.seconds = 0.0;
    }
    status.iteration = trial->iteration();
    write_status(status_path, status);

    const double base_seconds = status.seconds;
    const auto started = Clock::now();
    const auto elapsed = [&] {
      return base_seconds + std::chrono::duration<double>(Clock::now() - started).count();
    };
    const auto save = [&] {
      // The current checkpoint becomes the previous one before the new one replaces it: a kill
      // between the two renames leaves the previous one, and a checkpoint found corrupt later
      // still has one to fall back to.
      if (fs::exists(checkpoint)) rename_file(checkpoint, previous);
      write_file_atomically(checkpoint, trial->save());
      status.iteration = trial->iteration();
      status.seconds = elapsed();
      write_status(status_path, status);
    };

    int tests_since_checkpoint = 0;
    std::int64_t saved_at = trial->iteration();
    while (!trial->done()) {
      if (stop_signal() != 0) {
        if (saved_at != trial->iteration()) save();
        status.state = TrialState::kInterrupted;
        status.message = "stopped by signal " + std::to_string(stop_signal()) + " at iteration " +
                         std::to_string(trial->iteration());
        write_status(status_path, status);
        progress_.line(name + ": checkpointed at iteration " + std::to_string(trial->iteration()) +
                       " and stopped");
        return {Outcome::kInterrupted, status.message};
      }
      const std::int64_t before = trial->iteration();
      const TestPoint* point = trial->advance(options_.stop_granularity);
      progress_.add_iterations(trial->iteration() - before);
      if (failure_ && failure_->experiment == e.name && failure_->trial == item.trial &&
          trial->iteration() >= failure_->iteration) {
        throw std::runtime_error("injected failure (XCSFARM_FAIL_AT) at iteration " +
                                 std::to_string(trial->iteration()));
      }
      if (point == nullptr) continue;
      status.reach = point->result.reach_share;
      progress_.line(name + " test " + std::to_string(point->iteration) + "/" +
                     std::to_string(config.iterations) + ": reach " +
                     fixed(point->result.reach_share, 3) + ", path efficiency " +
                     fixed(point->result.path_efficiency, 3));
      if (++tests_since_checkpoint >= options_.checkpoint_every && !trial->done()) {
        save();
        saved_at = trial->iteration();
        tests_since_checkpoint = 0;
      }
    }

    TrialRecords records = trial->records();
    records.seconds = elapsed();
    {
      std::lock_guard<std::mutex> lock(hdf5_mutex());
      write_trial_file(trial_path(dir_, e.name, item.trial, ".h5"), manifest_, e, item.trial,
                       records);
    }
    fs::remove(checkpoint);
    fs::remove(previous);
    status.state = TrialState::kDone;
    status.iteration = trial->iteration();
    status.seconds = records.seconds;
    write_status(status_path, status);
    const TestResult& last = records.tests.back().result;
    progress_.line(name + " done in " + fixed(records.seconds, 1) + " s: final reach " +
                   fixed(last.reach_share, 3) + ", path efficiency " +
                   fixed(last.path_efficiency, 3));
    return {Outcome::kDone, {}};
  }

  const std::string& dir_;
  const Manifest& manifest_;
  const RunOptions& options_;
  Progress& progress_;
  const std::optional<InjectedFailure>& failure_;
};

// What the workers of the study run in flight share. Workers reach it through an atomic, not
// through lambda captures: Debian's libtbb is not built with ThreadSanitizer, so TSan cannot see
// the hand-off of a task object to the thread that runs it, and would report every captured
// variable as a race; an acquire load of this pointer is a synchronisation TSan sees. One study
// runs at a time per process (g_pool_mutex).
struct WorkerPool {
  const std::vector<WorkItem>* work = nullptr;
  std::vector<TrialResult>* results = nullptr;
  const TrialRunner* runner = nullptr;
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
};

std::atomic<WorkerPool*> g_pool{nullptr};
std::mutex g_pool_mutex;

// One worker: takes the next trial until none is left (trials start in order); after a stop
// request the rest are left pending.
void work_loop() {
  WorkerPool* pool = g_pool.load(std::memory_order_acquire);
  for (std::size_t i = pool->next++; i < pool->work->size(); i = pool->next++) {
    if (stop_signal() != 0) {
      (*pool->results)[i] = {Outcome::kInterrupted, "not started"};
      continue;
    }
    (*pool->results)[i] = pool->runner->run((*pool->work)[i]);
  }
  pool->finished.fetch_add(1, std::memory_order_release);
}

nlohmann::json pointer_value(const nlohmann::json& j, const std::string& pointer) {
  try {
    return j.at(nlohmann::json::json_pointer(pointer));
  } catch (const std::exception&) {
    return nullptr;
  }
}

// Every lock file of a stored study that a live process holds.
std::optional<std::pair<std::string, LockHolder>> any_held_lock(const fs::path& trials_dir) {
  std::error_code ec;
  if (!fs::exists(trials_dir, ec)) return std::nullopt;
  for (const auto& entry : fs::recursive_directory_iterator(trials_dir, ec)) {
    if (entry.path().extension() != ".lock") continue;
    if (auto h = FileLock::holder(entry.path().string()))
      return std::make_pair(entry.path().string(), *h);
  }
  return std::nullopt;
}

// Removes a temporary file a killed run left behind (no error when there is none).
void remove_leftover(const std::string& path) {
  std::error_code ec;
  if (fs::remove(path, ec) || !ec) return;
  throw std::runtime_error("cannot remove the leftover temporary file " + path + ": " +
                           ec.message());
}

std::string holder_text(const LockHolder& h) {
  return "process " + std::to_string(h.pid) + (h.host.empty() ? "" : " on " + h.host);
}

}  // namespace

std::string trial_name(const std::string& experiment, int trial) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%03d", trial);
  return experiment + "/trial-" + digits;
}

std::string trial_path(const std::string& study_dir, const std::string& experiment, int trial,
                       const std::string& suffix) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%03d", trial);
  return (fs::path(study_dir) / "trials" / experiment / (std::string("trial-") + digits + suffix))
      .string();
}

nlohmann::json study_identity(const Manifest& manifest) {
  nlohmann::json experiments = nlohmann::json::array();
  for (const Experiment& e : manifest.experiments) {
    experiments.push_back({{"name", e.name}, {"hash", e.hash}, {"config", e.resolved}});
  }
  return {{"schema_version", kStudySchema},
          {"study", manifest.study},
          {"seed", manifest.seed},
          {"trials", manifest.trials},
          {"experiments", experiments},
          {"manifest", manifest.source},
          {"engine_version", version_string()}};
}

Manifest load_study(const std::string& study_dir) {
  const std::string path = (fs::path(study_dir) / "study.json").string();
  if (!fs::exists(path)) {
    throw InputError(path, "is missing: " + study_dir +
                               " is not a study directory (xcsf-arm run "
                               "creates one)");
  }
  const nlohmann::json j = read_json_file(path, "study");
  std::vector<InputProblem> problems;
  if (!j.is_object() || j.value("schema_version", 0) != kStudySchema) {
    throw InputError(path, "is not a study file of schema version " + std::to_string(kStudySchema));
  }
  Manifest m;
  try {
    m.study = j.at("study").get<std::string>();
    m.seed = j.at("seed").get<std::uint64_t>();
    m.trials = j.at("trials").get<int>();
    m.source = j.at("manifest");
    for (const auto& e : j.at("experiments")) {
      Experiment x;
      x.name = e.at("name").get<std::string>();
      x.resolved = e.at("config");
      x.hash = e.at("hash").get<std::string>();
      if (config_hash(x.resolved) != x.hash) {
        throw InputError(path, "experiment \"" + x.name +
                                   "\": its configuration does not match "
                                   "its stored hash (the file was edited or is corrupt)");
      }
      x.config = trial_config_from_json(x.resolved, "/experiments/" + x.name + "/config");
      m.experiments.push_back(std::move(x));
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, std::string("is malformed: ") + e.what());
  }
  return m;
}

std::vector<std::string> study_differences(const nlohmann::json& stored,
                                           const nlohmann::json& current) {
  std::vector<std::string> out;
  for (const char* key : {"study", "seed", "trials"}) {
    if (stored.value(key, nlohmann::json()) != current.value(key, nlohmann::json())) {
      out.push_back(std::string(key) + ": the study has " +
                    stored.value(key, nlohmann::json()).dump() + ", the manifest " +
                    current.value(key, nlohmann::json()).dump());
    }
  }
  std::map<std::string, nlohmann::json> before, after;
  for (const auto& e : stored.value("experiments", nlohmann::json::array())) {
    before[e.value("name", "")] = e.value("config", nlohmann::json());
  }
  for (const auto& e : current.value("experiments", nlohmann::json::array())) {
    after[e.value("name", "")] = e.value("config", nlohmann::json());
  }
  for (const auto& [name, config] : before) {
    const auto it = after.find(name);
    if (it == after.end()) {
      out.push_back("experiment \"" + name + "\": in the study, not in the manifest");
      continue;
    }
    if (config == it->second) continue;
    const nlohmann::json patch = nlohmann::json::diff(config, it->second);
    std::string changes;
    int shown = 0;
    for (const auto& op : patch) {
      const std::string path = op.value("path", "");
      if (shown++ == 4) {
        changes += ", ...";
        break;
      }
      changes += (changes.empty() ? "" : ", ") + path + " (" + pointer_value(config, path).dump() +
                 " -> " + pointer_value(it->second, path).dump() + ")";
    }
    out.push_back("experiment \"" + name + "\": configuration changed at " + changes);
  }
  for (const auto& [name, config] : after) {
    if (before.count(name) == 0) {
      out.push_back("experiment \"" + name + "\": in the manifest, not in the study");
    }
  }
  return out;
}

std::string trial_state_name(TrialState state) {
  return state_names().at(state);
}

nlohmann::json to_json(const TrialStatus& s) {
  nlohmann::json j = {{"state", trial_state_name(s.state)},
                      {"attempts", s.attempts},
                      {"iteration", s.iteration},
                      {"iterations", s.iterations},
                      {"seconds", s.seconds},
                      {"message", s.message},
                      {"pid", s.pid},
                      {"host", s.host},
                      {"updated", utc_now()}};
  j["reach"] = s.reach ? nlohmann::json(*s.reach) : nlohmann::json(nullptr);
  return j;
}

TrialStatus trial_status_from_json(const nlohmann::json& j) {
  TrialStatus s;
  const std::string state = j.at("state").get<std::string>();
  bool known = false;
  for (const auto& [value, name] : state_names()) {
    if (name == state) {
      s.state = value;
      known = true;
    }
  }
  if (!known) throw std::runtime_error("unknown trial state \"" + state + "\"");
  s.attempts = j.at("attempts").get<int>();
  s.iteration = j.at("iteration").get<std::int64_t>();
  s.iterations = j.at("iterations").get<std::int64_t>();
  s.seconds = j.at("seconds").get<double>();
  s.message = j.at("message").get<std::string>();
  s.pid = j.at("pid").get<long>();
  s.host = j.at("host").get<std::string>();
  if (j.contains("reach") && j["reach"].is_number()) s.reach = j["reach"].get<double>();
  return s;
}

std::vector<TrialView> study_status(const std::string& study_dir, const Manifest& manifest) {
  std::vector<TrialView> out;
  for (const Experiment& e : manifest.experiments) {
    for (int t = 0; t < manifest.trials; ++t) {
      TrialView v{e.name, t, {}};
      v.status =
          read_status(trial_path(study_dir, e.name, t, ".status.json")).value_or(TrialStatus{});
      if (v.status.iterations == 0) v.status.iterations = e.config.iterations;
      if (fs::exists(trial_path(study_dir, e.name, t, ".h5"))) {
        v.status.state = TrialState::kDone;
      } else if (v.status.state == TrialState::kRunning &&
                 !FileLock::holder(trial_path(study_dir, e.name, t, ".lock"))) {
        v.status.state = TrialState::kInterrupted;
        v.status.message = "its run stopped without finishing it (killed?); run again to resume";
      } else if (v.status.state == TrialState::kDone) {
        v.status.state = TrialState::kPending;  // the status says done but the file is missing
        v.status.message = "its result file is missing; run again to recompute it";
      }
      out.push_back(std::move(v));
    }
  }
  return out;
}

FileLock claim_study(const Manifest& manifest, const std::string& dir, bool restart,
                     std::string* version_note) {
  const fs::path root(dir);
  const std::string study_file = (root / "study.json").string();
  const nlohmann::json identity = study_identity(manifest);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec)
    throw std::runtime_error("cannot create the study directory " + dir + ": " + ec.message());
  FileLock study_lock = FileLock::acquire((root / "study.lock").string());
  bool fresh = !fs::exists(study_file);
  if (!fresh) {
    nlohmann::json stored;
    try {
      stored = nlohmann::json::parse(read_file(study_file));
    } catch (const std::exception& e) {
      throw std::runtime_error("cannot read " + study_file + ": " + e.what() +
                               " (use --restart to start the study over)");
    }
    const std::vector<std::string> differences = study_differences(stored, identity);
    if (!differences.empty() && !restart) {
      std::vector<InputProblem> problems;
      for (const std::string& d : differences) problems.push_back({study_file, d});
      problems.push_back({dir,
                          "holds a study started from another manifest: use --restart to "
                          "discard it and start over, or --out for another directory"});
      throw InputError(std::move(problems));
    }
    if (restart) {
      if (auto held = any_held_lock(root / "trials")) {
        throw std::runtime_error("cannot restart " + dir + ": " + holder_text(held->second) +
                                 " is running it (" + held->first + ")");
      }
      fs::remove_all(root / "trials");
      fs::remove(root / "results.h5");
      fresh = true;
    } else if (version_note != nullptr && stored.value("engine_version", "") != version_string()) {
      *version_note = "note: the study was started by engine " +
                      stored.value("engine_version", std::string("?")) + "; this run is " +
                      version_string() + " (results mix both if they differ)";
    }
  }
  if (fresh) {
    write_file_atomically(study_file, identity.dump(2) + "\n");
    write_file_atomically((root / "manifest.json").string(), manifest.source.dump(2) + "\n");
  }
  return study_lock;
}

std::vector<const Experiment*> select_experiments(const Manifest& manifest,
                                                  const std::vector<std::string>& names,
                                                  const std::string& where) {
  std::vector<const Experiment*> out;
  if (names.empty()) {
    for (const Experiment& e : manifest.experiments) out.push_back(&e);
    return out;
  }
  std::vector<InputProblem> problems;
  for (const Experiment& e : manifest.experiments) {
    if (std::find(names.begin(), names.end(), e.name) != names.end()) out.push_back(&e);
  }
  for (const std::string& name : names) {
    const bool known = std::any_of(manifest.experiments.begin(), manifest.experiments.end(),
                                   [&](const Experiment& e) { return e.name == name; });
    if (!known) {
      std::string list;
      for (const Experiment& e : manifest.experiments) list += (list.empty() ? "" : ", ") + e.name;
      problems.push_back({where, "study " + manifest.study + " has no experiment \"" + name +
                                     "\" (its experiments: " + list + ")"});
    }
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return out;
}

RunSummary run_study(const Manifest& manifest, const RunOptions& options) {
  for (int t : options.trials) {
    if (t < 0 || t >= manifest.trials) {
      throw InputError("--trials", "trial index " + std::to_string(t) + " is outside 0.." +
                                       std::to_string(manifest.trials - 1) + " (the manifest has " +
                                       std::to_string(manifest.trials) + " trials)");
    }
  }
  if (options.checkpoint_every < 1) throw InputError("--checkpoint-every", "must be at least 1");
  if (options.jobs < 0) throw InputError("--jobs", "must be at least 1 (or 0 for all cores)");
  const std::optional<InjectedFailure> failure = injected_failure();

  RunSummary summary;
  const std::string dir =
      options.out_dir.empty() ? (fs::path("results") / manifest.study).string() : options.out_dir;
  summary.study_dir = dir;
  const fs::path root(dir);

  const std::vector<const Experiment*> experiments =
      select_experiments(manifest, options.experiments, "--experiments");
  std::vector<int> selection = options.trials;
  if (selection.empty()) {
    for (int t = 0; t < manifest.trials; ++t) selection.push_back(t);
  }

  // Claim the study: check or create its identity, then lock every selected trial.
  std::vector<FileLock> locks;
  std::set<std::pair<const Experiment*, int>> left;  // run by another process (skip_running)
  std::string version_note;
  {
    FileLock study_lock = claim_study(manifest, dir, options.restart, &version_note);
    for (const Experiment* e_ptr : experiments) {
      const Experiment& e = *e_ptr;
      for (int t : selection) {
        LockHolder holder;
        const std::string path = trial_path(dir, e.name, t, ".lock");
        std::optional<FileLock> lock = FileLock::try_acquire(path, &holder);
        if (!lock && options.skip_running) {
          summary.left_running.push_back(trial_name(e.name, t) + " (" + holder_text(holder) + ")");
          left.insert({&e, t});
          continue;
        }
        if (!lock) {
          throw std::runtime_error("study " + dir + " is being run by " + holder_text(holder) +
                                   " (trial " + trial_name(e.name, t) +
                                   " is locked): wait for it to finish or stop it; "
                                   "'xcsf-arm status " +
                                   dir + "' shows its progress");
        }
        locks.push_back(std::move(*lock));
        // A run killed while writing leaves its temporary files; this trial's lock is held now,
        // so nothing else writes them.
        for (const char* suffix : {".ckpt.tmp", ".h5.tmp", ".status.json.tmp"}) {
          remove_leftover(trial_path(dir, e.name, t, suffix));
        }
      }
    }
    // The same for the study's own files, under the study lock.
    for (const char* name : {"study.json.tmp", "manifest.json.tmp", "results.h5.tmp"}) {
      remove_leftover((root / name).string());
    }
  }

  std::vector<WorkItem> work;
  std::vector<std::string> warnings;
  std::int64_t total = 0, done_iterations = 0;
  for (const Experiment* e_ptr : experiments) {
    const Experiment& e = *e_ptr;
    for (int t : selection) {
      if (left.count({&e, t}) != 0) continue;
      ++summary.selected;
      total += e.config.iterations;
      const std::string trial_file = trial_path(dir, e.name, t, ".h5");
      if (fs::exists(trial_file)) {
        // A finished trial counts only if its file reads back whole (checksum, format, version,
        // identity); a damaged one is set aside and the trial runs again.
        try {
          std::lock_guard<std::mutex> lock(hdf5_mutex());
          read_trial_file(trial_file, e);
          ++summary.skipped;
          done_iterations += e.config.iterations;
          continue;
        } catch (const std::exception& error) {
          warnings.push_back("warning: " + trial_name(e.name, t) + ": " + error.what() +
                             "; set aside as " + trial_file + ".bad, the trial runs again");
          rename_file(trial_file, trial_file + ".bad");
        }
      }
      if (auto s = read_status(trial_path(dir, e.name, t, ".status.json"));
          s && fs::exists(trial_path(dir, e.name, t, ".ckpt"))) {
        done_iterations += s->iteration;
      }
      work.push_back({&e, t});
    }
  }

  const int jobs = options.jobs > 0 ? options.jobs : tbb::info::default_concurrency();
  Progress progress((root / "run.log").string(), options, total, done_iterations,
                    summary.selected - summary.skipped);
  {
    std::ostringstream s;
    s << "run of study " << manifest.study << " in " << dir << " (engine " << version_string()
      << ", pid " << ::getpid() << "): " << work.size() << " trial(s) to run, " << summary.skipped
      << " already done, " << jobs << " job(s)";
    progress.line(s.str());
    if (!version_note.empty()) progress.line(version_note, true);
    for (const std::string& name : summary.left_running) {
      progress.line("left to the process running it: " + name, true);
    }
    for (const std::string& w : warnings) progress.line(w, true);
  }

  std::vector<TrialResult> results(work.size());
  if (!work.empty()) {
    const TrialRunner runner(dir, manifest, options, progress, failure);
    WorkerPool pool{&work, &results, &runner};
    const int workers = std::min<int>(jobs, static_cast<int>(work.size()));
    std::lock_guard<std::mutex> one_study(g_pool_mutex);
    g_pool.store(&pool, std::memory_order_release);
#ifndef __SANITIZE_THREAD__
    tbb::task_arena arena(jobs);
    arena.execute([workers] {
      tbb::task_group group;
      for (int w = 0; w < workers; ++w) group.run([] { work_loop(); });
      group.wait();
    });
#else
    // Under ThreadSanitizer the same worker loop runs on std::threads: Debian's libtbb is not
    // instrumented, so TSan cannot see how a task object passes to the thread that runs it and
    // reports TBB's own task bookkeeping (task_group.h's function_task::finalize) as a race on
    // some runs. What the TSan tests check -- the workers' shared state and everything a trial
    // does -- is the same code either way.
    std::vector<std::thread> threads;
    for (int w = 0; w < workers; ++w) threads.emplace_back(work_loop);
    for (std::thread& t : threads) t.join();
#endif
    // group.wait() has joined the workers, but inside libtbb; this acquire makes their writes
    // visible in a way ThreadSanitizer also sees.
    while (pool.finished.load(std::memory_order_acquire) < workers) std::this_thread::yield();
    g_pool.store(nullptr, std::memory_order_release);
  }

  for (std::size_t i = 0; i < work.size(); ++i) {
    const std::string name = trial_name(work[i].experiment->name, work[i].trial);
    switch (results[i].outcome) {
      case Outcome::kDone:
        ++summary.done;
        break;
      case Outcome::kInterrupted:
        ++summary.interrupted;
        break;
      case Outcome::kFailed:
        summary.failed.emplace_back(name, results[i].message);
        break;
    }
  }

  // The whole study done (also by other runs, e.g. other slices): write results.h5.
  for (const Experiment& e : manifest.experiments) {
    for (int t = 0; t < manifest.trials; ++t) {
      if (!fs::exists(trial_path(dir, e.name, t, ".h5")))
        summary.missing.push_back(trial_name(e.name, t));
    }
  }
  locks.clear();
  // (A run that found everything done leaves an existing results.h5 as it is.)
  const bool stale = summary.done > 0 || !fs::exists(root / "results.h5");
  if (summary.missing.empty() && summary.interrupted == 0 && stale) {
    FileLock study_lock = FileLock::acquire((root / "study.lock").string());
    std::lock_guard<std::mutex> lock(hdf5_mutex());
    write_results(dir, manifest, (root / "results.h5").string());
  }
  summary.results_written = summary.missing.empty() && fs::exists(root / "results.h5");
  std::ostringstream s;
  s << "run ended: " << summary.done << " trial(s) finished, " << summary.skipped
    << " already done, " << summary.failed.size() << " failed, " << summary.interrupted
    << " interrupted";
  if (summary.results_written) s << "; results: " << (root / "results.h5").string();
  progress.line(s.str());
  progress.stop();
  return summary;
}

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

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = [](int signal_number) { request_stop(signal_number); };
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

std::vector<int> parse_trial_list(const std::string& text, const std::string& where) {
  std::vector<int> out;
  const auto bad = [&](const std::string& part) {
    return InputError(where, "\"" + part + "\" is not a trial index or range (use e.g. 0,3,5-9)");
  };
  std::stringstream in(text);
  std::string part;
  while (std::getline(in, part, ',')) {
    const auto dash = part.find('-', 1);
    const auto number = [&](const std::string& s) {
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 9) {
        throw bad(part);
      }
      return std::stoi(s);
    };
    if (dash == std::string::npos) {
      out.push_back(number(part));
    } else {
      const int first = number(part.substr(0, dash)), last = number(part.substr(dash + 1));
      if (last < first) throw bad(part);
      for (int t = first; t <= last; ++t) out.push_back(t);
    }
  }
  if (out.empty()) throw bad(text);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace xcsfarm::engine
