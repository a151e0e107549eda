#include "learners/rls.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "core/random.hpp"

namespace xcsfarm::learners {
namespace {

struct RlsRun {
  Eigen::MatrixXd weights, gain, phi, y;
};

// 100 noise-free samples y = J phi in 7-D (3 outputs), phi ~ U[-1, 1]^7, from W = 0, V = delta I.
RlsRun run_rls(double delta, const Eigen::MatrixXd& jacobian, int samples, Rng& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const int q = static_cast<int>(jacobian.cols()), m = static_cast<int>(jacobian.rows());
  RlsRun r{Eigen::MatrixXd::Zero(m, q), delta * Eigen::MatrixXd::Identity(q, q),
           Eigen::MatrixXd(q, samples), Eigen::MatrixXd(m, samples)};
  Eigen::VectorXd phi(q), y(m), pred(m), v_phi(q);
  for (int t = 0; t < samples; ++t) {
    for (int j = 0; j < q; ++j) phi[j] = u(rng);
    y = jacobian * phi;
    linear_predict(q, m, r.weights.data(), phi.data(), pred.data());
    const Eigen::VectorXd error = y - pred;
    rls_update(q, m, phi.data(), error.data(), 1.0, r.weights.data(), r.gain.data(), v_phi.data());
    r.phi.col(t) = phi;
    r.y.col(t) = y;
  }
  return r;
}

TEST(Rls, ConvergesToTheTrueJacobianOnNoiseFreeLinearData) {
  Rng rng(11);
  const Eigen::MatrixXd jacobian = Eigen::MatrixXd::Random(3, 7);
  // The RLS estimate is the ridge solution with penalty 1 / delta, so its relative bias is about
  // 1 / (delta lambda_min(Phi Phi^T)) ~ 1 / (delta * 20) after 100 samples: with the default
  // delta = 1000 that is ~5e-5; delta = 1e6 brings it below 1e-6.
  const RlsRun r = run_rls(1e6, jacobian, 100, rng);
  EXPECT_LT((r.weights - jacobian).norm() / jacobian.norm(), 1e-6);
}

TEST(Rls, EqualsTheRidgeRegressionSolutionWithTheDefaultGain) {
  Rng rng(12);
  const Eigen::MatrixXd jacobian = Eigen::MatrixXd::Random(3, 7);
  const double delta = 1000.0;
  const RlsRun r = run_rls(delta, jacobian, 100, rng);
  const Eigen::MatrixXd normal =
      r.phi * r.phi.transpose() + Eigen::MatrixXd::Identity(7, 7) / delta;
  const Eigen::MatrixXd ridge = normal.ldlt().solve(r.phi * r.y.transpose()).transpose();
  EXPECT_LT((r.weights - ridge).norm() / ridge.norm(), 1e-9);
  // The gain matrix is the inverse of the regularised normal matrix, and stays symmetric.
  EXPECT_LT((r.gain * normal - Eigen::MatrixXd::Identity(7, 7)).norm(), 1e-8);
  EXPECT_EQ((r.gain - r.gain.transpose()).norm(), 0.0);
  // And it is close to the truth: the bias bound of the comment above.
  EXPECT_LT((r.weights - jacobian).norm() / jacobian.norm(), 1e-3);
}

}  // namespace
}  // namespace xcsfarm::learners
