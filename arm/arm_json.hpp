#pragma once
// Arm descriptions as JSON (the format of configs/arms/*.json):
//
//   {
//     "name": "paper7",
//     "velocity_limit": 0.01,                  // rad per step, every joint
//     "shoulder_in_view": [0.15, -0.10, 0.0],  // m, shoulder in the egocentric frame
//     "tool": [0.10, 0.0, 0.0],                // m, optional: a held tool, last joint's frame
//     "joints": [
//       {"name": "q1", "axis": "y", "min": -1.0, "max": 2.9, "length": 0.0},
//       ...
//       {"name": "q7", "axis": "y", "min": -0.5, "max": 0.7, "length": 0.25,
//        "active": true, "max_velocity": 0.01}
//     ]
//   }
//
// "name", "velocity_limit" and "shoulder_in_view" default to the paper's values, "tool" to none;
// every joint needs "name", "axis", "min" and "max"; "length" defaults to 0, "active" to true,
// "max_velocity" to the arm's velocity_limit. Unknown keys are rejected.

#include <nlohmann/json.hpp>
#include <string>

#include "arm/arm_model.hpp"

namespace xcsfarm::arm {

// Reads an arm description; `pointer` is where `j` sits in a larger document ("" for a file's
// root). Throws InputError listing every problem (types, unknown keys, and validate()'s rules).
ArmSpec arm_spec_from_json(const nlohmann::json& j, const std::string& pointer = "");

nlohmann::json to_json(const ArmSpec& spec);

// Loads an arm file; problems are named "FILE: /pointer". Throws InputError when the file cannot
// be read, is not JSON, or describes an invalid arm.
ArmSpec load_arm_file(const std::string& path);

// "paper7", "paper2dof" (q1, q4) and "paper3dof" (q1, q2, q4): the built-in arms, or throws
// InputError naming `where`.
ArmSpec builtin_arm(const std::string& name, const std::string& where = "arm");

}  // namespace xcsfarm::arm
