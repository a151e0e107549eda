#include "engine/evaluation.hpp"

#include <random>

#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "core/errors.hpp"
#include "engine/stop.hpp"

namespace xcsfarm::engine {

std::vector<ReachingTask> make_test_tasks(const arm::ArmModel& model, const TestOptions& options,
                                          Rng& rng) {
  std::uniform_real_distribution<double> inner(options.start_margin, 1.0 - options.start_margin);
  std::uniform_real_distribution<double> offset(-options.goal_offset, options.goal_offset);
  const double tolerance = options.success_distance * model.length();
  std::vector<ReachingTask> tasks;
  tasks.reserve(static_cast<std::size_t>(options.tasks));
  // Draws in a row whose goal was within the success distance of the start. With goal_offset 0,
  // or a success distance that a goal_offset's move never leaves, none would ever be drawn.
  constexpr int kMaxRejectedInARow = 100'000;
  int rejected = 0;
  for (long long drawn = 0; static_cast<int>(tasks.size()) < options.tasks; ++drawn) {
    check_stop_every(drawn, 1024);
    if (rejected == kMaxRejectedInARow) {
      throw InputError("/test/goal_offset",
                       "gives no reaching task in " + std::to_string(kMaxRejectedInARow) +
                           " draws: every goal lies within /test/success_distance of its start; "
                           "raise goal_offset or lower success_distance");
    }
    arm::JointVector x(model.dof());
    for (int i = 0; i < model.dof(); ++i) x[i] = inner(rng);
    arm::JointVector start = model.denormalise(x);
    if (model.has_locks()) start = model.clamp(start);
    arm::JointVector goal = start;
    for (int i = 0; i < model.dof(); ++i) goal[i] += offset(rng) * model.range()[i];
    const Eigen::Vector3d goal_cartesian = arm::end_effector(model, model.clamp(goal));
    if ((goal_cartesian - arm::end_effector(model, start)).norm() < tolerance) {
      ++rejected;
      continue;
    }
    rejected = 0;
    tasks.push_back({start, goal_cartesian, goal});
  }
  return tasks;
}

std::vector<ReachingTask> retarget_tasks(const arm::ArmModel& model,
                                         const std::vector<ReachingTask>& tasks) {
  std::vector<ReachingTask> out;
  out.reserve(tasks.size());
  for (const ReachingTask& t : tasks) {
    out.push_back({model.clamp(t.start), arm::end_effector(model, model.clamp(t.goal)), t.goal});
  }
  return out;
}

namespace {

TaskOutcome run_task(const EvaluationContext& c, const KinematicsLearner& learner,
                     LearnerWorkspace& ws, const ReachingTask& task, Rng& rng,
                     arm::MotorNoise& noise, LocalModelSet& models) {
  const arm::ArmModel& model = c.plant.model;
  const double tolerance = c.options.success_distance * c.arm_length;
  const Eigen::Vector3d goal = arm::to_task(model, c.plant.space, task.goal_cartesian);
  arm::JointVector q = task.start;
  Eigen::Vector3d xi, cartesian, next;
  arm::task_kinematics(model, c.plant.space, q, xi, nullptr, &cartesian);
  const Eigen::Vector3d start = cartesian;
  double travelled = 0.0;
  arm::MotorStep step;
  for (int t = 0; t <= c.options.max_steps; ++t) {
    check_stop_every(t, 256);  // at every task's start and every 256 of its steps
    if ((cartesian - task.goal_cartesian).norm() < tolerance) {
      const double efficiency = travelled > 0 ? (cartesian - start).norm() / travelled : 1.0;
      return {true, t, efficiency};
    }
    if (t == c.options.max_steps) break;
    control_step(c.plant, learner, ws, c.secondary, q, xi, goal, c.options.noise ? &noise : nullptr,
                 &rng, models, step);
    q = step.posture;
    arm::task_kinematics(model, c.plant.space, q, xi, nullptr, &next);
    travelled += (next - cartesian).norm();
    cartesian = next;
  }
  return {false, c.options.max_steps, 0.0};
}

}  // namespace

TestResult run_offline_test(const EvaluationContext& context, const KinematicsLearner& learner,
                            const std::vector<ReachingTask>& tasks, std::uint64_t seed,
                            std::vector<TaskOutcome>* outcomes) {
  TestResult result;
  result.tasks = static_cast<int>(tasks.size());
  if (outcomes != nullptr) outcomes->clear();
  const arm::ArmModel& model = context.plant.model;
  arm::MotorNoise noise(model, context.noise);
  LocalModelSet models(3, model.dof());
  // The tasks' postures form paths of small steps: one workspace follows them all, so that the
  // learner may look incrementally (the models are the same bit for bit).
  const std::unique_ptr<LearnerWorkspace> ws = learner.make_workspace();
  double efficiency_sum = 0.0, steps_sum = 0.0;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    std::seed_seq seq{seed, std::uint64_t{3}, static_cast<std::uint64_t>(i)};
    Rng rng(seq);
    noise = arm::MotorNoise(model, context.noise);  // no cached normal draw carries over
    const TaskOutcome outcome = run_task(context, learner, *ws, tasks[i], rng, noise, models);
    if (outcomes != nullptr) outcomes->push_back(outcome);
    if (!outcome.reached) continue;
    ++result.reached;
    efficiency_sum += outcome.efficiency;
    steps_sum += outcome.steps;
  }
  if (result.tasks > 0) {
    result.reach_share = static_cast<double>(result.reached) / result.tasks;
    result.path_efficiency_all = efficiency_sum / result.tasks;
  }
  if (result.reached > 0) {
    result.path_efficiency = efficiency_sum / result.reached;
    result.mean_steps = steps_sum / result.reached;
  }
  return result;
}

}  // namespace xcsfarm::engine
