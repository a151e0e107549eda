#pragma once
// The offline evaluation of paper section 4.1: learning is frozen and T reaching tasks measure
// the model. The task set is drawn once per trial from the evaluation's own random stream, so it is
// the same at every test point and drawing it does not disturb the learning stream.
//
// A task: a start posture uniform in the inner (1 - 2 start_margin) of every joint's range, and as
// goal the end effector of the start posture moved by U(-goal_offset, goal_offset) x range per
// joint (clamped; on a body with locked joints the start is clamped too). Tasks whose goal is
// already within the success distance of the start are drawn again, so every task needs a movement.
// A task succeeds once the Cartesian distance to the goal is below success_distance x arm length,
// in either task space; it ends there or after max_steps steps.
//
// Path efficiency of a reached task: the straight-line Cartesian distance from the start to where
// the end effector was when the task succeeded, over the Cartesian distance it travelled until then
// (1 for a straight path). `path_efficiency` averages it over the reached tasks; unreached tasks
// are left out of it, and `path_efficiency_all` counts them as 0.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "arm/arm_model.hpp"
#include "arm/controller.hpp"
#include "engine/control_step.hpp"
#include "engine/learner.hpp"
#include "engine/records.hpp"
#include "engine/trial_config.hpp"

namespace xcsfarm::engine {

struct ReachingTask {
  arm::JointVector start;          // rad
  Eigen::Vector3d goal_cartesian;  // m, shoulder frame: the end effector of `goal` clamped
  arm::JointVector goal;           // rad, the goal posture before clamping
};

// `tasks` (drawn on another body) for the changed body `model`: the same start and goal
// postures, clamped to its limits and locks, and the goal's end effector on it, so that every
// task stays reachable. A task's start and goal may then lie closer than the success distance.
std::vector<ReachingTask> retarget_tasks(const arm::ArmModel& model,
                                         const std::vector<ReachingTask>& tasks);

// Throws InputError naming /test/goal_offset when 100,000 draws in a row give no task (every
// goal within the success distance of its start: goal_offset 0, success_distance 1).
std::vector<ReachingTask> make_test_tasks(const arm::ArmModel& model, const TestOptions& options,
                                          Rng& rng);

struct EvaluationContext {
  Plant plant;
  const arm::SecondaryTask& secondary;  // the centre constraint
  arm::MotorNoiseOptions noise;         // used when options.noise
  const TestOptions& options;
  // The unit of the success distance: the arm length of the body before any change (so that
  // reach before and after a body change is judged alike).
  double arm_length;
};

// How one task of a test ended.
struct TaskOutcome {
  bool reached = false;
  int steps = 0;            // to success, or max_steps
  double efficiency = 0.0;  // path efficiency of a reached task, else 0
};

// Runs every task on the const learner. Motor noise, when on, comes from one random stream per task
// seeded by (seed, 3, task index): the result does not depend on how tasks are scheduled, and every
// test point of a trial sees the same noise on the same tasks (common random numbers), so test
// points differ only by what was learnt.
// With `outcomes`, every task's outcome is stored there too, in task order.
//
// With `threads` > 1 the tasks run in parallel, on the threads of the calling task arena (TBB: a
// study's idle workers join in) or, under ThreadSanitizer, on `threads` threads of their own. Each
// thread follows its tasks with its own workspace, and the sums are formed in task order, so the
// result is bit for bit the serial one.
TestResult run_offline_test(const EvaluationContext& context, const KinematicsLearner& learner,
                            const std::vector<ReachingTask>& tasks, std::uint64_t seed,
                            std::vector<TaskOutcome>* outcomes = nullptr, int threads = 1);

// Runs `work` where run_offline_test(..., threads) has `threads` threads to run on (a task arena of
// that size), e.g. a single trial given several cores.
void with_test_threads(int threads, const std::function<void()>& work);

}  // namespace xcsfarm::engine
