#pragma once
// Running a study (DESIGN.md sections 1 and 6): every trial of every experiment of a manifest, in
// parallel in a TBB task arena, each trial checkpointing so an interrupted study resumes where it
// stopped, bit-identically; finished trials leave their own HDF5 file and, when the whole study is
// done, results.h5 is written from them.
//
// The study directory (docs/RESULTS.md):
//   study.json                     the study's identity: the manifest as given, every experiment's
//                                  resolved configuration and hash, the engine version
//   manifest.json                  a copy of the manifest as given
//   run.log                        one line per test point, finished trial, failure and run
//   study.lock                     held briefly while study.json or results.h5 are written
//   slurm/                         xcsf-arm slurm's job scripts and their logs (engine/slurm.hpp)
//   trials/<experiment>/trial-NNN.h5           a finished trial (its presence marks completion)
//                       trial-NNN.ckpt         the trial's last checkpoint (removed once done)
//                       trial-NNN.ckpt.prev    the one before it, the fallback (removed once done)
//                       trial-NNN.*.bad        a damaged checkpoint or trial file, set aside
//                       trial-NNN.status.json  pending | running | done | failed, attempts
//                       trial-NNN.lock         held by the process running the trial
//   results.h5                     every trial of every experiment, with quartiles over trials

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "engine/files.hpp"
#include "engine/manifest.hpp"

namespace xcsfarm::engine {

// ---- the study directory ----------------------------------------------------------------------

// "<experiment>/trial-NNN" (NNN zero-padded to at least 3 digits), as messages name a trial.
std::string trial_name(const std::string& experiment, int trial);

// `<study_dir>/trials/<experiment>/trial-NNN<suffix>` (NNN zero-padded to at least 3 digits).
std::string trial_path(const std::string& study_dir, const std::string& experiment, int trial,
                       const std::string& suffix);

// The study's identity as stored in study.json: what a resumed run must match.
nlohmann::json study_identity(const Manifest& manifest);

// Reads study.json of `study_dir` back into a manifest (from the stored resolved configurations,
// so arm files need not exist any more). Throws InputError naming the file when it is missing,
// unreadable or of another schema version.
Manifest load_study(const std::string& study_dir);

// What differs between a stored study identity and a manifest's, one line per difference (empty
// when they match): the seed, the number of trials, experiments added or removed, and for a
// changed experiment the JSON pointers of its changed settings with both values.
std::vector<std::string> study_differences(const nlohmann::json& stored,
                                           const nlohmann::json& current);

enum class TrialState { kPending, kRunning, kDone, kFailed, kInterrupted };
std::string trial_state_name(TrialState state);

// One trial's status file, written atomically at every checkpoint and state change.
struct TrialStatus {
  TrialState state = TrialState::kPending;
  int attempts = 0;             // runs that started this trial
  std::int64_t iteration = 0;   // learning iterations done (at the last checkpoint or finish)
  std::int64_t iterations = 0;  // the trial's total
  double seconds = 0.0;         // compute time of the checkpointed progress, over all attempts
  std::optional<double> reach;  // the reach share at the last test point
  std::string message;          // the failure's message, or how the trial was interrupted
  long pid = 0;                 // the process that last ran it
  std::string host;
};

nlohmann::json to_json(const TrialStatus& status);
TrialStatus trial_status_from_json(const nlohmann::json& j);

// The status of every trial of a study, as the status command shows it: a trial whose status file
// says running but whose lock no live process holds is reported as interrupted.
struct TrialView {
  std::string experiment;
  int trial = 0;
  TrialStatus status;
};
std::vector<TrialView> study_status(const std::string& study_dir, const Manifest& manifest);

// Creates the study directory or checks it: under the study lock, writes study.json and
// manifest.json for a new study, or compares the stored identity with `manifest`'s (InputError
// listing the differences unless `restart`, which discards the stored trials and results unless a
// live process runs one of them). Returns the study lock, still held; a stored study of another
// engine version puts a note in `version_note` (when given).
FileLock claim_study(const Manifest& manifest, const std::string& dir, bool restart,
                     std::string* version_note = nullptr);

// The experiments of `manifest` named in `names`, in the manifest's order (all when `names` is
// empty); an unknown name is an InputError at `where` that lists the study's experiments.
std::vector<const Experiment*> select_experiments(const Manifest& manifest,
                                                  const std::vector<std::string>& names,
                                                  const std::string& where);

// ---- running --------------------------------------------------------------------------------

struct RunOptions {
  std::string out_dir;                   // the study directory; default results/<study>
  int jobs = 0;                          // worker threads; 0: the hardware's concurrency
  std::vector<int> trials;               // trial indices to run (each experiment); empty: all
  std::vector<std::string> experiments;  // only these experiments (by name); empty: all
  bool restart = false;                  // discard a stored study instead of resuming it
  // A selected trial that another live process is running: false, the run stops with an error
  // before starting anything; true, the trial is left to that process (Slurm array tasks of two
  // submissions that overlap).
  bool skip_running = false;
  int checkpoint_every = 1;             // test points between checkpoints
  std::int64_t stop_granularity = 500;  // iterations between checks for a stop request
  bool quiet = false;                   // no progress or log lines on `progress`
  bool live = false;                 // a live progress line (for a terminal) instead of log lines
  std::ostream* progress = nullptr;  // where progress goes (the CLI: stderr)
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
// when another live process is running any selected trial of the study. A trial that throws is
// marked failed and the others go on. On a stop request (request_stop(), e.g. from SIGINT or
// SIGTERM) running trials checkpoint and the call returns with them counted as interrupted.
RunSummary run_study(const Manifest& manifest, const RunOptions& options);

// Asks every running study to stop at its next check (async-signal-safe: it only stores a flag).
void request_stop(int signal_number) noexcept;
// The signal that requested the stop, 0 when none.
int stop_signal() noexcept;
// Clears a stop request (for tests and for long-lived callers).
void clear_stop() noexcept;
// Installs handlers for SIGINT and SIGTERM that call request_stop().
void install_stop_handlers();

// Parses a trial selection: comma-separated indices and inclusive ranges, e.g. "0,3,5-9".
// Throws InputError naming `where` for anything else.
std::vector<int> parse_trial_list(const std::string& text, const std::string& where);

}  // namespace xcsfarm::engine
