#pragma once
// Each subcommand registers itself on the app and, when selected, stores what to run in `action`.

#include <CLI/CLI.hpp>
#include <functional>

#include "cli/app.hpp"

namespace xcsfarm::cli {

void add_arm_command(CLI::App& app, std::function<int()>& action);
void add_reach_command(CLI::App& app, std::function<int()>& action);
void add_fit_command(CLI::App& app, std::function<int()>& action);
void add_trial_command(CLI::App& app, std::function<int()>& action);
// retest: the offline test rerun on stored final populations
void add_retest_command(CLI::App& app, std::function<int()>& action);
void add_validate_command(CLI::App& app, std::function<int()>& action);
// run, resume, status, merge, export
void add_study_commands(CLI::App& app, std::function<int()>& action, const Hooks& hooks);
// slurm: a study as a Slurm job array
void add_slurm_command(CLI::App& app, std::function<int()>& action);
// schema, options: the manifest's JSON Schema and the options reference
void add_reference_commands(CLI::App& app, std::function<int()>& action);

}  // namespace xcsfarm::cli
