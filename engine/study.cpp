#include "engine/study.hpp"

#include <tbb/info.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <ostream>
#include <set>
#include <sstream>
#include <thread>

#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/progress.hpp"
#include "engine/results.hpp"
#include "engine/trial.hpp"
#include "engine/trial_file.hpp"
#include "engine/version.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

class TrialRunner;

struct WorkItem {
  const Experiment* experiment = nullptr;
  int trial = 0;
  const TrialRunner* runner = nullptr;  // of the item's study
  double cost = 0.0;                    // expected compute seconds (expected_cost())
};

// kLeft: another process holds the trial's lock; kFoundDone: another process finished it since
// this run looked (both only with processes that do not claim trials, or claims another machine
// did not see yet: engine/study_dir.hpp).
enum class Outcome { kDone, kFailed, kInterrupted, kLeft, kFoundDone };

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
              Progress& progress)
      : dir_(dir), manifest_(manifest), options_(options), progress_(progress) {}

  TrialResult run(const WorkItem& item) const {
    const Experiment& e = *item.experiment;
    const std::string name = trial_name(e.name, item.trial);
    const std::string status_path = trial_path(dir_, e.name, item.trial, ".status.json");
    // The trial's own lock, held only while the trial runs (so a run holds one per running trial,
    // however many it claims). The run's claim covers the trial from the start: only a process
    // that does not claim trials, such as an earlier engine's run, can hold it now.
    std::optional<FileLock> lock;
    try {
      LockHolder holder;
      lock = FileLock::try_acquire(trial_path(dir_, e.name, item.trial, ".lock"), &holder);
      if (!lock) {
        progress_.line(name + ": left to " + holder_text(holder) + ", which holds its lock", true);
        return {Outcome::kLeft, name + " (" + holder_text(holder) + ")"};
      }
      if (fs::exists(trial_path(dir_, e.name, item.trial, ".h5"))) {
        progress_.line(name + ": finished by another process meanwhile");
        return {Outcome::kFoundDone, {}};
      }
    } catch (const std::exception& error) {
      progress_.line(name + " FAILED: " + error.what(), true);
      return {Outcome::kFailed, error.what()};
    }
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
    const std::string previous = checkpoint + ".prev";

    status.state = TrialState::kRunning;
    status.attempts += 1;
    status.iterations = config.iterations;
    status.message.clear();
    status.pid = static_cast<long>(::getpid());
    status.host = host_name();

    std::unique_ptr<Trial> trial;
    std::int64_t saved_at = 0;  // the iteration of the trial's checkpoint on disk
    double base_seconds = status.seconds;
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
      saved_at = trial->iteration();
      status.iteration = trial->iteration();
      status.seconds = elapsed();
      write_status(status_path, status);
    };
    // A stop request: checkpoint what changed since the last checkpoint, mark the trial
    // interrupted and stop. A test or single movement that the request ended runs again from its
    // start on resumption, on the same learner and with its own random streams: the records are
    // those of an uninterrupted run.
    const auto stop = [&](int signal, const std::string& where) {
      if (trial && saved_at != trial->iteration()) save();
      const std::int64_t at = trial ? trial->iteration() : status.iteration;
      status.state = TrialState::kInterrupted;
      status.message = "stopped by signal " + std::to_string(signal) + " at iteration " +
                       std::to_string(at) + where;
      write_status(status_path, status);
      progress_.line(name + ": checkpointed at iteration " + std::to_string(at) + where +
                     " and stopped");
      return TrialResult{Outcome::kInterrupted, status.message};
    };

    try {
      // The newest checkpoint, else the one before it (kept until the next one is in place); an
      // unusable one (truncated, flipped bytes, another format version: Trial::restore checks the
      // checksum and version) is never loaded, and is set aside under .bad for inspection.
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
        base_seconds = 0.0;
      }
      saved_at = trial->iteration();  // (a fresh trial needs no checkpoint at iteration 0)
      status.iteration = trial->iteration();
      write_status(status_path, status);

      // The tests' tasks may use the run's idle workers (the last trials of a study, fewer trials
      // than jobs): the results are the same.
      trial->set_test_threads(options_.jobs > 0 ? options_.jobs : tbb::info::default_concurrency());
      int tests_since_checkpoint = 0;
      while (!trial->done()) {
        if (const int signal = stop_signal(); signal != 0) return stop(signal, "");
        const std::int64_t before = trial->iteration();
        const TestPoint* point = trial->advance(options_.stop_granularity);
        progress_.add_iterations(trial->iteration() - before);
        if (options_.after_learning)
          options_.after_learning(e.name, item.trial, trial->iteration());
        if (point == nullptr) continue;
        status.reach = point->result.reach_share;
        progress_.line(name + " test " + std::to_string(point->iteration) + "/" +
                       std::to_string(config.iterations) + ": reach " +
                       fixed(point->result.reach_share, 3) + ", path efficiency " +
                       fixed(point->result.path_efficiency, 3));
        if (++tests_since_checkpoint >= options_.checkpoint_every && !trial->done()) {
          save();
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
    } catch (const StopRequested& request) {
      // From inside a learning stretch, an offline test or the single movement (or while the
      // trial draws its test tasks).
      return stop(request.signal, !trial                  ? " (while setting the trial up)"
                                  : trial->test_pending() ? " (in its offline test)"
                                  : trial->done()         ? " (in its single movement)"
                                                          : "");
    }
  }

  const std::string& dir_;
  const Manifest& manifest_;
  const RunOptions& options_;
  Progress& progress_;
};

