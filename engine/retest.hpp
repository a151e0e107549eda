#pragma once
// Testing stored final populations again (`xcsf-arm retest`, docs/USER_GUIDE.md): the offline
// test of paper section 4.1 and the single movement of section 4.4 rerun on the populations a
// study's trials left, under another test configuration and without relearning. A trial's test
// tasks and motor noise come from its seed exactly as in the trial (engine/evaluation.hpp), so
// with the trial's own configuration a retest gives its final test point bit for bit.
//
//   RetestSource s = read_retest_source("results/fig5b/results.h5");   // or a trial file
//   RetestResult r = retest(s, {read_retest_changes("offset.json"), "offset.json", 2});
//   write_retest_results("offset.h5", s, r);                           // a results.h5 layout

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "arm/arm_model.hpp"
#include "core/receptive_fields.hpp"
#include "engine/evaluation.hpp"
#include "engine/manifest.hpp"
#include "engine/records.hpp"

namespace xcsfarm::engine {

// What a trial file or a study's results.h5 holds of its trials' ends.
struct RetestSource {
  struct StoredTrial {
    std::uint64_t seed = 0;
    ReceptiveFields population;
    double reach = 0.0;  // the trial's own final test point
    double path_efficiency = 0.0;
  };
  struct StoredExperiment {
    std::string name;
    nlohmann::json config;  // the stored resolved configuration (as written, maybe by an
                            // earlier engine)
    std::vector<std::optional<StoredTrial>> trials;  // by trial index; empty: not present
  };
  std::string path;
  std::string format;  // "xcsf-arm trial" or "xcsf-arm results"
  std::string study;
  std::uint64_t seed = 0;
  int trials = 0;           // trial indices 0 .. trials - 1 (a trial file: its index + 1)
  nlohmann::json manifest;  // the study's manifest as given (null for a trial file)
  std::string engine_version;
  std::vector<StoredExperiment> experiments;
};

// Reads the final populations, seeds and configurations of a trial file or a results.h5. Throws
// InputError naming the file for anything else, or a damaged or unreadable file.
RetestSource read_retest_source(const std::string& path);

// The keys of a trial configuration that a retest may change: how the stored populations are
// tested, never what they learnt.
const std::vector<std::string>& retest_keys();

// The changes in the file at `path`: a JSON object holding any of retest_keys(), each merged
// (RFC 7386) onto every trial's configuration, e.g. {"test": {"goal_offset": 0.05}}. Throws
// InputError naming the file and the key for anything else.
nlohmann::json read_retest_changes(const std::string& path);

struct RetestOptions {
  nlohmann::json changes = nlohmann::json::object();  // read_retest_changes()
  std::string changes_source = "--test";              // names the changes in messages
  int jobs = 1;        // trials tested at a time; 0: as many as the hardware runs at once
  bool tasks = false;  // also record every task (RetestedTrial::tasks)
};

// One task of a retest: how it ended, where it started and how the learnt model there compares
// with the arm's: the activity-weighted mean of the local models at the start posture against
// the true task Jacobian, ||J_learnt - J||_F / ||J||_F (NaN where no model is active).
struct RetestTask {
  TaskOutcome outcome;
  arm::JointVector start;  // normalised: each active joint's range mapped to [0, 1]
  int models = 0;          // local models active at the start posture
  double jacobian_error = 0.0;
};

struct RetestedTrial {
  std::string experiment;
  int trial = 0;
  TestPoint test;             // at the trial's last iteration
  MovementTrace movement;     // when the configuration enables the single movement
  double stored_reach = 0.0;  // the trial's own final test point
  double stored_path_efficiency = 0.0;
  double seconds = 0.0;
  std::vector<RetestTask> tasks;  // with RetestOptions::tasks, in task order
};

struct RetestResult {
  // The source's study with every experiment's retest configuration (its stored configuration
  // with the changes), as a results file names it.
  Manifest manifest;
  std::vector<RetestedTrial> trials;  // present trials, by experiment (source order), then index
};

// Tests every present trial of `source` under its configuration with `options.changes`. The
// result does not depend on options.jobs. Throws InputError naming the changes' source and the
// JSON pointer when the changed configuration is invalid, or the source and the population when
// a population does not fit its configuration; StopRequested on SIGINT or SIGTERM.
RetestResult retest(const RetestSource& source, const RetestOptions& options);

// Writes the tasks of every trial of `result` (retested with RetestOptions::tasks) as CSV:
// experiment,trial,task,reached,steps,path_efficiency,models,jacobian_error,x1..xn (the start
// posture normalised per active joint); numbers with %.17g. Throws std::runtime_error naming the
// file when it cannot be written (nothing is left at `path` then).
void write_retest_tasks(const std::string& path, const RetestResult& result);

// Writes `result` as a results file (docs/RESULTS.md: one test point per trial, at the trial's
// last iteration; no learning curve; the stored populations; the movements when enabled) with the
// source's provenance in root attributes (retest_source, retest_source_format,
// retest_source_engine_version, retest_source_configs, retest_changes).
void write_retest_results(const std::string& out_path, const RetestSource& source,
                          const RetestOptions& options, const RetestResult& result);

}  // namespace xcsfarm::engine
