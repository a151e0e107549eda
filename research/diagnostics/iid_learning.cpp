// Does XCSF evolve the paper's fields when the data are ideal? (research/NOTEBOOK.md, findings 4
// and 5.) Usage: iid_learning TRIAL_CONFIG.json ITERATIONS MODE [SEED]
//   MODE iid:     every sample is independent: q uniform over the joint ranges, q_dot uniform in
//                 [-v_max, v_max] per joint, xi_dot the exact task-space change of that step. The
//                 tool trains its own learners::Xcsf on them, with the arm's scaling
//                 (engine/learner.cpp): x = q normalised, phi = q_dot / v_max, y = u xi_dot.
//   MODE babble:  the trial's own goal babbling (Trial::learn), for comparison.
// Condensation starts at the configuration's fraction of ITERATIONS. Prints the macro count,
// learning share, the system prediction error on 20,000 fresh i.i.d. samples (learner units,
// mean over outputs) and on 20,000 fresh samples at the velocity limit along random directions,
// the evolutionary event counts, the median and first quartile of the receptive-field extents per
// joint (paper Fig. 8), and the population's stretches, estimates and error-on-volume slope.
// Separates the learner from the data: if i.i.d. data give small extents on q1-q4 and a low
// error, XCSF works and trajectory sampling is what keeps the fields general.
#include <algorithm>
#include <functional>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "arm/kinematics.hpp"
#include "arm/task_space.hpp"
#include "common.hpp"
#include "engine/learner.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
#include "learners/xcsf.hpp"
using namespace xcsfarm;
using diagnostics::quantile;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: iid_learning CONFIG ITERATIONS iid|babble [SEED]\n";
    return 2;
  }
  nlohmann::json j = diagnostics::read_json(argv[1]);
  const std::int64_t iters = std::stoll(argv[2]);
  const std::string mode = argv[3];
  const std::uint64_t seed = argc > 4 ? std::stoull(argv[4]) : 1;
  if (mode != "iid" && mode != "babble") {
    std::cerr << "MODE must be iid or babble\n";
    return 2;
  }
  j["iterations"] = iters;
  j["test"]["interval"] = iters;
  j["test"]["tasks"] = 10;
  j["seed"] = seed;
  engine::TrialConfig config = engine::trial_config_from_json(j);
  engine::Trial trial(config);
  const arm::ArmModel& model = trial.model();
  const int n = model.dof();
  const arm::JointVector vmax = model.max_velocity();
  const Eigen::Vector3d scale = engine::learner_output_scale(config);
  std::mt19937_64 rng(seed * 7919 + 11);
  std::uniform_real_distribution<double> u01(0, 1);
  Rng learn_rng(seed);

  auto sample = [&](arm::JointVector& q, arm::JointVector& dq, Eigen::Vector3d& dxi,
                    bool at_limit) {
    arm::JointVector x(n);
    for (int i = 0; i < n; ++i) x[i] = u01(rng);
    q = model.denormalise(x);
    dq.resize(n);
    for (int i = 0; i < n; ++i) dq[i] = 2 * u01(rng) - 1;
    if (at_limit) dq /= dq.cwiseAbs().maxCoeff();
    dq = dq.cwiseProduct(vmax);
    Eigen::Vector3d xi, xi2;
    arm::task_kinematics(model, config.task_space, q, xi, nullptr);
    arm::task_kinematics(model, config.task_space, q + dq, xi2, nullptr);
    dxi = arm::task_difference(config.task_space, xi2, xi);
  };

  // What the report needs of either learner: its prediction (arm units), population, event
  // counts, size and learning share.
  std::unique_ptr<learners::Xcsf> own;
  std::function<Eigen::Vector3d(const arm::JointVector&, const arm::JointVector&)> predict;
  ReceptiveFields population;
  nlohmann::json evolution;
  int macro = 0;
  std::int64_t micro = 0;
  double share = 0;
  std::unique_ptr<engine::LearnerWorkspace> view;
  if (mode == "iid") {
    learners::XcsfDims dims;
    dims.condition_dim = n;
    dims.prediction_dim = n;
    dims.output_dim = 3;
    dims.prediction_input = learners::PredictionInput::kSeparate;
    own = std::make_unique<learners::Xcsf>(dims, config.xcsf, iters);
    learners::XcsfWorkspace w(*own);
    arm::JointVector q, dq;
    Eigen::Vector3d dxi;
    for (std::int64_t t = 0; t < iters; ++t) {
      sample(q, dq, dxi, false);
      const Eigen::VectorXd x = model.normalise(q);
      const Eigen::VectorXd phi = dq.cwiseQuotient(vmax);
      const Eigen::VectorXd y = dxi.cwiseProduct(scale);
      own->learn(w, x, phi, y, learn_rng);
    }
    const learners::XcsfStatistics s = own->statistics();
    share = s.learning_share;
    macro = s.macro;
    micro = s.micro;
    evolution = learners::evolution_json(s);
    population = own->export_population();
    predict = [&](const arm::JointVector& q, const arm::JointVector& dq) {
      const Eigen::VectorXd y = own->predict(model.normalise(q), dq.cwiseQuotient(vmax));
      return Eigen::Vector3d(y.cwiseQuotient(scale));
    };
  } else {
    trial.learn(iters);
    engine::TrialRecords records;
    trial.finish(records);
    share = diagnostics::learning_share(records.curve);
    const engine::KinematicsLearner& learner = trial.learner();
    const engine::LearnerStatistics s = learner.statistics();
    macro = s.macro;
    micro = s.micro;
    evolution = learner.report().value("evolution", nlohmann::json::object());
    population = learner.receptive_fields();
    view = learner.make_workspace();
    predict = [&](const arm::JointVector& q, const arm::JointVector& dq) {
      trial.learner().look_at(q, *view);
      return trial.learner().predict(*view, dq);
    };
  }
  for (int limit = 0; limit < 2; ++limit) {
    std::vector<double> err, zero, tangent;
    arm::JointVector q, dq;
    Eigen::Vector3d dxi;
    for (int k = 0; k < 20000; ++k) {
      sample(q, dq, dxi, limit == 1);
      err.push_back((predict(q, dq) - dxi).cwiseProduct(scale).cwiseAbs().mean());
      zero.push_back(dxi.cwiseProduct(scale).cwiseAbs().mean());
      Eigen::Vector3d xi;
      arm::Jacobian jac;
      arm::task_kinematics(model, config.task_space, q, xi, &jac);
      tangent.push_back((jac * dq - dxi).cwiseProduct(scale).cwiseAbs().mean());
    }
    std::cout << "  (zero model " << diagnostics::mean(zero) << ", tangent model "
              << diagnostics::mean(tangent) << ")\n";
    std::cout << (limit ? "test error at v_max: mean " : "test error iid: mean ")
              << diagnostics::mean(err) << " median " << quantile(err, 0.5) << "\n";
  }
  std::cout << "macro " << macro << " micro " << micro << " learning share " << share << "\n";
  if (population.count == 0) return 0;
  std::cout << "covering events " << evolution.value("covering_events", 0) << ", GA events "
            << evolution.value("ga_events", 0) << ", offspring subsumed "
            << evolution.value("offspring_subsumed", 0) << " merged "
            << evolution.value("offspring_merged", 0) << " inserted "
            << evolution.value("offspring_inserted", 0) << ", mean match set "
            << evolution.value("mean_match_set", 0.0) << "\n";
  engine::add_receptive_field_extents(population);
  const diagnostics::Fields pop(population);
  std::cout << "extent median (q1) per joint:";
  for (int jn = 0; jn < n; ++jn) {
    std::vector<double> col;
    for (std::int64_t k = 0; k < pop.count(); ++k) {
      col.push_back(pop.real("extents", k, static_cast<std::size_t>(jn)));
    }
    std::cout << " " << quantile(col, 0.5) << " (" << quantile(col, 0.25) << ")";
  }
  std::cout << "\n";
  // Fig. 8's other reading: twice the stretch of dimension i before rotation, capped at 1.
  std::cout << "twice-stretch median (q1) per joint:";
  for (int jn = 0; jn < n; ++jn) {
    std::vector<double> col;
    for (std::int64_t k = 0; k < pop.count(); ++k) {
      col.push_back(std::min(1.0, 2 * pop.real("stretches", k, static_cast<std::size_t>(jn))));
    }
    std::cout << " " << quantile(col, 0.5) << " (" << quantile(col, 0.25) << ")";
  }
  std::cout << "\n";
  // The population's shapes and estimates: per field the smallest and geometric-mean stretch,
  // error estimate, experience, numerosity, fitness per micro-classifier.
  std::vector<double> smin, sgeo, err, expv, num, fit, lv, le;
  for (std::int64_t k = 0; k < pop.count(); ++k) {
    double mn = 1e300, lg = 0;
    for (int i = 0; i < n; ++i) {
      const double stretch = pop.real("stretches", k, static_cast<std::size_t>(i));
      mn = std::min(mn, stretch);
      lg += std::log(stretch);
    }
    smin.push_back(mn);
    sgeo.push_back(std::exp(lg / n));
    err.push_back(pop.real("error", k));
    expv.push_back(pop.integer("experience", k));
    num.push_back(pop.integer("numerosity", k));
    fit.push_back(pop.real("fitness", k) / pop.integer("numerosity", k));
    if (pop.integer("experience", k) >= 50) {
      lv.push_back(lg);
      le.push_back(std::log(pop.real("error", k)));
    }
  }
  auto q3 = [&](const char* name, const std::vector<double>& v) {
    std::cout << "  " << name << " q10 " << quantile(v, 0.1) << " q50 " << quantile(v, 0.5)
              << " q90 " << quantile(v, 0.9) << "\n";
  };
  q3("min stretch", smin);
  q3("geo-mean stretch", sgeo);
  q3("error estimate", err);
  q3("experience", expv);
  q3("numerosity", num);
  q3("fitness/num", fit);
  std::cout << "  corr(log volume, log error estimate), experience >= 50: "
            << diagnostics::correlation(lv, le) << " over " << lv.size() << " fields\n";
  // The elasticity d log(error) / d log(volume): inside the space a linear model's error grows
  // about as the field's diameter, volume^(1/n), so about 1/7 here; near 0 the error no longer
  // depends on the size and nothing opposes the niche GA's pressure toward general fields (finding
  // 5).
  std::cout << "  slope of log error estimate on log volume, experience >= 50: "
            << diagnostics::slope(lv, le) << "\n";
}
