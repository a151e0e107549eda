// Issue 4 diagnostic: does XCSF evolve the paper's fields when the data are ideal?
// Usage: iid_learning TRIAL_CONFIG.json ITERATIONS MODE [SEED]
//   MODE iid:     every sample is independent: q uniform over the joint ranges, q_dot uniform in
//                 [-v_max, v_max] per joint, xi_dot the exact task-space change of that step.
//   MODE babble:  the trial's own goal babbling (Trial::learn), for comparison.
// Condensation starts at the configuration's fraction of ITERATIONS. Prints the macro count,
// learning share, the system prediction error on 20,000 fresh i.i.d. samples (learner units,
// mean over outputs) and on 20,000 fresh samples at the velocity limit along random directions,
// and the median and first quartile of the receptive-field extents per joint (paper Fig. 8).
// Separates the learner from the data: if i.i.d. data give small extents on q1-q4 and a low
// error, XCSF works and trajectory sampling is what keeps the fields general.
#include <algorithm>
#include <fstream>
#include <iostream>
#include <random>

#include "arm/kinematics.hpp"
#include "arm/task_space.hpp"
#include "engine/learner.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
#include "learners/xcsf.hpp"
using namespace xcsfarm;

static double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(p * (v.size() - 1))];
}

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: iid_learning CONFIG ITERATIONS iid|babble [SEED]\n";
    return 2;
  }
  nlohmann::json j = nlohmann::json::parse(std::ifstream(argv[1]));
  const std::int64_t iters = std::stoll(argv[2]);
  const std::string mode = argv[3];
  const std::uint64_t seed = argc > 4 ? std::stoull(argv[4]) : 1;
  j["iterations"] = iters;
  j["test"]["interval"] = iters;
  j["test"]["tasks"] = 10;
  j["seed"] = seed;
  engine::TrialConfig config = engine::trial_config_from_json(j);
  engine::Trial trial(config);
  const arm::ArmModel& model = trial.model();
  const int n = model.dof();
  const auto vmax = model.max_velocity();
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

  std::unique_ptr<engine::KinematicsLearner> own;
  const engine::KinematicsLearner* learner = nullptr;
  double share = 0;
  if (mode == "iid") {
    own = engine::make_learner(model, config);
    std::int64_t learned = 0;
    arm::JointVector q, dq;
    Eigen::Vector3d dxi;
    for (std::int64_t t = 0; t < iters; ++t) {
      sample(q, dq, dxi, false);
      learned += own->learn(q, dq, dxi, learn_rng) ? 1 : 0;
    }
    share = double(learned) / double(iters);
    learner = own.get();
  } else if (mode == "babble") {
    trial.learn(iters);
    learner = &trial.learner();
    share = learner->xcsf() ? learner->xcsf()->statistics().learning_share : 0.0;
  } else {
    std::cerr << "MODE must be iid or babble\n";
    return 2;
  }
  const Eigen::Vector3d scale = engine::learner_output_scale(config);
  for (int limit = 0; limit < 2; ++limit) {
    std::vector<double> err, zero, tangent;
    arm::JointVector q, dq;
    Eigen::Vector3d dxi;
    for (int k = 0; k < 20000; ++k) {
      sample(q, dq, dxi, limit == 1);
      err.push_back((learner->predict(q, dq) - dxi).cwiseProduct(scale).cwiseAbs().mean());
      zero.push_back(dxi.cwiseProduct(scale).cwiseAbs().mean());
      Eigen::Vector3d xi;
      arm::Jacobian jac;
      arm::task_kinematics(model, config.task_space, q, xi, &jac);
      tangent.push_back((jac * dq - dxi).cwiseProduct(scale).cwiseAbs().mean());
    }
    double zmean = 0, tmean = 0;
    for (double e : zero) zmean += e;
    for (double e : tangent) tmean += e;
    std::cout << "  (zero model " << zmean / zero.size() << ", tangent model "
              << tmean / tangent.size() << ")\n";
    double mean = 0;
    for (double e : err) mean += e;
    std::cout << (limit ? "test error at v_max: mean " : "test error iid: mean ")
              << mean / err.size() << " median " << quantile(err, 0.5) << "\n";
  }
  const engine::LearnerStatistics s = learner->statistics();
  std::cout << "macro " << s.macro << " micro " << s.micro << " learning share " << share << "\n";
  const learners::Xcsf* xcsf = learner->xcsf();
  if (!xcsf) return 0;
  const engine::Rows ext = engine::receptive_field_extents(xcsf->export_population());
  const learners::XcsfStatistics xs = xcsf->statistics();
  std::cout << "covering events " << xs.covering_events << ", GA events " << xs.ga_events
            << ", offspring subsumed " << xs.offspring_subsumed << " merged " << xs.offspring_merged
            << " inserted " << xs.offspring_inserted << ", mean match set "
            << double(xs.match_set_sum) / double(std::max<std::int64_t>(1, xs.iterations)) << "\n";
  std::cout << "extent median (q1) per joint:";
  for (int jn = 0; jn < n; ++jn) {
    std::vector<double> col(ext.rows());
    for (Eigen::Index k = 0; k < ext.rows(); ++k) col[k] = ext(k, jn);
    std::cout << " " << quantile(col, 0.5) << " (" << quantile(col, 0.25) << ")";
  }
  std::cout << "\n";
  // The population's shapes and estimates: per field the smallest and geometric-mean stretch,
  // error estimate, experience, numerosity, fitness per micro-classifier.
  const learners::PopulationExport pop = xcsf->export_population();
  std::vector<double> smin, sgeo, err, expv, num, fit, lv, le;
  for (Eigen::Index k = 0; k < pop.stretches.rows(); ++k) {
    double mn = 1e300, lg = 0;
    for (int i = 0; i < n; ++i) {
      mn = std::min(mn, pop.stretches(k, i));
      lg += std::log(pop.stretches(k, i));
    }
    smin.push_back(mn);
    sgeo.push_back(std::exp(lg / n));
    err.push_back(pop.error[k]);
    expv.push_back(double(pop.experience[k]));
    num.push_back(double(pop.numerosity[k]));
    fit.push_back(pop.fitness[k] / pop.numerosity[k]);
    if (pop.experience[k] >= 50) {
      lv.push_back(lg);
      le.push_back(std::log(pop.error[k]));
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
  double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < lv.size(); ++i) {
    ma += lv[i] / lv.size();
    mb += le[i] / le.size();
  }
  for (size_t i = 0; i < lv.size(); ++i) {
    sab += (lv[i] - ma) * (le[i] - mb);
    saa += (lv[i] - ma) * (lv[i] - ma);
    sbb += (le[i] - mb) * (le[i] - mb);
  }
  std::cout << "  corr(log volume, log error estimate), experience >= 50: "
            << sab / std::sqrt(saa * sbb) << " over " << lv.size() << " fields\n";
  // The elasticity d log(error) / d log(volume): inside the space a linear model's error grows
  // about as the field's diameter, volume^(1/n), so about 1/7 here; near 0 the error no longer
  // depends on the size and nothing opposes the niche GA's pressure toward general fields (finding
  // 5).
  std::cout << "  slope of log error estimate on log volume, experience >= 50: " << sab / saa
            << "\n";
}
