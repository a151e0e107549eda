// The stored final fields by shape: are elongated fields ("needles") as accurate as their error
// estimates say, how experienced and how numerous are they? Usage:
//
//   population_fields SOURCE [NEEDLE_RATIO [BABBLE_STEPS]]
//
// SOURCE is a trial file or a study's results.h5 (every experiment, every present trial pooled per
// experiment). A field's semi-axes are 1 / sqrt of its shape matrix's eigenvalues (normalised
// condition space); its elongation is the largest over the smallest semi-axis; a needle has an
// elongation of at least NEEDLE_RATIO (default 5). Per field with experience >= 50:
//   est    the stored error estimate (learner units per step, as the learner computes it: summed
//          or averaged over the outputs by the configuration's xcsf.error_over_outputs);
//   true   the same measure of its linear model against the arm's exact Jacobian, averaged over
//          29 points uniform inside the field (clipped to the joint ranges) with a random
//          prediction input phi in [-1, 1]^n scaled to a largest entry of 1 (a command at the
//          velocity limit); the centre alone as `centre`.
//   babbled the same measure on goal-babbling samples instead of uniform points: with BABBLE_STEPS
//          > 0, the experiment's configuration babbles that many steps with the oracle (the goal
//          scheme of learning, driven by the exact model), and each field's error is averaged
//          over the samples (posture, executed motion, observed hand motion) it matches; fields
//          matching fewer than 10 are left out of this median.
// Prints per experiment and class (needles, the others): fields, numerosity share, and the medians
// of est, true, true / est, experience, numerosity, fitness per micro-classifier, and the
// geometric-mean semi-axis; and the correlations of log elongation with log est and log true.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "arm/task_space.hpp"
#include "common.hpp"
#include "engine/learner.hpp"
#include "engine/retest.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"

using namespace xcsfarm;
using diagnostics::median;

