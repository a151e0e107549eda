// Google Benchmark: the costs of a real trial, on populations learnt by goal babbling on
// the paper's 7-DoF arm rather than on synthetic data: one control step of the offline test
// (the learner's local models at a posture, then the controller's per-model inversion and
// weighted average), one learning iteration of goal babbling, one offline test of 1,000 tasks, and
// a whole trial of 20,000 iterations.
//
// The trained trials are built once per process (cached by their parameters) and take a few
// seconds each. Arguments: task space (0 Cartesian, 1 egocentric), N, learning iterations before
// measuring, and the arm's active joints (7: paper7, 3: paper3dof, 2: paper2dof; 10 and 14: the
// generated chains of arm::chain_spec, which take the controller's and the matching's generic
// paths). The scaling rows (docs/PERFORMANCE.md) vary N at 7 joints and the joints at N = 2,000.

#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <random>
#include <tuple>

#include "arm/arm_json.hpp"
#include "arm/controller.hpp"
#include "engine/evaluation.hpp"
#include "engine/trial.hpp"

namespace xcsfarm::engine {
namespace {

TrialConfig bench_config(int space, int population, std::int64_t iterations, int joints = 7) {
  TrialConfig config;
  config.arm = joints == 7   ? arm::builtin_arm("paper7")
               : joints == 3 ? arm::builtin_arm("paper3dof")
               : joints == 2 ? arm::builtin_arm("paper2dof")
                             : arm::chain_spec(joints);
  config.task_space = space == 0 ? arm::TaskSpace::kCartesian : arm::TaskSpace::kEgocentric;
  config.xcsf.max_population = population;
  config.iterations = iterations;
  config.test.interval = iterations;
  config.seed = 1;
  return config;
}

// A trial that has learnt for `trained` iterations (without testing), built once per arguments.
Trial& trained_trial(int space, int population, std::int64_t trained, int joints) {
  static std::map<std::tuple<int, int, std::int64_t, int>, std::unique_ptr<Trial>> cache;
  auto& slot = cache[{space, population, trained, joints}];
  if (!slot) {
    // Room for the learning iterations the benchmarks add afterwards.
    slot = std::make_unique<Trial>(bench_config(space, population, 100 * trained, joints));
    slot->learn(trained);
  }
  return *slot;
}

void add_population_counters(benchmark::State& state, const Trial& trial) {
  const LearnerStatistics s = trial.learner().statistics();
  state.counters["macro"] = s.macro;
  state.counters["micro"] = static_cast<double>(s.micro);
}

// The benchmark's trial (its arguments) and a set of test tasks (seed 7) to take postures from.
Trial& state_trial(const benchmark::State& state) {
  return trained_trial(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                       state.range(2), static_cast<int>(state.range(3)));
}
std::vector<ReachingTask> bench_tasks(const Trial& trial) {
  Rng rng(7);
  return make_test_tasks(trial.model(), trial.config().test, rng);
}

// One control step of the offline test at the test's start postures: local models, then the
// command that moves the end effector towards the task's goal. The postures jump from task to
// task, so the learner's look finds little to reuse (the test's movements: BM_OfflineTest).
void BM_ControlStep(benchmark::State& state) {
  const Trial& trial = state_trial(state);
  const arm::ArmModel& model = trial.model();
  const std::vector<ReachingTask> tasks = bench_tasks(trial);
  const arm::Controller controller(model);
  const arm::SecondaryTask centre = arm::SecondaryTask::centre(model);
  LocalModelSet models(3, model.dof());
  const std::unique_ptr<LearnerWorkspace> ws = trial.learner().make_workspace();
  std::size_t t = 0;
  double matched = 0;
  for (auto _ : state) {
    const ReachingTask& task = tasks[t++ % tasks.size()];
    trial.learner().look_at(task.start, *ws);
    trial.learner().models(*ws, models);
    const Eigen::Vector3d xi_dot = 0.01 * task.goal_cartesian;
    const arm::JointVector q_dot = controller.command(models, xi_dot, task.start, centre);
    benchmark::DoNotOptimize(q_dot.data());
    matched += models.size();
  }
  add_population_counters(state, trial);
  state.counters["models"] = matched / static_cast<double>(state.iterations());
}

// The local models alone (matching and copying out the experienced fields).
void BM_LocalModels(benchmark::State& state) {
  const Trial& trial = state_trial(state);
  const std::vector<ReachingTask> tasks = bench_tasks(trial);
  LocalModelSet models(3, trial.model().dof());
  const std::unique_ptr<LearnerWorkspace> ws = trial.learner().make_workspace();
  std::size_t t = 0;
  for (auto _ : state) {
    trial.learner().look_at(tasks[t++ % tasks.size()].start, *ws);
    trial.learner().models(*ws, models);
    benchmark::DoNotOptimize(models.size());
  }
  add_population_counters(state, trial);
}

// One learning iteration of goal babbling (control step, execution, learn()), continuing the
// cached trial.
void BM_LearningIteration(benchmark::State& state) {
  Trial& trial = state_trial(state);
  for (auto _ : state) trial.learn(1);
  add_population_counters(state, trial);
}

// One offline test of the paper's 1,000 tasks on the cached trial's learner. `step_us`: the time
// of one control step along the tasks' movements (local models, controller, arm), over every step
// the test takes, unreached tasks' full budgets included.
void BM_OfflineTest(benchmark::State& state) {
  const Trial& trial = state_trial(state);
  double reach = 0, steps = 0, total_steps = 0;
  for (auto _ : state) {
    const TestPoint point = trial.test();
    const TestResult& r = point.result;
    reach = r.reach_share;
    steps = r.mean_steps;
    total_steps += r.reached * r.mean_steps +
                   (r.tasks - r.reached) * static_cast<double>(trial.config().test.max_steps);
  }
  add_population_counters(state, trial);
  state.counters["reach"] = reach;
  state.counters["mean_steps"] = steps;
  state.counters["step_us"] = benchmark::Counter(
      total_steps * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// A whole trial of 20,000 iterations from scratch, with its two offline tests.
void BM_Trial20k(benchmark::State& state) {
  for (auto _ : state) {
    TrialConfig config =
        bench_config(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), 20'000);
    config.test.interval = 10'000;
    Trial trial(config);
    const TrialRecords records = trial.run();
    benchmark::DoNotOptimize(records.tests.size());
  }
}

// Both spaces at the paper's N = 2,000 and 7 joints after 50,000 iterations.
void trained_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"space", "N", "trained", "joints"});
  for (const int space : {0, 1}) b->Args({space, 2000, 50'000, 7});
}

// The offline test's rows: both spaces on the paper's arm, the 3-DoF Cartesian arm, and the 10-
// and 14-joint chains (Cartesian), at N = 2,000 after 50,000 iterations.
void test_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"space", "N", "trained", "joints"});
  for (const int space : {0, 1}) b->Args({space, 2000, 50'000, 7});
  for (const int joints : {3, 10, 14}) b->Args({0, 2000, 50'000, joints});
}

// Scaling (Cartesian): N = 500, 1,000, 4,000, 8,000 at 7 joints, each after 25 N iterations
// (about where its population fills, as N = 2,000 after 50,000), and 2 and 3 joints at N = 2,000
// (N = 2,000 at 7 joints is a trained_args row).
void scaling_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"space", "N", "trained", "joints"});
  for (const int n : {500, 1000, 4000, 8000}) b->Args({0, n, 25 * n, 7});
  for (const int joints : {2, 3}) b->Args({0, 2000, 50'000, joints});
}

BENCHMARK(BM_ControlStep)->Apply(trained_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LocalModels)->Apply(trained_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LearningIteration)->Apply(trained_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OfflineTest)->Apply(test_args)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ControlStep)->Apply(scaling_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LearningIteration)->Apply(scaling_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Trial20k)->Args({0, 2000})->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace xcsfarm::engine

BENCHMARK_MAIN();
