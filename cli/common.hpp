#pragma once
// Helpers shared by the xcsf-arm subcommands: strict parsing of flag values and loading arms.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "arm/arm_model.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::cli {

// Parses "a,b,c" into finite doubles; throws InputError naming `flag` (and the element) otherwise.
std::vector<double> parse_number_list(const std::string& text, const std::string& flag);

// `value` is a path to an arm file when such a file exists, else the name of a built-in arm
// (paper7, paper2dof, paper3dof). Throws InputError naming `flag`.
arm::ArmSpec resolve_arm(const std::string& value, const std::string& flag);

// XCSF's evolutionary event counts (XcsfStatistics) as the "evolution" object of trial and fit
// output: covering and GA events, what became of the offspring, the mean match-set size.
nlohmann::json evolution_json(const learners::XcsfStatistics& s);

// Exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the run failed (I/O, a failed trial, a bug)
inline constexpr int kExitBadInput = 2;  // bad flags, files or manifests: nothing was run

}  // namespace xcsfarm::cli
