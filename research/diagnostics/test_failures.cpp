// What the offline test's failed tasks look like (research/NOTEBOOK.md, finding 4).
// Usage: test_failures TRIAL_CONFIG.json ITERATIONS [SEED [TEST_GAIN ...]]
// Learns ITERATIONS by goal babbling (Trial::learn; condensation at the configuration's fraction),
// then runs the trial's own test tasks (the same stream as the engine's test) with the learner and
// prints, over the failed tasks: the final and the smallest distance to the goal (m), the step of
// the smallest distance, the distance moved in the last 100 steps, how many joints end within 1 %
// of a limit, and the same counts for the reached tasks. Also the oracle on the same tasks. Each
// TEST_GAIN reruns the test on the same learnt model with that null-space gain s (default: the
// configuration's).
#include <algorithm>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "common.hpp"
#include "engine/control_step.hpp"
#include "engine/evaluation.hpp"
#include "engine/learner.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
using namespace xcsfarm;
using diagnostics::quantile;

struct Outcome {
  bool reached;
  double final_d, min_d, last100, start_d;
  int min_step, steps, at_limit, models_at_end;
};

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: test_failures CONFIG ITERATIONS [SEED [TEST_GAIN ...]]\n";
    return 2;
  }
  nlohmann::json j = diagnostics::read_json(argv[1]);
  const std::int64_t iters = std::stoll(argv[2]);
  const std::uint64_t seed = argc > 3 ? std::stoull(argv[3]) : 1;
  j["iterations"] = iters;
  j["seed"] = seed;
  if (!j.contains("test") || !j["test"].contains("interval")) j["test"]["interval"] = iters;
  engine::TrialConfig config = engine::trial_config_from_json(j);
  engine::Trial trial(config);
  const arm::ArmModel& model = trial.model();
  trial.learn(iters);
  std::seed_seq seq{seed, std::uint64_t{2}, std::uint64_t{0}, std::uint64_t{0}};
  Rng task_rng(seq);
  const std::vector<engine::ReachingTask> tasks =
      engine::make_test_tasks(model, config.test, task_rng);
  const arm::Controller controller(model, config.controller);
  const engine::Plant plant{model, config.task_space, controller};
  std::vector<double> gains;
  for (int a = 4; a < argc; ++a) gains.push_back(std::stod(argv[a]));
  if (gains.empty()) gains.push_back(config.null_space_gain);
  arm::SecondaryTask centre = arm::SecondaryTask::centre(model, config.null_space_gain);
  engine::TrialConfig oracle_config = config;
  oracle_config.learner = engine::LearnerKind::kOracle;
  const std::unique_ptr<engine::KinematicsLearner> oracle =
      engine::make_learner(model, oracle_config);
  const double tolerance = config.test.success_distance * model.length();
  auto run = [&](const engine::KinematicsLearner& learner, const engine::ReachingTask& task,
                 std::size_t index) {
    std::seed_seq s{config.seed, std::uint64_t{3}, static_cast<std::uint64_t>(index)};
    Rng rng(s);
    arm::MotorNoise noise(model, config.noise);
    LocalModelSet models(3, model.dof());
    const std::unique_ptr<engine::LearnerWorkspace> ws = learner.make_workspace();
    const Eigen::Vector3d goal = arm::to_task(model, config.task_space, task.goal_cartesian);
    arm::JointVector q = task.start;
    Eigen::Vector3d xi, cart;
    arm::task_kinematics(model, config.task_space, q, xi, nullptr, &cart);
    Outcome o{false, 0, 1e9, 0, (cart - task.goal_cartesian).norm(), 0, 0, 0, 0};
    std::vector<Eigen::Vector3d> path;
    arm::MotorStep step;
    for (int t = 0; t <= config.test.max_steps; ++t) {
      const double d = (cart - task.goal_cartesian).norm();
      path.push_back(cart);
      if (d < o.min_d) {
        o.min_d = d;
        o.min_step = t;
      }
      o.final_d = d;
      o.steps = t;
      if (d < tolerance) {
        o.reached = true;
        break;
      }
      if (t == config.test.max_steps) break;
      engine::control_step(plant, learner, *ws, centre, q, xi, goal,
                           config.test.noise ? &noise : nullptr, &rng, models, step);
      o.models_at_end = models.size();
      q = step.posture;
      arm::task_kinematics(model, config.task_space, q, xi, nullptr, &cart);
    }
    if (path.size() > 100) o.last100 = (path.back() - path[path.size() - 101]).norm();
    const arm::JointVector x = model.normalise(q);
    for (int i = 0; i < model.dof(); ++i) o.at_limit += (x[i] < 0.01 || x[i] > 0.99) ? 1 : 0;
    return o;
  };
  for (const double gain : gains) {
    centre = arm::SecondaryTask::centre(model, gain);
    std::cout << "== test with null-space gain s = " << gain << "\n";
    for (int which = 0; which < 2; ++which) {
      const engine::KinematicsLearner& learner = which == 0 ? trial.learner() : *oracle;
      std::vector<double> fd, md, ms, l100, lim, sd, sd_ok, steps_ok, mods;
      int reached = 0;
      for (std::size_t i = 0; i < tasks.size(); ++i) {
        const Outcome o = run(learner, tasks[i], i);
        if (o.reached) {
          ++reached;
          sd_ok.push_back(o.start_d);
          steps_ok.push_back(o.steps);
          continue;
        }
        fd.push_back(o.final_d);
        md.push_back(o.min_d);
        ms.push_back(o.min_step);
        l100.push_back(o.last100);
        lim.push_back(o.at_limit);
        sd.push_back(o.start_d);
        mods.push_back(o.models_at_end);
      }
      auto q3 = [](const char* name, const std::vector<double>& v) {
        std::cout << "  " << name << ": q10 " << quantile(v, 0.1) << " q50 " << quantile(v, 0.5)
                  << " q90 " << quantile(v, 0.9) << "\n";
      };
      std::cout << (which == 0 ? "learner" : "oracle") << ": reached " << reached << " of "
                << tasks.size() << "\n";
      q3("reached: start distance (m)", sd_ok);
      q3("reached: steps", steps_ok);
      q3("failed: start distance (m)", sd);
      q3("failed: final distance (m)", fd);
      q3("failed: smallest distance (m)", md);
      q3("failed: step of the smallest distance", ms);
      q3("failed: distance moved in the last 100 steps (m)", l100);
      q3("failed: joints within 1 % of a limit at the end", lim);
      q3("failed: local models at the last step", mods);
    }
  }
}
