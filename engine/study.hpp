#pragma once
// Running a study (docs/USER_GUIDE.md): every trial of every experiment of a manifest, in
// parallel in a TBB task arena, each trial checkpointing so an interrupted study resumes where it
// stopped, bit-identically; finished trials leave their own HDF5 file (engine/trial_file.hpp) and,
// when the whole study is done, results.h5 is written from them (engine/results.hpp). The study
// directory: engine/study_dir.hpp.

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

#include "engine/manifest.hpp"
#include "engine/stop.hpp"
#include "engine/study_dir.hpp"

namespace xcsfarm::engine {

// The most worker threads a run may have (--jobs).
inline constexpr int kMaxJobs = 1024;

struct RunOptions {
  std::string out_dir;      // the study directory; default results/<study>
  int jobs = 0;             // worker threads, at most kMaxJobs; 0: the hardware's concurrency
  std::vector<int> trials;  // trial indices to run (each experiment); empty: all
  std::vector<std::string> experiments;  // only these experiments (by name); empty: all
  bool restart = false;                  // discard a stored study instead of resuming it
  // A selected trial that another live run claims or runs (engine/study_dir.hpp): false, the
  // run stops with an error before starting anything; true, the trial is left to that run (Slurm
  // array tasks of two submissions that overlap).
  bool skip_running = false;
  int checkpoint_every = 1;             // test points between checkpoints
  std::int64_t stop_granularity = 500;  // iterations between checks for a stop request
  bool quiet = false;                   // no progress or log lines on `progress`
  bool live = false;                 // a live progress line (for a terminal) instead of log lines
  std::ostream* progress = nullptr;  // where progress goes (the CLI: stderr)
  // A test seam: called after every stretch of learning (at most stop_granularity iterations) of
  // a trial, with the experiment's name, the trial index and the iterations learnt so far; what
  // it throws fails that trial as any other failure would. Empty in normal runs.
  std::function<void(const std::string& experiment, int trial, std::int64_t iteration)>
      after_learning;
};

struct RunSummary {
  std::string study_dir;
  int selected = 0;  // trials this run was asked for
  int skipped = 0;   // already done before this run
  int done = 0;      // finished by this run
  int interrupted = 0;
  std::vector<std::string> left_running;  // selected but run by another process (skip_running)
  std::vector<std::pair<std::string, std::string>> failed;  // "experiment/trial-NNN", message
  bool results_written = false;                             // results.h5 (the study is complete)
  std::vector<std::string> missing;  // trials of the study not done (when results.h5 is not)
};

// Runs (or resumes) `manifest`'s study. Throws InputError (nothing created) for a bad trial
// selection or, unless options.restart, a stored study whose identity differs; std::runtime_error
// when another live run claims or runs any selected trial of the study. The run claims its trials
// for its whole length with one lock and locks each trial only while running it. A trial that
// throws is marked failed and the others go on. On a stop request (request_stop(), e.g. from
// SIGINT or SIGTERM) running trials checkpoint, also from inside an offline test or the single
// movement, and the call returns with them counted as interrupted.
RunSummary run_study(const Manifest& manifest, const RunOptions& options);

// Several studies as one run, each in its own directory with its own options (out_dir, trials,
// ...; the first's jobs for all): every study is claimed as run_study() claims it, in the given
// order (a study that cannot be claimed throws, releasing those before it), then the trials of
// all of them share one pool of workers, the longest expected first (a trial's measured time
// where it ran before, else a model of the engine's costs from its arm, N, iterations and tests),
// so that both cores stay busy to the end; each study is then summed up and its results.h5
// written as run_study() does. The order changes no result. Throws InputError for two manifests
// of one study directory.
std::vector<RunSummary> run_studies(const std::vector<const Manifest*>& manifests,
                                    const std::vector<RunOptions>& options);

// Parses a trial selection of a study of `trial_count` trials per experiment: comma-separated
// indices and inclusive ranges, e.g. "0,3,5-9", each index in 0 .. trial_count - 1. Throws
// InputError naming `where` and saying what is wrong with the part for anything else.
std::vector<int> parse_trial_list(const std::string& text, const std::string& where,
                                  int trial_count);

}  // namespace xcsfarm::engine