// What the workers of the study run in flight share. Workers reach it through an atomic, not
// through lambda captures: Debian's libtbb is not built with ThreadSanitizer, so TSan cannot see
// the hand-off of a task object to the thread that runs it, and would report every captured
// variable as a race; an acquire load of this pointer is a synchronisation TSan sees. One study
// runs at a time per process (g_pool_mutex).
struct WorkerPool {
  const std::vector<WorkItem>* work = nullptr;
  std::vector<TrialResult>* results = nullptr;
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
    const WorkItem& item = (*pool->work)[i];
    (*pool->results)[i] = item.runner->run(item);
  }
  pool->finished.fetch_add(1, std::memory_order_release);
}

// What a trial is expected to cost, in compute seconds, to order a run's trials longest first:
// from its measured time where it has run before (seconds per iteration so far, for the
// iterations left), else from a model of this engine's costs on 2 AVX2 cores (docs/PERFORMANCE.md):
// a learning iteration about 50 ns per field and joint, an offline test step about 20 ns, a test
// of T tasks about 100 T steps. Only the order depends on it.
double expected_cost(const TrialConfig& config, const std::optional<TrialStatus>& status) {
  const double left = static_cast<double>(config.iterations - (status ? status->iteration : 0));
  if (status && status->iteration > 0 && status->seconds > 0) {
    return status->seconds / static_cast<double>(status->iteration) * left;
  }
  const double fields =
      config.learner == LearnerKind::kXcsf ? static_cast<double>(config.xcsf.max_population) : 1.0;
  const double joints = static_cast<double>(arm::ArmModel(config.arm).dof());
  const double tests = static_cast<double>(test_iterations(config).size());
  const double test_steps = tests * config.test.tasks * 100.0;
  return fields * joints * (50e-9 * left + 20e-9 * test_steps);
}

// One study of a run: its claim, its trials to run and, by finish(), its summary and results.h5.
class StudyRun {
 public:
  // Checks the options and the stored study, claims the selected trials and lists those to run
  // (throws as run_study() says, with nothing claimed).
  StudyRun(const Manifest& manifest, const RunOptions& options);
  std::vector<WorkItem>& work() { return work_; }
  // Sums up the outcomes of work()'s trials and writes results.h5 when the study is done.
  RunSummary finish(const std::vector<TrialResult>& results);

 private:
  const Manifest& manifest_;
  RunOptions options_;
  std::string dir_;
  RunSummary summary_;
  RunClaim claim_;
  std::vector<WorkItem> work_;
  std::unique_ptr<Progress> progress_;
  std::unique_ptr<TrialRunner> runner_;
};

