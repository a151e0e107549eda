#pragma once
// The HDF5 file of one finished trial, trials/<experiment>/trial-NNN.h5 (docs/RESULTS.md): root
// attributes name the study, experiment, trial, its seed, the resolved configuration as JSON, its
// hash, the schema and engine versions; groups /tests and /curve hold one dataset per record
// column (engine/records.hpp), /population the final receptive fields' columns, /movement the
// single movement (only when the trial recorded one) and /timing the wall-clock time. Everything
// but /timing is a deterministic function of the manifest, so
//   h5diff --exclude-path /timing a.h5 b.h5
// compares two runs of a trial. The file is written durably and sealed (engine/hdf5.hpp).

#include <cstdint>
#include <string>

#include "engine/manifest.hpp"
#include "engine/records.hpp"

namespace xcsfarm::engine {

// The schema version written to (and required of) trial files and results.h5.
inline constexpr int kResultsSchemaVersion = 1;

// <study_dir>/trials/<experiment>/trial-NNN.h5 (the trial index zero padded to 3 digits or more).
std::string trial_result_path(const std::string& study_dir, const std::string& experiment,
                              int trial);

// Writes the finished trial's own file at `path` (temporary name, fsync, rename; creates the
// parent directories).
void write_trial_file(const std::string& path, const Manifest& manifest,
                      const Experiment& experiment, int trial, const TrialRecords& records);

// A trial file read back, with its identity.
struct TrialFile {
  std::string study;
  int trial = 0;
  std::uint64_t seed = 0;
  TrialRecords records;
};

// Reads a trial file back exactly (every double bit-identical). Throws InputError naming `path`
// for a file that is not an xcsf-arm trial file, is truncated or corrupt, is of another schema
// version, or belongs to another experiment or configuration: its configuration must be the
// experiment's (by hash, or, for a file an earlier engine wrote, as resolved by this engine).
TrialFile read_trial_file(const std::string& path, const Experiment& experiment);

// read_trial_file(path, experiment) of the file at trial `trial`'s place, which must hold that
// trial of `manifest`'s study, with its seed: a file copied from another trial or study is an
// InputError like any damaged file.
TrialFile read_trial_file(const std::string& path, const Manifest& manifest,
                          const Experiment& experiment, int trial);

}  // namespace xcsfarm::engine
