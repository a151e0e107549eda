#pragma once
// What one trial holds in memory, estimated from its configuration before anything runs, so that
// validation refuses a configuration that could only end in std::bad_alloc (iterations 10^12 with
// a curve point every iteration, max_population 2^31 - 1) instead of letting it start. The
// estimate counts what grows with the configuration: the test and curve points (in the trial,
// in its records and checkpoint images, and as the trial file's columns), the learner's
// population storage and its export, the test tasks and the single movement's trace. What is
// fixed (the arm, the program, HDF5) is left out.

#include <string>

#include "engine/trial_config.hpp"

namespace xcsfarm::engine {

// kMaxTrialBytes and kMaxExperimentRecordBytes, the limits, are in engine/trial_config.hpp.

struct TrialMemory {
  double curve_points = 0.0;    // iterations / record_interval
  double test_points = 0.0;     // iterations / test.interval
  double fields = 0.0;          // max_population (the oracle's trial reserves room for as many)
  double tasks = 0.0;           // test.tasks
  double movement_steps = 0.0;  // movement.steps when enabled, else 0

  double records = 0.0;     // bytes of the test and curve points, all their copies
  double learner = 0.0;     // bytes of the learner's population storage and its receptive fields
  double test_tasks = 0.0;  // bytes of the test tasks
  double movement = 0.0;    // bytes of the movement's trace and its copy in the trial file
  double kept = 0.0;        // bytes of the trial's records read back from its file (as merged)

  double total() const { return records + learner + test_tasks + movement; }
};

// The estimate for `config`; its arm must be valid.
TrialMemory estimate_trial_memory(const TrialConfig& config);

// "1 GiB", "37.3 GiB", "820 KiB".
std::string format_bytes(double bytes);

// "about 37.3 GiB for 1000000000000 curve points, 1000000000000 test points, 4 receptive
// fields, 1 test task": what the estimate is made of.
std::string describe_memory(const TrialMemory& memory);

// The key (relative to the configuration) of the field whose part of the estimate is largest:
// iterations (the test and curve points), xcsf/max_population, test/tasks or movement/steps.
const char* largest_memory_key(const TrialMemory& memory);

}  // namespace xcsfarm::engine
