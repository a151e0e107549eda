#pragma once
// A study's results.h5 (docs/RESULTS.md): every trial file of the study merged, per experiment,
// into per-trial series, their quantiles over trials, the final populations and the single
// movements, and its tables exported as CSV. results.h5 is merged from the trial files, so no
// HDF5 file is ever the only copy of anything while it is open; it is written durably and sealed
// (engine/hdf5.hpp).

#include <string>
#include <utility>
#include <vector>

#include "engine/manifest.hpp"

namespace xcsfarm::engine {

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

// Whether results.h5 at `results_path` is the complete results of `manifest`'s study (its study,
// seed, trial count, experiments and their configuration hashes). Throws InputError naming the
// file when it is not a readable xcsf-arm results file (damaged: its checksum fails).
bool results_current(const std::string& results_path, const Manifest& manifest);

// Writes, for every experiment of results.h5 at `results_path`, into `out_dir` (created):
//   <name>_<series>.csv for every test series with quantiles (reach, path_efficiency, ...):
//   iteration,min,q1,median,q3,max per test point;
//   <name>_curve.csv: trial,iteration and the curve's columns per present trial and curve point
//   (long format).
// Numbers are printed with %.17g (exact round trip; NaN as "nan"). Throws InputError naming the
// file when it is not an xcsf-arm results file, std::runtime_error when a CSV cannot be written.
void export_csv(const std::string& results_path, const std::string& out_dir);

// Hyndman-Fan type 7 quantile (numpy.quantile's default 'linear' method) of `values` (sorted
// ascending, not empty) at probability p in [0, 1]: h = (n - 1) p, x[floor h] + (h - floor h)
// (x[floor h + 1] - x[floor h]), evaluated as numpy does.
double type7_quantile(const std::vector<double>& sorted, double p);

// The test series results.h5 holds with quantiles: every real-valued column of a test point.
std::vector<std::string> quantile_series();

}  // namespace xcsfarm::engine