// Runs `work` (of one or more studies) on `jobs` workers; results[i] is work[i]'s outcome.
void run_work(const std::vector<WorkItem>& work, int jobs, std::vector<TrialResult>& results) {
  results.assign(work.size(), TrialResult{});
  if (work.empty()) return;
  WorkerPool pool{&work, &results};
  const int workers = std::min<int>(jobs, static_cast<int>(work.size()));
  std::lock_guard<std::mutex> one_run(g_pool_mutex);
  g_pool.store(&pool, std::memory_order_release);
#ifndef __SANITIZE_THREAD__
  // Room for every job even with fewer trials: a worker without a trial helps with the tests of
  // the trials still running (run_offline_test()).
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

int effective_jobs(const RunOptions& options) {
  return options.jobs > 0 ? options.jobs : tbb::info::default_concurrency();
}

StudyRun::StudyRun(const Manifest& manifest, const RunOptions& options)
    : manifest_(manifest), options_(options) {
  for (int t : options.trials) {
    if (t < 0 || t >= manifest.trials) {
      throw InputError("--trials", "trial index " + std::to_string(t) + " is outside 0.." +
                                       std::to_string(manifest.trials - 1) + " (the manifest has " +
                                       std::to_string(manifest.trials) + " trials)");
    }
  }
  if (options.checkpoint_every < 1) throw InputError("--checkpoint-every", "must be at least 1");
  if (options.jobs < 0 || options.jobs > kMaxJobs) {
    throw InputError("--jobs", "must be in [0, " + std::to_string(kMaxJobs) +
                                   "] (0: all cores; got " + std::to_string(options.jobs) + ")");
  }

  RunSummary& summary = summary_;
  const std::string dir =
      options.out_dir.empty() ? (fs::path("results") / manifest.study).string() : options.out_dir;
  dir_ = dir;
  summary.study_dir = dir;
  const fs::path root(dir);
  const std::vector<const Experiment*> experiments =
      select_experiments(manifest, options.experiments, "--experiments");
  std::vector<int> selection = options.trials;
  if (selection.empty()) {
    for (int t = 0; t < manifest.trials; ++t) selection.push_back(t);
  }
  const int jobs = effective_jobs(options);
  // Claim the study: check or create its identity, then claim every selected trial that no
  // other live run claims or runs. The claim is one lock held for the whole run; each trial's own
  // lock is taken only while it runs (TrialRunner), so the descriptors a run holds do not grow
  // with its trials.
  RunClaim& claim = claim_;
  std::set<std::pair<const Experiment*, int>> left;  // run by another process (skip_running)
  std::string version_note;
  {
    FileLock study_lock = claim_study(manifest, dir, options.restart, &version_note);
    const std::map<TrialKey, LockHolder> others = live_claims(dir, true);
    std::vector<TrialKey> mine;
    for (const Experiment* e_ptr : experiments) {
      const Experiment& e = *e_ptr;
      for (int t : selection) {
        std::optional<LockHolder> holder;
        if (const auto it = others.find({e.name, t}); it != others.end()) {
          holder = it->second;
        } else {
          holder = FileLock::holder(trial_path(dir, e.name, t, ".lock"));
        }
        if (holder && options.skip_running) {
          summary.left_running.push_back(trial_name(e.name, t) + " (" + holder_text(*holder) + ")");
          left.insert({&e, t});
          continue;
        }
        if (holder) {
          throw std::runtime_error("study " + dir + " is being run by " + holder_text(*holder) +
                                   " (trial " + trial_name(e.name, t) +
                                   " is locked): wait for it to finish or stop it; "
                                   "'xcsf-arm status " +
                                   dir + "' shows its progress");
        }
        mine.emplace_back(e.name, t);
      }
    }
    claim = RunClaim::make(dir, mine);
    // A run killed while writing leaves its temporary files; these trials are this run's now, so
    // nothing else writes them.
    for (const auto& [experiment, t] : mine) {
      for (const char* suffix : {".ckpt.tmp", ".h5.tmp", ".status.json.tmp"}) {
        remove_leftover(trial_path(dir, experiment, t, suffix));
      }
    }
    // The same for the study's own files, under the study lock.
    for (const char* name : {"study.json.tmp", "manifest.json.tmp", "results.h5.tmp"}) {
      remove_leftover((root / name).string());
    }
  }

  std::vector<WorkItem>& work = work_;
  std::vector<std::string> warnings;
  std::int64_t total = 0, done_iterations = 0;
  for (const Experiment* e_ptr : experiments) {
    const Experiment& e = *e_ptr;
    for (int t : selection) {
      if (left.count({&e, t}) != 0) continue;
      ++summary.selected;
      total += e.config.iterations;
      const std::string trial_file = trial_path(dir, e.name, t, ".h5");
      if (stop_signal() != 0) {  // reading every trial file back takes a while in a large study
        work.push_back({&e, t, nullptr, 0.0});
        continue;
      }
      if (fs::exists(trial_file)) {
        // A finished trial counts only if its file reads back whole (checksum, format, version)
        // and is this trial (study, experiment, configuration, index, seed); a damaged or foreign
        // one is set aside and the trial runs again.
        try {
          std::lock_guard<std::mutex> lock(hdf5_mutex());
          read_trial_file(trial_file, manifest, e, t);
          ++summary.skipped;
          done_iterations += e.config.iterations;
          continue;
        } catch (const std::exception& error) {
          warnings.push_back("warning: " + trial_name(e.name, t) + ": " + error.what() +
                             "; set aside as " + trial_file + ".bad, the trial runs again");
          rename_file(trial_file, trial_file + ".bad");
        }
      }
      std::optional<TrialStatus> status = read_status(trial_path(dir, e.name, t, ".status.json"));
      if (status && fs::exists(trial_path(dir, e.name, t, ".ckpt"))) {
        done_iterations += status->iteration;
      } else {
        status.reset();  // no checkpoint: the trial starts afresh
      }
      work.push_back({&e, t, nullptr, expected_cost(e.config, status)});
    }
  }

  progress_ = std::make_unique<Progress>(
      (root / "run.log").string(), options.quiet ? nullptr : options.progress, options.live, total,
      done_iterations, summary.selected - summary.skipped);
  Progress& progress = *progress_;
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

  runner_ = std::make_unique<TrialRunner>(dir_, manifest_, options_, progress);
  for (WorkItem& item : work_) item.runner = runner_.get();
}

RunSummary StudyRun::finish(const std::vector<TrialResult>& results) {
  RunSummary& summary = summary_;
  const std::vector<WorkItem>& work = work_;
  const std::string& dir = dir_;
  const Manifest& manifest = manifest_;
  const fs::path root(dir);
  Progress& progress = *progress_;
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
      case Outcome::kLeft:
        summary.left_running.push_back(results[i].message);
        break;
      case Outcome::kFoundDone:
        ++summary.skipped;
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
  claim_.release();
  // A run that found everything done leaves results.h5 as it is if it is intact and this study's
  // complete results; a damaged, partial or foreign one is rebuilt.
  const std::string results_path = (root / "results.h5").string();
  bool stopped = false;
  if (summary.missing.empty() && summary.interrupted == 0) {
    FileLock study_lock = FileLock::acquire((root / "study.lock").string());
    std::lock_guard<std::mutex> lock(hdf5_mutex());
    bool stale = summary.done > 0 || !fs::exists(results_path);
    if (!stale) {
      std::string why = results_path + ": not this study's complete results";
      try {
        stale = !results_current(results_path, manifest);
      } catch (const std::exception& error) {
        stale = true;
        why = error.what();
      }
      if (stale) progress.line("warning: " + why + "; rebuilt from the trials");
    }
    try {
      if (stale) write_results(dir, manifest, results_path);
    } catch (const StopRequested&) {
      // Every trial is done: resuming writes results.h5 (write_results leaves no temporary file).
      stopped = true;
      progress.line("stopped while writing " + results_path + "; resume writes it");
    }
  }
  summary.results_written = !stopped && summary.missing.empty() && fs::exists(results_path);
  std::ostringstream s;
  s << "run ended: " << summary.done << " trial(s) finished, " << summary.skipped
    << " already done, " << summary.failed.size() << " failed, " << summary.interrupted
    << " interrupted";
  if (summary.results_written) s << "; results: " << (root / "results.h5").string();
  progress.line(s.str());
  progress.stop();
  return summary;
}

}  // namespace

