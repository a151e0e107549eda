// Proves that a learning iteration in steady state (population full, GA and deletion running),
// prediction and the controller's view over a reserved set allocate nothing on the heap: both
// Eigen's own guard (EIGEN_RUNTIME_NO_MALLOC) and a count of every global operator new.

#include <gtest/gtest.h>

#include "learners/xcsf.hpp"
#include "tests/support/counting_new.hpp"

namespace xcsfarm::learners {
namespace {

double uniform(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

void sample(Rng& rng, Eigen::VectorXd& x, Eigen::VectorXd& phi, Eigen::VectorXd& y) {
  for (int j = 0; j < x.size(); ++j) x[j] = uniform(rng);
  for (int j = 0; j < phi.size(); ++j) phi[j] = 2.0 * uniform(rng) - 1.0;
  for (int o = 0; o < y.size(); ++o) {
    y[o] = 0.0;
    for (int j = 0; j < phi.size(); ++j) y[o] += std::sin(3.0 * x[j] + o) * phi[j];
  }
}

TEST(NoAllocation, LearningPredictionAndControllerView) {
  for (const bool offset : {false, true}) {
    XcsfOptions o;
    o.max_population = 300;
    o.theta_ga = 20;
    o.eps0 = 1e-4;
    o.offset = offset;
    Xcsf learner({7, 7, 3}, o, 8000);
    XcsfWorkspace ws(learner), path(learner);
    Rng rng(1);
    Eigen::VectorXd x(7), phi(7), y(3), out(3);
    LocalModelSet models(3, 7);
    models.reserve(o.max_population + 4);
    for (int t = 0; t < 4000; ++t) {
      sample(rng, x, phi, y);
      learner.learn(ws, x, phi, y, rng);
    }
    ASSERT_EQ(learner.micro_size(), 300);
    learner.match(x, path);  // the tracker takes its room on its first use
    const long before = xcsfarm::testing::heap_allocations();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int t = 0; t < 4000; ++t) {  // crosses the condensation start at 7200
      sample(rng, x, phi, y);
      learner.learn(ws, x, phi, y, rng);
      learner.predict(x, phi, out);
      models.clear();
      learner.local_models(x, models);
      // Matched once, incrementally from the previous input.
      learner.match(x, path);
      models.clear();
      learner.local_models(path, models);
      learner.predict(path, phi, out);
      learner.learn(path, phi, y, rng);
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(xcsfarm::testing::heap_allocations() - before, 0) << "offset " << offset;
    EXPECT_TRUE(learner.condensing());
  }
}

}  // namespace
}  // namespace xcsfarm::learners
