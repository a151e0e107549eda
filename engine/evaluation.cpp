#include "engine/evaluation.hpp"

#include <atomic>
#include <exception>
#include <memory>
#include <mutex>
#include <random>
#include <thread>
#include <utility>

#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "core/errors.hpp"
#include "engine/stop.hpp"

#ifndef __SANITIZE_THREAD__
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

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

// What one thread of a test needs of its own: a workspace that follows its tasks' postures (the
// learner may look incrementally; the models are the same bit for bit), the local models and the
// motor noise.
struct TaskRunner {
  TaskRunner(const EvaluationContext& context, const KinematicsLearner& learner,
             const TestConstants& constants)
      : noise(context.plant.model, context.noise),
        models(3, context.plant.model.dof()),
        ws(learner.make_workspace()) {
    constants.bind(models);
  }
  arm::MotorNoise noise;
  LocalModelSet models;
  std::unique_ptr<LearnerWorkspace> ws;
};

TaskOutcome run_task_seeded(const EvaluationContext& context, const KinematicsLearner& learner,
                            const ReachingTask& task, std::uint64_t seed, std::size_t i,
                            TaskRunner& runner) {
  std::seed_seq seq{seed, std::uint64_t{3}, static_cast<std::uint64_t>(i)};
  Rng rng(seq);
  // No cached normal draw carries over from the runner's previous task.
  runner.noise = arm::MotorNoise(context.plant.model, context.noise);
  return run_task(context, learner, *runner.ws, task, rng, runner.noise, runner.models);
}

// outcome[i] = run_task_seeded(task i) for every task, on the threads of the calling arena.
void run_tasks_parallel(const EvaluationContext& context, const KinematicsLearner& learner,
                        const TestConstants& constants, const std::vector<ReachingTask>& tasks,
                        std::uint64_t seed, int threads, std::vector<TaskOutcome>& outcome) {
#ifndef __SANITIZE_THREAD__
  (void)threads;
  tbb::enumerable_thread_specific<std::unique_ptr<TaskRunner>> runners;
  // Isolated: a thread waiting for the test's last tasks runs none of the arena's other work (a
  // study's next trial) meanwhile.
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, tasks.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        std::unique_ptr<TaskRunner>& runner = runners.local();
                        if (!runner)
                          runner = std::make_unique<TaskRunner>(context, learner, constants);
                        for (std::size_t i = range.begin(); i != range.end(); ++i) {
                          outcome[i] =
                              run_task_seeded(context, learner, tasks[i], seed, i, *runner);
                        }
                      });
  });
#else
  // Under ThreadSanitizer on std::threads (Debian's libtbb is not instrumented, engine/study.cpp):
  // the same runners, tasks handed out in order.
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  const auto work = [&] {
    try {
      TaskRunner runner(context, learner, constants);
      for (std::size_t i; (i = next.fetch_add(1)) < tasks.size();) {
        outcome[i] = run_task_seeded(context, learner, tasks[i], seed, i, runner);
      }
    } catch (...) {
      next.store(tasks.size());
      const std::lock_guard<std::mutex> lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
#endif
}

}  // namespace

TestResult run_offline_test(const EvaluationContext& context, const KinematicsLearner& learner,
                            const std::vector<ReachingTask>& tasks, std::uint64_t seed,
                            std::vector<TaskOutcome>* outcomes, int threads) {
  TestResult result;
  result.tasks = static_cast<int>(tasks.size());
  if (outcomes != nullptr) outcomes->clear();
  // The learner is frozen for the test: its constant models and the controller's analysis of them
  // are made once.
  const TestConstants constants(learner, context.plant.controller);
  const EvaluationContext frozen{constants.plant(context.plant), context.secondary, context.noise,
                                 context.options, context.arm_length};
  std::vector<TaskOutcome> outcome(tasks.size());
  if (threads > 1 && tasks.size() > 1) {
    run_tasks_parallel(frozen, learner, constants, tasks, seed, threads, outcome);
  } else {
    // One runner follows every task (the tasks' postures form paths of small steps).
    TaskRunner runner(frozen, learner, constants);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      outcome[i] = run_task_seeded(frozen, learner, tasks[i], seed, i, runner);
    }
  }
  // The sums in task order, whoever ran the tasks.
  double efficiency_sum = 0.0, steps_sum = 0.0;
  for (const TaskOutcome& o : outcome) {
    if (!o.reached) continue;
    ++result.reached;
    efficiency_sum += o.efficiency;
    steps_sum += o.steps;
  }
  if (outcomes != nullptr) *outcomes = std::move(outcome);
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

void with_test_threads(int threads, const std::function<void()>& work) {
#ifndef __SANITIZE_THREAD__
  if (threads > 1) {
    tbb::task_arena arena(threads);
    arena.execute(work);
    return;
  }
#else
  (void)threads;  // run_tasks_parallel() starts its own std::threads under ThreadSanitizer
#endif
  work();
}

}  // namespace xcsfarm::engine
