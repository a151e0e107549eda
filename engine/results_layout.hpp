#pragma once
// The datasets a trial's records become, shared by the trial file (engine/trial_file.cpp) and the
// study's results.h5 (engine/results_merge.cpp), which copies the populations and movements.
// Internal to the engine.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/hdf5.hpp"
#include "engine/manifest.hpp"
#include "engine/records.hpp"

namespace xcsfarm::engine {

inline constexpr char kTrialFormat[] = "xcsf-arm trial";
inline constexpr char kResultsFormat[] = "xcsf-arm results";

// "trial-NNN" (zero padded to at least 3 digits).
std::string trial_group_name(int trial);

// One dataset per column of the records (named as RecordColumns<Record> names them, of the
// column's type) and the attribute `points`. Instantiated for TestPoint and CurvePoint.
template <typename Record>
void write_records(const h5::Group& g, const std::vector<Record>& records);
template <typename Record>
std::vector<Record> read_records(const h5::Group& g);

// The population's integer attributes, the attribute `fields` (K) and one dataset per column
// (K x its shape).
void write_population(const h5::Group& g, const ReceptiveFields& population);
ReceptiveFields read_population(const h5::Group& g);

bool has_movement(const MovementTrace& m);
void write_movement(const h5::Group& g, const MovementTrace& m);

// One experiment's trials as a results file holds them, in trial order (a missing trial: empty,
// present 0). All present trials have the test and curve iterations given here.
struct ExperimentTrials {
  std::vector<std::optional<TrialRecords>> trials;
  std::vector<std::uint8_t> present;
  std::vector<std::uint64_t> seeds;
  std::vector<std::int64_t> test_iterations, curve_iterations;
};

// Writes a results file of `manifest`'s study at `out_path` (durably, engine/hdf5.hpp): every
// experiment in manifest order with the trials `read` gives for it (called once per experiment,
// so only one experiment's trials are held at a time), the root attributes of docs/RESULTS.md
// (`complete` when no trial is missing) and the string attributes `provenance`.
void write_results_file(const std::string& out_path, const Manifest& manifest,
                        const std::function<ExperimentTrials(const Experiment&)>& read,
                        const std::vector<std::pair<std::string, std::string>>& provenance);

}  // namespace xcsfarm::engine
