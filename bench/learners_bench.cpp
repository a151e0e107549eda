// Google Benchmark: the XCSF learner's per-iteration costs in 7-D (issue 3): matching per
// receptive field (the controller's view over a full population) at N = 2000 and 8000, and one
// learning iteration plus one test prediction at N = 2000 and 6400.

#include <benchmark/benchmark.h>

#include <cmath>

#include "learners/xcsf.hpp"

namespace xcsfarm::learners {
namespace {

double uniform(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// A smooth 7-D velocity-kinematics-like sample: y = J(x) phi with J varying in x.
void sample(Rng& rng, Eigen::VectorXd& x, Eigen::VectorXd& phi, Eigen::VectorXd& y) {
  for (int j = 0; j < 7; ++j) x[j] = uniform(rng);
  for (int j = 0; j < 7; ++j) phi[j] = 2.0 * uniform(rng) - 1.0;
  for (int o = 0; o < 3; ++o) {
    y[o] = 0.0;
    for (int j = 0; j < 7; ++j) y[o] += std::sin(2.0 * x[j] + o + j) * phi[j];
  }
}

// A learner whose population is full (N micro-classifiers), trained on sample().
Xcsf full_learner(int max_population, Rng& rng) {
  XcsfOptions o;
  o.max_population = max_population;
  o.eps0 = 1e-4;
  o.theta_ga = 5;
  Xcsf learner({7, 7, 3}, o);
  Eigen::VectorXd x(7), phi(7), y(3);
  while (learner.micro_size() < max_population || learner.iterations() < 2L * max_population) {
    sample(rng, x, phi, y);
    learner.learn(x, phi, y, rng);
  }
  return learner;
}

void BM_Matching7D(benchmark::State& state) {
  Rng rng(1);
  const Xcsf learner = full_learner(static_cast<int>(state.range(0)), rng);
  LocalModelSet models(3, 7);
  models.reserve(learner.macro_size() + 4);
  Eigen::VectorXd x(7), phi(7), y(3);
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
  // Seconds per receptive field (an inverted rate, so printed with its SI prefix: "13.4ns").
  state.counters["time_per_field"] =
      benchmark::Counter(static_cast<double>(learner.macro_size()) * state.iterations(),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Matching7D)->Arg(2000)->Arg(8000)->Unit(benchmark::kMicrosecond);

void BM_LearnIteration7D(benchmark::State& state) {
  Rng rng(2);
  Xcsf learner = full_learner(static_cast<int>(state.range(0)), rng);
  Eigen::VectorXd x(7), phi(7), y(3), out(3);
  for (auto _ : state) {
    sample(rng, x, phi, y);
    learner.learn(x, phi, y, rng);
    sample(rng, x, phi, y);
    learner.predict(x, phi, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["macro"] = learner.macro_size();
  state.counters["learning_share"] = learner.statistics().recent_learning_share;
}
BENCHMARK(BM_LearnIteration7D)->Arg(2000)->Arg(6400)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace xcsfarm::learners

BENCHMARK_MAIN();
