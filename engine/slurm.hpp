#pragma once
// A study as a Slurm job array (docs/SLURM.md). The engine's own per-trial files decide what is
// left to do, never Slurm's accounting: planning reads each trial's status and result file, so
// submitting the same study again covers exactly the trials that are neither done nor running.
//
// What `xcsf-arm slurm` writes into the study directory, generation G = 1, 2, ... (one per
// submission that had something to do):
//   slurm/array-G.sbatch   the job array: task i runs `xcsf-arm run MANIFEST --out DIR
//                          --experiments E --trials T --jobs $SLURM_CPUS_PER_TASK` for its slice
//   slurm/merge-G.sbatch   `xcsf-arm merge DIR`, submitted with --dependency=afterany on the array
//   slurm/logs/            one log per array task and one per merge job

#include <string>
#include <vector>

#include "engine/manifest.hpp"

namespace xcsfarm::engine {

struct SlurmOptions {
  std::string out_dir;        // the study directory; default results/<study>
  std::string manifest_path;  // the manifest the array tasks run (made absolute)
  std::string executable;     // the xcsf-arm the nodes run (made absolute)
  int trials_per_task = 1;    // trials of one experiment per array task
  int throttle = 0;           // array tasks running at once (%K); 0: no limit
  std::string partition;      // empty: the cluster's default partition
  std::string time;           // per array task, Slurm's formats (e.g. 01:30:00, 2-00:00:00)
  int cpus_per_task = 1;      // also the --jobs of each task's run
  std::string mem;            // per array task, e.g. 512M or 4G; empty: the cluster's default
};

// One array task: some trials of one experiment.
struct SlurmTask {
  std::string experiment;
  std::vector<int> trials;
};

struct SlurmPlan {
  std::string study_dir;              // absolute
  int total = 0;                      // trials of the study
  int done = 0;                       // finished, their result files intact
  std::vector<std::string> running;   // "experiment/trial-NNN" claimed by a live run: left alone
  std::vector<SlurmTask> tasks;       // everything else, sliced
  std::vector<std::string> warnings;  // result files that exist but do not read back (rerun)
  int generation = 0;                 // numbers the files below (0 when there is nothing to do)
  std::string array_script;
  std::string merge_script;
};

// Checks `options` (InputError naming the flag), creates the study directory or checks that it
// holds this manifest's study (as `run` does), and plans the trials that are not done. Writes
// nothing into slurm/ (see write_slurm_scripts).
SlurmPlan plan_slurm(const Manifest& manifest, const SlurmOptions& options);

// Writes the array and merge scripts of `plan` (which must have tasks) as the next generation in
// `<study>/slurm/`, atomically, and fills plan.generation and the script paths.
void write_slurm_scripts(SlurmPlan& plan, const Manifest& manifest, const SlurmOptions& options);

// "0-3,5,7-8": the inverse of parse_trial_list for a sorted list of distinct indices.
std::string format_trial_list(const std::vector<int>& sorted_trials);

// `text` quoted for a POSIX shell (single quotes).
std::string shell_quote(const std::string& text);

}  // namespace xcsfarm::engine
