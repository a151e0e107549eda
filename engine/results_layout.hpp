#pragma once
// The datasets a trial's records become, shared by the trial file (engine/trial_file.cpp) and the
// study's results.h5 (engine/results_merge.cpp), which copies the populations and movements.
// Internal to the engine.

#include <string>
#include <vector>

#include "engine/hdf5.hpp"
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

}  // namespace xcsfarm::engine
