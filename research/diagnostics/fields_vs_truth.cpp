// Each field's error estimate next to its true generalisation error (research/NOTEBOOK.md,
// finding 3). Usage: fields_vs_truth TRIAL_CONFIG.json ITERATIONS [LEARNER_UNITS_PER_METRE (100
// for cm)]. Learns ITERATIONS by goal babbling (Trial::learn, no tests), then prints (1) the
// tangent model's error at random postures at the velocity limit, (2) per field with experience
// >= 50: the estimated error, the true mean |(W - J_true(q)) phi| over 29 random points inside the
// field (phi random, max-normalised), and correlations with volume and experience, (3) the
// relative Frobenius error of the activity-weighted Jacobian the controller sees at 1,000 random
// postures of the inner 80 %.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "arm/kinematics.hpp"
#include "arm/task_space.hpp"
#include "common.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
using namespace xcsfarm;
using diagnostics::median;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: fields_vs_truth CONFIG ITERATIONS [LEARNER_UNITS_PER_METRE]\n";
    return 2;
  }
  nlohmann::json j = diagnostics::read_json(argv[1]);
  std::int64_t iters = std::stoll(argv[2]);
  j["iterations"] = iters;
  j["test"]["interval"] = iters;
  j["test"]["tasks"] = 200;
  engine::TrialConfig config = engine::trial_config_from_json(j);
  engine::Trial trial(config);
  const arm::ArmModel& model = trial.model();
  const int n = model.dof();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g(0, 1);
  const double unit = argc > 3 ? std::stod(argv[3]) : 100.0;
  const auto vmax = model.max_velocity();
  // (c) linearisation floor at random postures, command at the velocity limit plus noise.
  {
    std::vector<double> errs;
    for (int k = 0; k < 20000; ++k) {
      arm::JointVector x(n), dq(n);
      for (int i = 0; i < n; ++i) x[i] = u01(rng);
      arm::JointVector q = model.denormalise(x);
      for (int i = 0; i < n; ++i) dq[i] = u01(rng) * 2 - 1;
      dq = dq / dq.cwiseAbs().maxCoeff();
      dq = dq.cwiseProduct(vmax);
      for (int i = 0; i < n; ++i) dq[i] += 0.001 * g(rng);
      Eigen::Vector3d xi, xi2;
      arm::Jacobian J;
      arm::task_kinematics(model, config.task_space, q, xi, &J);
      arm::task_kinematics(model, config.task_space, q + dq, xi2, nullptr);
      Eigen::Vector3d d = arm::task_difference(config.task_space, xi2, xi) - J * dq;
      errs.push_back(d.cwiseAbs().mean() * unit);
    }
    double mean = 0;
    int below = 0;
    for (double e : errs) {
      mean += e;
      below += e < 0.001;
    }
    std::cout << "floor: tangent-model error per step at v_max (learner units): mean "
              << mean / errs.size() << " median " << median(errs) << " share<0.001 "
              << double(below) / errs.size() << "\n";
  }
  trial.learn(iters);
  engine::TrialRecords records;
  trial.finish(records);  // the learning curve and the final population
  if (records.population.count == 0) return 0;
  const diagnostics::Fields pop(records.population);
  std::cout << "macro " << pop.count() << " stats learning share "
            << diagnostics::learning_share(records.curve) << "\n";
  // (b) per field true generalisation error
  std::vector<double> est, truth, logvol, expv, truthc;
  for (std::int64_t f = 0; f < pop.count(); ++f) {
    if (pop.integer("experience", f) < 50) continue;
    Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> D(
        pop.row("shapes", f), n, n);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(D)};
    Eigen::MatrixXd T = es.eigenvectors() *
                        es.eigenvalues().cwiseMax(1e-12).cwiseSqrt().cwiseInverse().asDiagonal();
    Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> W(
        pop.row("jacobians", f), 3, n);
    const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(pop.row("centres", f), n);
    double sum = 0, sumc = 0;
    int cnt = 0;
    for (int s = 0; s < 30; ++s) {
      Eigen::VectorXd v(n);
      for (int i = 0; i < n; ++i) v[i] = g(rng);
      v = v / v.norm() * std::pow(u01(rng), 1.0 / n);
      Eigen::VectorXd x = (c + T * v).cwiseMax(0.0).cwiseMin(1.0);
      if (s == 0) x = c;
      arm::JointVector q = model.denormalise(x);
      Eigen::Vector3d xi;
      arm::Jacobian J;
      arm::task_kinematics(model, config.task_space, q, xi, &J);
      Eigen::MatrixXd Jl = unit * J * vmax.asDiagonal();  // cm per phi unit (Cartesian)
      if (config.task_space == arm::TaskSpace::kEgocentric) {
        Jl = J * vmax.asDiagonal();
        Jl.row(0) *= unit;
      }
      Eigen::VectorXd phi(n);
      for (int i = 0; i < n; ++i) phi[i] = u01(rng) * 2 - 1;
      phi /= phi.cwiseAbs().maxCoeff();
      double e = ((W - Jl) * phi).cwiseAbs().mean();
      if (s == 0)
        sumc = e;
      else {
        sum += e;
        ++cnt;
      }
    }
    est.push_back(std::log(pop.real("error", f)));
    truth.push_back(std::log(sum / cnt));
    truthc.push_back(std::log(sumc));
    double lv = 0;
    for (int i = 0; i < n; ++i)
      lv += std::log(pop.real("stretches", f, static_cast<std::size_t>(i)));
    logvol.push_back(lv);
    expv.push_back(std::log(pop.integer("experience", f)));
  }
  auto ex = [](std::vector<double> v) {
    for (double& a : v) a = std::exp(a);
    return median(v);
  };
  std::cout << "fields exp>=50: " << est.size() << " median est err " << ex(est)
            << " median true err inside " << ex(truth) << " at centre " << ex(truthc) << "\n";
  std::cout << "corr(log est, log true) " << diagnostics::correlation(est, truth)
            << "  corr(log vol, log true) " << diagnostics::correlation(logvol, truth)
            << "  corr(log vol, log est) " << diagnostics::correlation(logvol, est)
            << "  corr(log exp, log est) " << diagnostics::correlation(expv, est)
            << "  corr(log exp, log true) " << diagnostics::correlation(expv, truth) << "\n";
  // (a) controller view at random postures
  LocalModelSet models(3, n);
  const std::unique_ptr<engine::LearnerWorkspace> view = trial.learner().make_workspace();
  std::vector<double> rel;
  int empty = 0;
  for (int k = 0; k < 1000; ++k) {
    arm::JointVector x(n);
    for (int i = 0; i < n; ++i) x[i] = 0.1 + 0.8 * u01(rng);
    arm::JointVector q = model.denormalise(x);
    trial.learner().look_at(q, *view);
    trial.learner().models(*view, models);
    if (models.empty()) {
      ++empty;
      continue;
    }
    Eigen::Vector3d xi;
    arm::Jacobian J;
    arm::task_kinematics(model, config.task_space, q, xi, &J);
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(3, n);
    double a = 0;
    for (int i = 0; i < models.size(); ++i) {
      M += models.activity(i) * models.jacobian(i);
      a += models.activity(i);
    }
    M /= a;
    rel.push_back((M - J).norm() / J.norm());
  }
  std::cout << "controller view: empty " << empty / 1000.0
            << " rel Jacobian error (activity-mean) median " << median(rel) << "\n";
}
