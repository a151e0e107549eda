// Issue 4 diagnostic: the noise floor of the samples. Usage: noise_floor TRIAL_CONFIG.json
// LEARNER_UNITS_PER_METRE. Runs 50,000 steps of goal babbling with the oracle (the true
// Jacobian) under the configuration's noise, and prints the per-step error of the exact tangent
// model J(q) q_dot (mean absolute over the outputs, learner units) and the share below eps0: a
// perfect local linear model can do no better.
#include <algorithm>
#include <fstream>
#include <iostream>
#include <random>

#include "arm/controller.hpp"
#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "engine/learner.hpp"
#include "engine/trial_config.hpp"
using namespace xcsfarm;
int main(int argc, char** argv) {
  nlohmann::json j = nlohmann::json::parse(std::ifstream(argv[1]));
  engine::TrialConfig config = engine::trial_config_from_json(j);
  const double unit = std::stod(argv[2]);  // learner length units per metre
  const double eps0 = config.xcsf.eps0;
  arm::ArmModel model(config.arm);
  engine::OracleLearner oracle(model, config.task_space);
  arm::Controller controller(model, config.controller);
  arm::SecondaryTask centre = arm::SecondaryTask::centre(model, config.null_space_gain);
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
  std::vector<double> err, mag;
  for (int t = 0; t < 50000; ++t) {
    Eigen::Vector3d xi, cart;
    arm::Jacobian J;
    arm::task_kinematics(model, config.task_space, q, xi, &J, &cart);
    if ((cart - goalc).norm() < 0.05 * model.length() || steps >= 200) draw();
    ++steps;
    oracle.local_models(q, models);
    arm::JointVector cmd =
        controller.command(models, arm::task_difference(config.task_space, goal, xi), q, centre);
    arm::execute(model, q, cmd, &noise, &rng, step);
    Eigen::Vector3d xi2;
    arm::task_kinematics(model, config.task_space, step.posture, xi2, nullptr);
    Eigen::Vector3d obs = arm::task_difference(config.task_space, xi2, xi);
    Eigen::Vector3d s(unit, config.task_space == arm::TaskSpace::kCartesian ? unit : 1.0,
                      config.task_space == arm::TaskSpace::kCartesian ? unit : 1.0);
    err.push_back((obs - J * step.executed).cwiseProduct(s).cwiseAbs().mean());
    mag.push_back(obs.cwiseProduct(s).cwiseAbs().mean());
    q = step.posture;
  }
  auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v[size_t(p * (v.size() - 1))];
  };
  double mean = 0;
  int below = 0;
  for (double e : err) {
    mean += e;
    below += e < eps0;
  }
  double mm = 0;
  for (double e : mag) mm += e;
  std::cout << "tangent-model error per step (learner units): mean " << mean / err.size()
            << " median " << pct(err, 0.5) << " p90 " << pct(err, 0.9)
            << "; share below eps0=" << eps0 << ": " << double(below) / err.size()
            << "; mean |xi_dot| per output " << mm / mag.size() << "\n";
}
