#pragma once
// The study directory (docs/RESULTS.md, docs/USER_GUIDE.md): its identity, the per-trial status
// files, and claiming it for a run.
//
//   study.json                     the study's identity: the manifest as given, every experiment's
//                                  resolved configuration and hash, the engine version
//   manifest.json                  a copy of the manifest as given
//   run.log                        one line per test point, finished trial, failure and run
//   study.lock                     held briefly while study.json, a run's claim or results.h5
//                                  are written
//   runs/<host>-<pid>-<n>.lock     a run's claim on its trials, held for the whole run: one lock
//                                  and one descriptor per run, listing the trials it claims
//   slurm/                         xcsf-arm slurm's job scripts and their logs (engine/slurm.hpp)
//   trials/<experiment>/trial-NNN.h5           a finished trial (its presence marks completion)
//                       trial-NNN.ckpt         the trial's last checkpoint (removed once done)
//                       trial-NNN.ckpt.prev    the one before it, the fallback (removed once done)
//                       trial-NNN.*.bad        a damaged checkpoint or trial file, set aside
//                       trial-NNN.status.json  pending | running | done | failed, attempts
//                       trial-NNN.lock         held by the process running the trial, while
//                                              it runs it
//   results.h5                     every trial of every experiment, with quartiles over trials

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/files.hpp"
#include "engine/manifest.hpp"

namespace xcsfarm::engine {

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

// kDamaged is never stored: the status command finds it, a trial file that does not read back
// whole or holds another trial (the next run sets it aside and runs the trial again).
enum class TrialState { kPending, kRunning, kDone, kFailed, kInterrupted, kDamaged };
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
// says running but whose lock no live process holds is reported as interrupted, and one whose
// trial file does not read back as this trial (checksum, format, identity) as damaged.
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

// A trial of a study: its experiment's name and its index.
using TrialKey = std::pair<std::string, int>;

// The trials that live runs of the study claim, each with the run's process. With `remove_dead`
// (only under the study lock, where claims are made), the claim files of runs that died are
// removed. A trial a live run claims is that run's until the run ends, whether it is running,
// waiting for a thread or done: another run refuses to start, or with --skip-running leaves the
// trial to it, as it does a trial whose own lock a live process holds.
std::map<TrialKey, LockHolder> live_claims(const std::string& study_dir, bool remove_dead);

// A run's claim on its trials: one locked file in `<study>/runs/`, released (and removed) when
// the claim is destroyed, or by the kernel when the process dies.
class RunClaim {
 public:
  RunClaim() = default;
  RunClaim(RunClaim&&) noexcept = default;
  RunClaim& operator=(RunClaim&& other) noexcept;
  ~RunClaim();

  // Claims `trials` (make it under the study lock, after live_claims() showed them free).
  // Nothing is claimed, and no file made, when `trials` is empty. Throws std::runtime_error
  // naming the file when it cannot be written.
  static RunClaim make(const std::string& study_dir, const std::vector<TrialKey>& trials);
  void release();

 private:
  std::string path_;
  FileLock lock_;
};

// The experiments of `manifest` named in `names`, in the manifest's order (all when `names` is
// empty); an unknown name is an InputError at `where` that lists the study's experiments.
std::vector<const Experiment*> select_experiments(const Manifest& manifest,
                                                  const std::vector<std::string>& names,
                                                  const std::string& where);

// The status file of a trial, or nothing when it is missing or unreadable (a foreign file).
std::optional<TrialStatus> read_status(const std::string& path);
void write_status(const std::string& path, const TrialStatus& status);

// "process PID on HOST".
std::string holder_text(const LockHolder& h);
// Removes a temporary file a killed run left behind (no error when there is none).
void remove_leftover(const std::string& path);

}  // namespace xcsfarm::engine
