// Google Benchmark: the XCSF learner's costs on synthetic velocity-kinematics data (issues 3 and
// 6): matching per receptive field (the controller's view over a full population) for n = 2, 3, 7
// condition dimensions at N = 500, 2,000 and 8,000; one RLS update of a 7-D local Jacobian; one
// learning iteration plus one test prediction at N = 2,000 and 6,400. bench/engine_bench.cpp
// measures the same on populations learnt by goal babbling on the arm.

#include <benchmark/benchmark.h>

#include <cmath>

#include "learners/rls.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners {
namespace {

double uniform(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// A smooth n-D velocity-kinematics-like sample: y = J(x) phi with J varying in x (x, phi: n).
void sample(Rng& rng, Eigen::VectorXd& x, Eigen::VectorXd& phi, Eigen::VectorXd& y) {
  const auto n = x.size();
  for (int j = 0; j < n; ++j) x[j] = uniform(rng);
  for (int j = 0; j < n; ++j) phi[j] = 2.0 * uniform(rng) - 1.0;
  for (int o = 0; o < 3; ++o) {
    y[o] = 0.0;
    for (int j = 0; j < n; ++j) y[o] += std::sin(2.0 * x[j] + o + j) * phi[j];
  }
}

// A learner whose population is full (N micro-classifiers), trained on sample() in n dimensions.
Xcsf full_learner(int max_population, Rng& rng, int n = 7) {
  XcsfOptions o;
  o.max_population = max_population;
  o.eps0 = 1e-4;
  o.theta_ga = 5;
  Xcsf learner({n, n, 3}, o);
  XcsfWorkspace ws(learner);
  Eigen::VectorXd x(n), phi(n), y(3);
  while (learner.micro_size() < max_population || learner.iterations() < 2L * max_population) {
    sample(rng, x, phi, y);
    learner.learn(ws, x, phi, y, rng);
  }
  return learner;
}

// The controller's view at random points: arguments n (condition dimensions) and N.
void BM_Matching(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Rng rng(1);
  const Xcsf learner = full_learner(static_cast<int>(state.range(1)), rng, n);
  LocalModelSet models(3, n);
  models.reserve(learner.macro_size() + 4);
  Eigen::VectorXd x(n), phi(n), y(3);
  long matched = 0;
  for (auto _ : state) {
    sample(rng, x, phi, y);
    models.clear();
    learner.local_models(x, models);
    matched += models.size();
    benchmark::DoNotOptimize(models.size());
  }
  state.counters["macro"] = learner.macro_size();
  state.counters["matched"] = static_cast<double>(matched) / state.iterations();
  state.counters["time_per_field"] =
      benchmark::Counter(static_cast<double>(learner.macro_size()) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Matching)
    ->ArgNames({"n", "N"})
    ->ArgsProduct({{2, 3, 7}, {500, 2000, 8000}})
    ->Unit(benchmark::kMicrosecond);

// One RLS step of a 7-D local Jacobian (q = 7 inputs, m = 3 outputs), the fixed-size path.
void BM_RlsUpdate7x3(benchmark::State& state) {
  Rng rng(3);
  double weights[21] = {}, gain[49] = {}, v_phi[7], phi[7], error[3];
  for (int c = 0; c < 7; ++c) gain[c * 7 + c] = 1000.0;
  for (auto _ : state) {
    for (double& p : phi) p = 2.0 * uniform(rng) - 1.0;
    double predicted[3];
    linear_predict<7, 3>(7, 3, weights, phi, predicted);
    for (int o = 0; o < 3; ++o) error[o] = phi[o] - 0.5 * phi[6 - o] - predicted[o];
    rls_update<7, 3>(7, 3, phi, error, 1.0, weights, gain, v_phi);
    benchmark::DoNotOptimize(weights);
  }
}
BENCHMARK(BM_RlsUpdate7x3);

void BM_LearnIteration7D(benchmark::State& state) {
  Rng rng(2);
  Xcsf learner = full_learner(static_cast<int>(state.range(0)), rng);
  XcsfWorkspace ws(learner);
  Eigen::VectorXd x(7), phi(7), y(3), out(3);
  long learnt = 0;
  for (auto _ : state) {
    sample(rng, x, phi, y);
    learnt += learner.learn(ws, x, phi, y, rng) ? 1 : 0;
    sample(rng, x, phi, y);
    learner.predict(x, phi, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["macro"] = learner.macro_size();
  state.counters["learning_share"] = static_cast<double>(learnt) / state.iterations();
}
BENCHMARK(BM_LearnIteration7D)->Arg(2000)->Arg(6400)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace xcsfarm::learners

BENCHMARK_MAIN();
