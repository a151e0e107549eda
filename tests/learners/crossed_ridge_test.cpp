// The crossed-ridge function, scaled down to stay fast in the suite; the full run
// (N = 6400, 100,000 iterations) is a benchmark (`xcsf-arm fit`, see research/learners.md).

#include <gtest/gtest.h>

#include <cstdio>

#include "tests/learners/test_problems.hpp"

namespace xcsfarm::learners {
namespace {

using namespace testing;

// Bounds from measurements (this build, classic settings of test_problems.hpp, seeds 1-5 of both
// tests): the short run reached test MAE 0.0072-0.0122 with 541-573 macro-classifiers;
// condensation (closest-classifier matching) took 1626-1723 macro-classifiers to 389-450 while
// the MAE changed by +0.0011 to +0.0037 (0.00886 -> 0.01080 for the seed used here; the short run:
// 0.0122, 541).
constexpr double MAE_BOUND = 0.02;
constexpr double MACRO_BOUND = 800;
constexpr double CONDENSED_MACRO_SHARE = 0.4;
constexpr double CONDENSED_MAE_MARGIN = 0.006;

TEST(CrossedRidge, ShortRunLearnsTheFunction) {
  const long iterations = 30000;
  Xcsf learner(crossed_ridge_dims(), crossed_ridge_options(2000), iterations);
  Rng rng(1);
  train_crossed_ridge(learner, iterations, rng);
  const double mae = crossed_ridge_test_mae(learner, 5000, rng);
  RecordProperty("test_mae", std::to_string(mae));
  RecordProperty("macro", learner.macro_size());
  std::printf("short run: mae %.5f macro %d\n", mae, learner.macro_size());
  EXPECT_LT(mae, MAE_BOUND);
  EXPECT_LT(learner.macro_size(), MACRO_BOUND);
}

TEST(CrossedRidge, CondensationLowersTheMacroCountWithoutRaisingTheError) {
  Xcsf learner(crossed_ridge_dims(), crossed_ridge_options(2000));
  Rng rng(2);
  train_crossed_ridge(learner, 25000, rng);
  Xcsf condensed = learner;
  Rng rng_condensed = rng;
  train_crossed_ridge(learner, 5000, rng);
  condensed.start_condensation();
  train_crossed_ridge(condensed, 5000, rng_condensed);
  Rng test_a(3), test_b(3);
  const double mae = crossed_ridge_test_mae(learner, 5000, test_a);
  const double mae_condensed = crossed_ridge_test_mae(condensed, 5000, test_b);
  std::printf("condensation: mae %.5f -> %.5f, macro %d -> %d\n", mae, mae_condensed,
              learner.macro_size(), condensed.macro_size());
  EXPECT_LT(condensed.macro_size(), CONDENSED_MACRO_SHARE * learner.macro_size())
      << condensed.macro_size() << " vs " << learner.macro_size();
  EXPECT_LT(mae_condensed, mae + CONDENSED_MAE_MARGIN) << mae_condensed << " vs " << mae;
}

}  // namespace
}  // namespace xcsfarm::learners