std::vector<RunSummary> run_studies(const std::vector<const Manifest*>& manifests,
                                    const std::vector<RunOptions>& options) {
  XCSFARM_CHECK(manifests.size() == options.size() && !manifests.empty(),
                "run_studies: one set of options per manifest");
  std::set<std::string> dirs;
  for (std::size_t k = 0; k < manifests.size(); ++k) {
    const std::string dir = options[k].out_dir.empty()
                                ? (fs::path("results") / manifests[k]->study).string()
                                : options[k].out_dir;
    if (!dirs.insert(fs::weakly_canonical(fs::absolute(dir)).string()).second) {
      throw InputError("manifest", "two of the manifests are the same study (" + dir +
                                       "): give each study once");
    }
  }
  // Claimed in the given order; a study that cannot be claimed releases those before it.
  std::vector<std::unique_ptr<StudyRun>> studies;
  for (std::size_t k = 0; k < manifests.size(); ++k) {
    studies.push_back(std::make_unique<StudyRun>(*manifests[k], options[k]));
  }
  // Every study's trials in one pool, the longest expected first (ties in the studies' order),
  // so that no core is left with a long trial at the end while the other idles.
  std::vector<WorkItem> work;
  std::vector<std::pair<std::size_t, std::size_t>> origin;  // (study, index in its work)
  for (std::size_t k = 0; k < studies.size(); ++k) {
    for (std::size_t i = 0; i < studies[k]->work().size(); ++i) origin.emplace_back(k, i);
  }
  std::stable_sort(origin.begin(), origin.end(), [&](const auto& a, const auto& b) {
    return studies[a.first]->work()[a.second].cost > studies[b.first]->work()[b.second].cost;
  });
  for (const auto& [k, i] : origin) work.push_back(studies[k]->work()[i]);
  std::vector<TrialResult> results;
  run_work(work, effective_jobs(options.front()), results);
  std::vector<std::vector<TrialResult>> by_study(studies.size());
  for (std::size_t k = 0; k < studies.size(); ++k) {
    by_study[k].resize(studies[k]->work().size());
  }
  for (std::size_t w = 0; w < work.size(); ++w) {
    by_study[origin[w].first][origin[w].second] = results[w];
  }
  std::vector<RunSummary> summaries;
  for (std::size_t k = 0; k < studies.size(); ++k) {
    summaries.push_back(studies[k]->finish(by_study[k]));
  }
  return summaries;
}

