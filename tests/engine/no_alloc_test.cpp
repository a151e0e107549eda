// Proves that a trial's learning iterations (goal babbling through the learner's step API, the
// controller, the arm, learn(), the learning curve) allocate nothing on the heap once the XCSF
// population is full, for both task spaces and through condensation: both Eigen's own guard
// (EIGEN_RUNTIME_NO_MALLOC) and a count of every global operator new.

#include <gtest/gtest.h>

#include "engine/trial.hpp"
#include "tests/support/counting_new.hpp"

namespace xcsfarm::engine {
namespace {

TEST(NoAllocation, TrialLearningIterations) {
  for (const auto space : {arm::TaskSpace::kCartesian, arm::TaskSpace::kEgocentric}) {
    TrialConfig config;
    config.task_space = space;
    config.xcsf.max_population = 300;
    config.iterations = 20'000;
    config.test.interval = 20'000;
    config.record_interval = 1;  // the curve grows past a power of two in the window
    Trial trial(config);
    trial.learn(14'000);
    ASSERT_EQ(trial.learner().statistics().micro, 300);
    const long before = xcsfarm::testing::heap_allocations();
    Eigen::internal::set_is_malloc_allowed(false);
    trial.learn(5'999);  // crosses the condensation start at 18,000
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(xcsfarm::testing::heap_allocations() - before, 0) << arm::task_space_name(space);
    EXPECT_EQ(trial.learner().report()["condensing"], true);
  }
}

}  // namespace
}  // namespace xcsfarm::engine
