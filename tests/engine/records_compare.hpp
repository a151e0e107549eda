#pragma once
// Bit-for-bit comparison of two trials' records, for determinism and checkpoint tests.

#include <gtest/gtest.h>

#include "engine/trial.hpp"

namespace xcsfarm::engine {

inline void expect_identical(const TrialRecords& a, const TrialRecords& b) {
  ASSERT_EQ(a.tests.size(), b.tests.size());
  for (std::size_t i = 0; i < a.tests.size(); ++i) {
    EXPECT_EQ(a.tests[i].iteration, b.tests[i].iteration);
    EXPECT_EQ(a.tests[i].result.reached, b.tests[i].result.reached);
    EXPECT_EQ(a.tests[i].result.path_efficiency, b.tests[i].result.path_efficiency);
  }
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].iteration, b.curve[i].iteration);
    EXPECT_EQ(a.curve[i].macro, b.curve[i].macro);
    EXPECT_EQ(a.curve[i].mean_error, b.curve[i].mean_error);
    EXPECT_EQ(a.curve[i].learning_share, b.curve[i].learning_share);
  }
  EXPECT_TRUE(a.population == b.population);
}

}  // namespace xcsfarm::engine