RunSummary run_study(const Manifest& manifest, const RunOptions& options) {
  return run_studies({&manifest}, {options}).front();
}

std::vector<int> parse_trial_list(const std::string& text, const std::string& where,
                                  int trial_count) {
  const std::string allowed = trial_count == 1
                                  ? "the study has 1 trial, index 0"
                                  : "the study has " + std::to_string(trial_count) +
                                        " trials, indices 0 to " + std::to_string(trial_count - 1);
  const auto bad = [&](const std::string& part, const std::string& what) {
    return InputError(where, "\"" + part + "\" " + what +
                                 " (use indices and ranges such as 0,3,5-9; " + allowed + ")");
  };
  if (text.empty()) throw bad(text, "selects no trial");
  // Marks, not a list: ranges that repeat or overlap cost no more than the study's trials.
  std::vector<char> selected(static_cast<std::size_t>(std::max(trial_count, 0)), 0);
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string part =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (part.empty()) throw bad(text, "has an empty part between commas");
    const auto dash = part.find('-', 1);
    // An index: digits only, below trial_count (at most 9 significant digits: stoi cannot
    // overflow).
    const auto number = [&](const std::string& s) {
      if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) {
        if (!s.empty() && s[0] == '-') throw bad(part, "is negative: trial indices start at 0");
        throw bad(part, "is not a trial index or range");
      }
      const std::size_t digits =
          s.find_first_not_of('0') == std::string::npos ? 1 : s.size() - s.find_first_not_of('0');
      if (digits > 9 || std::stoi(s) >= trial_count) {
        throw bad(part, "goes beyond the last trial");
      }
      return std::stoi(s);
    };
    if (dash == std::string::npos) {
      selected[static_cast<std::size_t>(number(part))] = 1;
    } else {
      const int first = number(part.substr(0, dash)), last = number(part.substr(dash + 1));
      if (last < first) throw bad(part, "ends before it starts");
      std::fill(selected.begin() + first, selected.begin() + last + 1, 1);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::vector<int> out;
  for (int t = 0; t < trial_count; ++t) {
    if (selected[static_cast<std::size_t>(t)] != 0) out.push_back(t);
  }
  return out;
}

}  // namespace xcsfarm::engine
