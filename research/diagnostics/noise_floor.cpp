// The noise floor of the samples (research/NOTEBOOK.md, finding 1). Usage: noise_floor
// TRIAL_CONFIG.json LEARNER_UNITS_PER_METRE. Runs 50,000 steps of goal babbling with the oracle
// (the true Jacobian) under the configuration's noise, and prints the per-step error of the exact
// tangent model J(q) q_dot (mean absolute over the outputs, learner units) and the share below
// eps0: a perfect local linear model can do no better.
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "arm/controller.hpp"
#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "common.hpp"
#include "engine/control_step.hpp"
#include "engine/learner.hpp"
#include "engine/trial_config.hpp"
using namespace xcsfarm;

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: noise_floor CONFIG LEARNER_UNITS_PER_METRE\n";
    return 2;
  }
  engine::TrialConfig config = engine::trial_config_from_json(diagnostics::read_json(argv[1]));
  const double unit = std::stod(argv[2]);  // learner length units per metre
  const double eps0 = config.xcsf.eps0;
  const arm::ArmModel model(config.arm);
  engine::TrialConfig oracle_config = config;
  oracle_config.learner = engine::LearnerKind::kOracle;
  const std::unique_ptr<engine::KinematicsLearner> oracle =
      engine::make_learner(model, oracle_config);
  const std::unique_ptr<engine::LearnerWorkspace> ws = oracle->make_workspace();
  const arm::Controller controller(model, config.controller);
  const engine::Plant plant{model, config.task_space, controller};
  const arm::SecondaryTask centre = arm::SecondaryTask::centre(model, config.null_space_gain);
  arm::MotorNoise noise(model, config.noise);
  Rng rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = model.dof();
  arm::JointVector q = model.centre();
  LocalModelSet models(3, n);
  arm::MotorStep step;
  Eigen::Vector3d goal, goalc;
  int steps = 0;
  auto draw = [&] {
    arm::JointVector x(n);
    for (int i = 0; i < n; ++i) x[i] = u(rng);
    goalc = arm::end_effector(model, model.denormalise(x));
    goal = arm::to_task(model, config.task_space, goalc);
    steps = 0;
  };
  draw();
  const bool cartesian = config.task_space == arm::TaskSpace::kCartesian;
  const Eigen::Vector3d s(unit, cartesian ? unit : 1.0, cartesian ? unit : 1.0);
  std::vector<double> err, mag;
  for (int t = 0; t < 50000; ++t) {
    Eigen::Vector3d xi, cart;
    arm::Jacobian J;
    arm::task_kinematics(model, config.task_space, q, xi, &J, &cart);
    if ((cart - goalc).norm() < 0.05 * model.length() || steps >= 200) draw();
    ++steps;
    engine::control_step(plant, *oracle, *ws, centre, q, xi, goal, &noise, &rng, models, step);
    Eigen::Vector3d xi2;
    arm::task_kinematics(model, config.task_space, step.posture, xi2, nullptr);
    const Eigen::Vector3d obs = arm::task_difference(config.task_space, xi2, xi);
    err.push_back((obs - J * step.executed).cwiseProduct(s).cwiseAbs().mean());
    mag.push_back(obs.cwiseProduct(s).cwiseAbs().mean());
    q = step.posture;
  }
  int below = 0;
  for (const double e : err) below += e < eps0 ? 1 : 0;
  std::cout << "tangent-model error per step (learner units): mean " << diagnostics::mean(err)
            << " median " << diagnostics::quantile(err, 0.5) << " p90 "
            << diagnostics::quantile(err, 0.9) << "; share below eps0=" << eps0 << ": "
            << static_cast<double>(below) / static_cast<double>(err.size())
            << "; mean |xi_dot| per output " << diagnostics::mean(mag) << "\n";
}
