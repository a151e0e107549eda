#pragma once
// HDF5 results (DESIGN.md section 6; the layout is documented dataset by dataset in
// docs/RESULTS.md).
//
// Every finished trial writes its own file, trials/<experiment>/trial-NNN.h5, and results.h5 is
// merged from those files, so no HDF5 file is ever the only copy of anything while it is open.
// Both are written under `<path>.tmp`, closed, fsync'ed, renamed over `<path>`, and the directory
// is fsync'ed: a file at the final path is always complete.
//
// Everything in a file is a deterministic function of the manifest except the wall-clock time,
// which lives only under the group /timing, so
//   h5diff --exclude-path /timing a.h5 b.h5
// compares two runs of the same study (exit code 0 when they are identical).
//
// Errors: a file given by the user that is not one of ours, is truncated or corrupt, or belongs to
// another schema version, experiment or configuration throws InputError naming the file and the
// dataset or attribute; a failure to write throws std::runtime_error naming both. HDF5's own error
// stack is never printed.

#include <string>
#include <utility>
#include <vector>

#include "engine/manifest.hpp"
#include "engine/trial.hpp"

namespace xcsfarm::engine {

// The schema version written to (and required of) trial files and results.h5.
inline constexpr int kResultsSchemaVersion = 1;

// <study_dir>/trials/<experiment>/trial-NNN.h5 (the trial index zero padded to 3 digits or more).
std::string trial_result_path(const std::string& study_dir, const std::string& experiment,
                              int trial);

// Writes the finished trial's own file at `path` (temporary name, fsync, rename; creates the
// parent directories). Root attributes name the study, experiment, trial, its seed
// (trial_seed()), the resolved configuration as JSON, its hash, the schema and engine versions;
// groups /tests, /curve, /population, /movement (only when the trial recorded one) and /timing.
void write_trial_file(const std::string& path, const Manifest& manifest,
                      const Experiment& experiment, int trial, const TrialRecords& records);

// Reads a trial file back exactly (every double bit-identical). Throws InputError naming `path`
// for a file that is not an xcsf-arm trial file, is truncated or corrupt, is of another schema
// version, or belongs to another experiment or to a configuration whose hash is not
// experiment.hash.
TrialRecords read_trial_file(const std::string& path, const Experiment& experiment);

struct MergeReport {
  int present = 0;                                   // trial files found and merged
  int expected = 0;                                  // experiments x trials of the manifest
  std::vector<std::pair<std::string, int>> missing;  // (experiment, trial) without a trial file
};

// Merges every existing trial file of the study (trials 0 .. manifest.trials - 1 of every
// experiment) into `out_path` (temporary name, fsync, rename): per experiment the per-trial series
// (trials x tests, trials x curve points; NaN rows for missing trials), the quantiles over the
// present trials at each test point (Hyndman-Fan type 7, numpy's default), the final populations
// and the movement traces. The root attribute `complete` is 1 only when no trial is missing.
// Throws InputError when a trial file exists but cannot be read, belongs to another study, trial,
// seed or configuration, or has other test or curve iterations than the experiment's other trials.
MergeReport write_results(const std::string& study_dir, const Manifest& manifest,
                          const std::string& out_path);

// Whether results.h5 at `results_path` holds every trial of its study (its root attribute
// `complete`; merge writes partial files). Throws InputError naming the file when it is not a
// readable xcsf-arm results file.
bool results_complete(const std::string& results_path);

// Writes, for every experiment of results.h5 at `results_path`, into `out_dir` (created):
//   <name>_reach.csv, <name>_path_efficiency.csv: iteration,min,q1,median,q3,max per test point;
//   <name>_curve.csv: trial,iteration,macro,micro,mean_error,learning_share per present trial
//   and curve point (long format).
// Numbers are printed with %.17g (exact round trip; NaN as "nan"). Throws InputError naming the
// file when it is not an xcsf-arm results file, std::runtime_error when a CSV cannot be written.
void export_csv(const std::string& results_path, const std::string& out_dir);

// Hyndman-Fan type 7 quantile (numpy.quantile's default 'linear' method) of `values` (sorted
// ascending, not empty) at probability p in [0, 1]: h = (n - 1) p, x[floor h] + (h - floor h)
// (x[floor h + 1] - x[floor h]), evaluated as numpy does.
double type7_quantile(const std::vector<double>& sorted, double p);

}  // namespace xcsfarm::engine
