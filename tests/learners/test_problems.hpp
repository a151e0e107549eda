#pragma once
// Test problems for the learner: the crossed-ridge function of the XCSF literature and a learner
// trained on it; and helpers that read a population export as the matrices of old.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/random.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners::testing {

using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One sample learnt at x, matched afresh (learners/xcsf.hpp), with a workspace kept per thread:
// for tests that do not follow a path.
template <typename X, typename P, typename Y>
bool learn(Xcsf& learner, const X& x, const P& phi, const Y& y, Rng& rng) {
  thread_local XcsfWorkspace workspace;
  return learner.learn(workspace, x, phi, y, rng);
}

// A population export (ReceptiveFields) as matrices: one row per field, an entry per column.
struct Population {
  Rows centres, stretches, angles, shapes, jacobians, offsets;
  std::vector<std::int64_t> numerosity, experience;
  std::vector<double> fitness, error, set_size;
};

inline Rows column_rows(const ReceptiveFields& p, const char* name) {
  const FieldColumn* c = p.column(name);
  const auto width = static_cast<Eigen::Index>(c->entries_per_field());
  Rows out(p.count, width);
  for (Eigen::Index i = 0; i < out.size(); ++i)
    out.data()[i] = c->reals[static_cast<std::size_t>(i)];
  return out;
}

inline Population population(const Xcsf& learner) {
  const ReceptiveFields p = learner.export_population();
  Population out;
  out.centres = column_rows(p, "centres");
  out.stretches = column_rows(p, "stretches");
  out.angles = column_rows(p, "angles");
  out.shapes = column_rows(p, "shapes");
  out.jacobians = column_rows(p, "jacobians");
  out.offsets = column_rows(p, "offsets");
  out.numerosity = p.column("numerosity")->integers;
  out.experience = p.column("experience")->integers;
  out.fitness = p.column("fitness")->reals;
  out.error = p.column("error")->reals;
  out.set_size = p.column("set_size")->reals;
  return out;
}

// f(x, y) = max(exp(-10 (2x-1)^2), exp(-50 (2y-1)^2), 1.25 exp(-5 ((2x-1)^2 + (2y-1)^2))).
inline double crossed_ridge(double x, double y) {
  const double a = 2.0 * x - 1.0, b = 2.0 * y - 1.0;
  return std::max(
      {std::exp(-10.0 * a * a), std::exp(-50.0 * b * b), 1.25 * std::exp(-5.0 * (a * a + b * b))});
}

inline double uniform01(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// A vector of n entries uniform in [lo, hi).
inline Eigen::VectorXd random_vector(int n, Rng& rng, double lo = 0.0, double hi = 1.0) {
  Eigen::VectorXd v(n);
  for (int j = 0; j < n; ++j) v[j] = lo + (hi - lo) * uniform01(rng);
  return v;
}

inline XcsfDims crossed_ridge_dims() {
  return {2, 2, 1, PredictionInput::kCentredCondition};
}

// The crossed-ridge benchmark's settings (eps0 0.01, theta_GA 50) as `xcsf-arm fit` runs them
// without p columns (classic XCSF: offset on, learning from every sample), with the Java default
// mutation rate for n = 2 (pM / (2n + n(n-1)/2) = 1/5: one allele of five per offspring).
inline XcsfOptions crossed_ridge_options(int max_population) {
  XcsfOptions o;
  o.max_population = max_population;
  o.eps0 = 0.01;
  o.theta_ga = 50;
  o.mu = 0.2;
  o.offset = true;
  o.learn_only_from_failures = false;
  return o;
}

// Trains `learner` for `iterations` uniform random samples.
inline void train_crossed_ridge(Xcsf& learner, long iterations, Rng& rng) {
  Eigen::VectorXd x(2), y(1), none(0);
  for (long t = 0; t < iterations; ++t) {
    x << uniform01(rng), uniform01(rng);
    y[0] = crossed_ridge(x[0], x[1]);
    learn(learner, x, none, y, rng);
  }
}

// Mean absolute error on `points` fresh uniform test points.
inline double crossed_ridge_test_mae(const Xcsf& learner, int points, Rng& rng) {
  Eigen::VectorXd x(2), out(1), none(0);
  double sum = 0.0;
  for (int k = 0; k < points; ++k) {
    x << uniform01(rng), uniform01(rng);
    learner.predict(x, none, out);
    sum += std::abs(out[0] - crossed_ridge(x[0], x[1]));
  }
  return sum / points;
}

}  // namespace xcsfarm::learners::testing
