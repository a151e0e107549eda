#pragma once
// The configuration of one trial (paper sections 3.2 and 4; DESIGN.md section 5), with the paper's
// settings as defaults, and its JSON form. Every field documents its unit and meaning; the JSON
// names are the struct's field names. Unknown keys and out-of-range values are rejected with the
// field's JSON pointer.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "arm/arm_model.hpp"
#include "arm/controller.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "learners/xcsf_options.hpp"

namespace xcsfarm::engine {

enum class LearnerKind {
  kXcsf,    // the paper's learner
  kOracle,  // the arm's analytic Jacobian as one local model of weight 1: the ceiling
};

std::string learner_name(LearnerKind kind);

// The length unit in which XCSF sees task-space positions (the Cartesian coordinates, the
// egocentric distance d; angles stay in radians). The paper states every length in cm (arm length
// 100 cm, shoulder at [15, -10, 0] cm, Fig. 4's error "less than 0.004 cm"), and its target error
// eps0 = 0.001 only lets learning start in those units: in metres, the motion that motor noise
// alone causes at the start (about 0.5 mm per step) is already within eps0 of the untrained
// prediction 0, so learning from failures never begins (measured; see REPRODUCTION.md). The arm,
// the controller and every reported distance stay in metres; only the learner's outputs are scaled.
enum class LengthUnit { kCentimetre, kMetre };

std::string length_unit_name(LengthUnit unit);
// 100 for cm, 1 for m.
double length_unit_per_metre(LengthUnit unit);

// Goal babbling during learning (paper section 4): goals are end effectors of postures drawn
// uniformly within the joint limits, so every goal is reachable; the controller asks for
// xi_dot = goal - xi. A new goal is drawn when the end effector is within reach_distance of the
// goal, or when max_steps steps were spent on it (the greedy controller can stall at joint limits).
struct BabblingOptions {
  double reach_distance = 0.05;  // fraction of the arm length (Cartesian distance)
  int max_steps = 200;           // control steps per goal
};

// The offline reaching test (paper section 4.1), run on a const learner: no learner state changes.
struct TestOptions {
  // Learning iterations between tests (K; the paper: 10,000). Tests run at K, 2K, ..., and the
  // iteration count must be a multiple of it.
  std::int64_t interval = 10'000;
  int tasks = 1'000;  // T: reaching tasks per test
  // Start postures are uniform in the inner (1 - 2 start_margin) of each joint's range (paper:
  // the inner 80 %, margin 0.1).
  double start_margin = 0.1;
  // The goal is the end effector of the start posture moved by U(-goal_offset, goal_offset) times
  // each joint's range, clamped to the limits: "a short way off in configuration space", so that
  // the greedy controller's straight task-space path exists (paper section 4.1). 0.1 of the range
  // is at most 0.39 rad for q1 and 0.12 rad for q7; the Cartesian start-goal distance has a median
  // of about 0.2 m on the paper's arm.
  double goal_offset = 0.1;
  // A task succeeds once the Cartesian distance to the goal is below this fraction of the arm
  // length (paper: 5 %), in either task space; the task ends there.
  double success_distance = 0.05;
  // Control steps before an unreached task is given up. At most 0.01 rad per joint per step the
  // end effector moves at most about 1 cm per step, so 300 steps cover the farthest test goals
  // several times over.
  int max_steps = 300;
  // Motor noise during the test, from the test's own random stream (the same at every test point).
  bool noise = true;
};

// The single movement of paper section 4.4 (Figs. 9 and 10), run after learning when enabled.
struct MovementOptions {
  bool enabled = false;
  std::vector<double> start;               // rad per active joint; empty: q = 0 clamped
  Eigen::Vector3d goal{0.25, 0.0, -0.70};  // Cartesian m, shoulder frame
  int steps = 1'000;                       // control steps recorded
  int switch_at = 500;                     // step at which the preference starts
  std::string joint = "q6";                // the joint preferred after the switch
  double angle = -1.4;                     // rad (Fig. 9's caption; the text says 1.4)
  bool noise = true;                       // motor noise during the movement
};

struct TrialConfig {
  arm::ArmSpec arm = arm::paper7_spec();  // "arm": a built-in name, a file, or an object
  arm::TaskSpace task_space = arm::TaskSpace::kCartesian;
  LearnerKind learner = LearnerKind::kXcsf;
  learners::XcsfOptions xcsf;                                // "xcsf": the learner's options
  LengthUnit learner_length_unit = LengthUnit::kCentimetre;  // "learner_length_unit": cm or m
  std::int64_t iterations = 500'000;                         // learning iterations (control steps)
  arm::MotorNoiseOptions noise;                              // "noise": {"fraction", "basis"}
  double null_space_gain = 0.1;       // s of the centre constraint (paper eq. 4)
  arm::ControllerOptions controller;  // "controller": cutoffs, damping, limit_aware
  BabblingOptions babbling;
  TestOptions test;
  std::int64_t record_interval = 1'000;  // iterations per learning-curve point
  std::uint64_t seed = 1;                // the trial's seed (all its random streams)
  MovementOptions movement;
};

// Reads a trial configuration over the defaults; `base_dir` resolves relative arm file paths.
// Throws InputError listing every problem, each named by its JSON pointer below `pointer`.
TrialConfig trial_config_from_json(const nlohmann::json& j, const std::string& pointer = "",
                                   const std::string& base_dir = ".");

// The fully resolved configuration (every default filled in, the arm inline).
nlohmann::json to_json(const TrialConfig& config);

}  // namespace xcsfarm::engine