namespace {

struct FieldRow {
  double elongation, est, truth, centre, experience, numerosity, fitness, geo_axis;
  double babbled = -1.0;  // mean error on the babbling samples it matches; -1: fewer than 10
  int babbled_samples = 0;
  int long_joint;  // the joint with the largest component of the longest semi-axis
};

void print_class(const char* name, const std::vector<FieldRow>& rows, double numerosity_total,
                 int n) {
  std::vector<double> est, truth, ratio, exp, num, fit, geo, babbled, babbled_samples;
  std::vector<int> along(n, 0);
  double numerosity = 0.0;
  for (const FieldRow& r : rows) {
    ++along[r.long_joint];
    est.push_back(r.est);
    truth.push_back(r.truth);
    ratio.push_back(r.truth / r.est);
    exp.push_back(r.experience);
    num.push_back(r.numerosity);
    fit.push_back(r.fitness / r.numerosity);
    geo.push_back(r.geo_axis);
    if (r.babbled >= 0) {
      babbled.push_back(r.babbled);
      babbled_samples.push_back(r.babbled_samples);
    }
    numerosity += r.numerosity;
  }
  std::cout << "  " << name << ": " << rows.size() << " fields, numerosity share "
            << (numerosity_total > 0 ? numerosity / numerosity_total : 0.0) << "; median est "
            << median(est) << " true " << median(truth) << " true/est " << median(ratio)
            << " experience " << median(exp) << " numerosity " << median(num) << " fitness/micro "
            << median(fit) << " geo-mean semi-axis " << median(geo);
  if (!babbled.empty()) {
    std::cout << "; on babbling samples (" << babbled.size() << " fields, median "
              << median(babbled_samples) << " samples): error " << median(babbled);
  }
  std::cout << "; longest axis mostly along";
  for (int j = 0; j < n; ++j) std::cout << " q" << j + 1 << " " << along[j];
  std::cout << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: population_fields SOURCE [NEEDLE_RATIO [BABBLE_STEPS]]\n";
    return 2;
  }
  const engine::RetestSource source = engine::read_retest_source(argv[1]);
  const double needle = argc > 2 ? std::stod(argv[2]) : 5.0;
  const std::int64_t babble_steps = argc > 3 ? std::stoll(argv[3]) : 0;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> g(0, 1);
  for (const engine::RetestSource::StoredExperiment& e : source.experiments) {
    const engine::TrialConfig config =
        engine::trial_config_from_json(engine::with_stored_defaults(e.config));
    const arm::ArmModel model(config.arm);
    const int n = model.dof();
    const Eigen::Vector3d scale = engine::learner_output_scale(config);
    const double outputs =
        config.xcsf.error_over_outputs == learners::OutputError::kSum ? 1.0 : 3.0;
    // Goal-babbling samples of this configuration, driven by the exact model: normalised posture,
    // prediction input (executed motion over the velocity limit) and observed hand motion in
    // learner units.
    std::vector<Eigen::VectorXd> sample_x, sample_phi;
    std::vector<Eigen::Vector3d> sample_y;
    if (babble_steps > 0) {
      engine::TrialConfig oracle = config;
      oracle.learner = engine::LearnerKind::kOracle;
      oracle.iterations = babble_steps;
      oracle.test.interval = babble_steps;
      oracle.record_interval = babble_steps;
      engine::Trial babble(oracle);
      arm::JointVector q0 = babble.posture();
      Eigen::Vector3d xi0, xi1;
      arm::task_kinematics(model, config.task_space, q0, xi0, nullptr);
      for (std::int64_t k = 0; k < babble_steps; ++k) {
        babble.learn(1);
        const arm::JointVector q1 = babble.posture();
        arm::task_kinematics(model, config.task_space, q1, xi1, nullptr);
        sample_x.push_back(model.normalise(q0));
        sample_phi.push_back((q1 - q0).cwiseQuotient(model.max_velocity()));
        sample_y.push_back(arm::task_difference(config.task_space, xi1, xi0).cwiseProduct(scale));
        q0 = q1;
        xi0 = xi1;
      }
    }
    std::vector<FieldRow> needles, others;
    std::vector<double> log_elong, log_est, log_true;
    double numerosity_total = 0.0;
    for (const auto& stored : e.trials) {
      if (!stored || stored->population.count == 0) continue;
      const diagnostics::Fields pop(stored->population);
      for (std::int64_t f = 0; f < pop.count(); ++f) {
        numerosity_total += pop.integer("numerosity", f);
        if (pop.integer("experience", f) < 50) continue;
        using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
        const Eigen::Map<const RowMajor> D(pop.row("shapes", f), n, n);
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es{Eigen::MatrixXd(D)};
        const Eigen::VectorXd axes = es.eigenvalues().cwiseMax(1e-12).cwiseSqrt().cwiseInverse();
        const Eigen::MatrixXd T = es.eigenvectors() * axes.asDiagonal();
        const Eigen::Map<const RowMajor> W(pop.row("jacobians", f), 3, n);
        const Eigen::VectorXd c = Eigen::Map<const Eigen::VectorXd>(pop.row("centres", f), n);
        double sum = 0.0, at_centre = 0.0;
        for (int s = 0; s < 30; ++s) {
          Eigen::VectorXd v(n);
          for (int i = 0; i < n; ++i) v[i] = g(rng);
          v = v / v.norm() * std::pow(u01(rng), 1.0 / n);
          const Eigen::VectorXd x =
              s == 0 ? c : Eigen::VectorXd((c + T * v).cwiseMax(0.0).cwiseMin(1.0));
          Eigen::Vector3d xi;
          arm::Jacobian J;
          arm::task_kinematics(model, config.task_space, model.denormalise(x), xi, &J);
          const Eigen::MatrixXd Jl = scale.asDiagonal() * J * model.max_velocity().asDiagonal();
          Eigen::VectorXd phi(n);
          for (int i = 0; i < n; ++i) phi[i] = 2 * u01(rng) - 1;
          phi /= phi.cwiseAbs().maxCoeff();
          const double err = ((W - Jl) * phi).cwiseAbs().sum() / outputs;
          (s == 0 ? at_centre : sum) += err;
        }
        FieldRow r;
        r.elongation = axes.maxCoeff() / axes.minCoeff();
        r.est = pop.real("error", f);
        r.truth = sum / 29.0;
        r.centre = at_centre;
        r.experience = pop.integer("experience", f);
        r.numerosity = pop.integer("numerosity", f);
        r.fitness = pop.real("fitness", f);
        r.geo_axis = std::exp(axes.array().log().mean());
        Eigen::Index longest = 0;
        axes.maxCoeff(&longest);
        Eigen::Index joint = 0;
        es.eigenvectors().col(longest).cwiseAbs().maxCoeff(&joint);
        r.long_joint = static_cast<int>(joint);
        if (!sample_x.empty()) {
          double sum_babbled = 0.0;
          int matched = 0;
          for (std::size_t k = 0; k < sample_x.size(); ++k) {
            const Eigen::VectorXd d = sample_x[k] - c;
            if (d.dot(D * d) > 1.0) continue;
            sum_babbled += (W * sample_phi[k] - sample_y[k]).cwiseAbs().sum() / outputs;
            ++matched;
          }
          r.babbled_samples = matched;
          if (matched >= 10) r.babbled = sum_babbled / matched;
        }
        (r.elongation >= needle ? needles : others).push_back(r);
        log_elong.push_back(std::log(r.elongation));
        log_est.push_back(std::log(r.est));
        log_true.push_back(std::log(r.truth));
      }
    }
    std::cout << e.name << " (needle: elongation >= " << needle
              << "; fields with experience >= 50)\n";
    print_class("needles", needles, numerosity_total, n);
    print_class("others", others, numerosity_total, n);
    std::cout << "  corr(log elongation, log est) " << diagnostics::correlation(log_elong, log_est)
              << ", corr(log elongation, log true) "
              << diagnostics::correlation(log_elong, log_true) << "\n";
  }
  return 0;
}
