#include "engine/trial.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "learners/xcsf.hpp"
#include "tests/engine/records_compare.hpp"

namespace xcsfarm::engine {
namespace {

TrialConfig small_config(std::uint64_t seed) {
  TrialConfig c;
  c.iterations = 10'000;
  c.test.interval = 5'000;
  c.test.tasks = 100;
  c.xcsf.max_population = 300;
  c.seed = seed;
  return c;
}

std::string learner_image(const Trial& trial) {
  return trial.learner().save();
}

TEST(Trial, OfflineTestChangesNothingAndRepeats) {
  Trial trial(small_config(1));
  trial.learn(3'000);
  ASSERT_GT(trial.learner().statistics().macro, 0);
  const std::string before = learner_image(trial);
  const TestPoint a = trial.test();
  EXPECT_EQ(learner_image(trial), before);
  const TestPoint b = trial.test();
  EXPECT_EQ(a.result.reached, b.result.reached);
  EXPECT_EQ(a.result.path_efficiency, b.result.path_efficiency);
  EXPECT_EQ(a.result.mean_steps, b.result.mean_steps);
}

TEST(Trial, SameSeedSameRecordsDifferentSeedsDiffer) {
  const TrialRecords a = Trial(small_config(5)).run();
  const TrialRecords b = Trial(small_config(5)).run();
  expect_identical(a, b);
  const TrialRecords c = Trial(small_config(6)).run();
  bool differs = c.curve.size() != a.curve.size();
  for (std::size_t i = 0; !differs && i < a.curve.size(); ++i) {
    differs = a.curve[i].mean_error != c.curve[i].mean_error;
  }
  EXPECT_TRUE(differs);
  EXPECT_FALSE(a.population == c.population);
}

// A short trial learns. Measured (N = 300, 100 tasks, no condensation, seeds 1-8): the reach share
// after 2,000 iterations is 0.10-0.58, after 10,000 it is 0.35-0.81; the gain is at least 0.16 per
// seed and 0.38 on average over seeds 1-4. Required: a gain on every seed and 0.15 on average.
TEST(Trial, ShortTrialLearnsToReach) {
  double gain = 0.0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    TrialConfig c = small_config(seed);
    c.xcsf.condensation_start = 1.0;
    Trial trial(c);
    trial.learn(2'000);
    const double early = trial.test().result.reach_share;
    trial.learn(8'000);
    const double late = trial.test().result.reach_share;
    EXPECT_GT(late, early) << "seed " << seed;
    gain += (late - early) / 4;
  }
  EXPECT_GE(gain, 0.15);
}

// In metres, eps0 = 0.001 is larger than the whole motion noise causes at the start, so learning
// from failures never begins: the reason the learner works in cm (engine/trial_config.hpp).
TEST(Trial, LearningNeverStartsWithLengthsInMetres) {
  TrialConfig c = small_config(1);
  c.learner_length_unit = LengthUnit::kMetre;
  Trial trial(c);
  trial.learn(5'000);
  EXPECT_LE(trial.learner().statistics().macro, 10);
  EXPECT_LT(trial.test().result.reach_share, 0.1);
}

TEST(Trial, RecordsTheLearningCurveAndTestPoints) {
  TrialConfig c = small_config(2);
  c.record_interval = 500;
  const TrialRecords r = Trial(c).run();
  ASSERT_EQ(r.tests.size(), 2u);
  EXPECT_EQ(r.tests[0].iteration, 5'000);
  EXPECT_EQ(r.tests[1].iteration, 10'000);
  ASSERT_EQ(r.curve.size(), 20u);
  EXPECT_EQ(r.curve.back().iteration, 10'000);
  for (const auto& p : r.curve) {
    EXPECT_LE(p.micro, 300);
    EXPECT_GE(p.learning_share, 0.0);
    EXPECT_LE(p.learning_share, 1.0);
    EXPECT_GE(p.mean_error, 0.0);
  }
  const FieldColumn* extents = r.population.column("extents");
  ASSERT_NE(extents, nullptr);
  EXPECT_EQ(extents->shape, std::vector<std::size_t>{7});
  EXPECT_EQ(extents->reals.size(), 7 * static_cast<std::size_t>(r.population.count));
}

TEST(Trial, OracleTrialReachesEverything) {
  TrialConfig c = small_config(3);
  c.learner = LearnerKind::kOracle;
  const TrialRecords r = Trial(c).run();
  EXPECT_GE(r.tests.back().result.reach_share, 0.99);
  EXPECT_EQ(r.population.count, 0);
  EXPECT_TRUE(r.population.columns.empty());
}

// Goals drawn from the inner 40 % of every range keep goal babbling off the joint limits, where
// goals from the whole range pin a joint at a limit in about half of the steps.
TEST(Trial, GoalMarginKeepsBabblingOffTheLimits) {
  const auto pinned_share = [](double margin) {
    TrialConfig c = small_config(4);
    c.learner = LearnerKind::kOracle;
    c.babbling.goal_margin = margin;
    Trial trial(c);
    int pinned = 0;
    constexpr int kSteps = 20'000;
    for (int k = 0; k < kSteps; ++k) {
      trial.learn(1);
      const arm::JointVector x = trial.model().normalise(trial.posture());
      if ((x.array() < 0.05).any() || (x.array() > 0.95).any()) ++pinned;
    }
    return static_cast<double>(pinned) / kSteps;
  };
  const double whole_range = pinned_share(0.0);
  const double inner = pinned_share(0.3);
  EXPECT_GT(whole_range, 0.3);
  EXPECT_LT(inner, 0.05);
}

TEST(Trial, MovementIsRecorded) {
  TrialConfig c = small_config(4);
  c.learner = LearnerKind::kOracle;
  c.movement.enabled = true;
  const TrialRecords r = Trial(c).run();
  ASSERT_EQ(r.movement.q.rows(), 1000);
  EXPECT_EQ(r.movement.q.cols(), 7);
  EXPECT_EQ(r.movement.q.row(0), Eigen::RowVectorXd::Zero(7));
  EXPECT_GE(r.movement.reached_at, 0);
  EXPECT_LT(r.movement.reached_at, 300);
  EXPECT_LT(r.movement.distance.back(), 0.05);
  EXPECT_LT(r.movement.q(999, 5), -1.2);  // q6 moved toward -1.4 after the switch
}

// The extents (1 x n) of one field of shape D = A^T A.
Rows extents_of(const Eigen::MatrixXd& a) {
  ReceptiveFields p;
  p.count = 1;
  const auto n = static_cast<std::size_t>(a.cols());
  FieldColumn& shapes = p.add_reals("shapes", {n, n});
  const Rows d = a.transpose() * a;
  std::copy(d.data(), d.data() + d.size(), shapes.reals.begin());
  add_receptive_field_extents(p);
  const FieldColumn* extents = p.column("extents");
  return Eigen::Map<const Rows>(extents->reals.data(), 1, static_cast<Eigen::Index>(n));
}

TEST(Extents, AxisAlignedEllipsoidIsTwiceItsStretches) {
  const Eigen::Vector3d stretches(0.1, 0.3, 0.8);
  const Rows e = extents_of(stretches.cwiseInverse().asDiagonal());
  EXPECT_NEAR(e(0, 0), 0.2, 1e-12);
  EXPECT_NEAR(e(0, 1), 0.6, 1e-12);
  EXPECT_DOUBLE_EQ(e(0, 2), 1.0);  // 1.6 capped at 1
}

TEST(Extents, RotatedEllipsoidMatchesItsSampledBoundingBox) {
  const double angle = 0.7;
  Eigen::Matrix2d r;
  r << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  const Eigen::Vector2d s(0.3, 0.05);
  // x - c = R S u with |u| = 1 on the surface; A = S^-1 R^T.
  const Eigen::Matrix2d a = s.cwiseInverse().asDiagonal() * r.transpose();
  const Rows e = extents_of(a);
  Eigen::Vector2d box = Eigen::Vector2d::Zero();
  for (int k = 0; k < 100'000; ++k) {
    const double t = 2 * std::numbers::pi * k / 100'000.0;
    box = box.cwiseMax((r * s.asDiagonal() * Eigen::Vector2d(std::cos(t), std::sin(t))).cwiseAbs());
  }
  EXPECT_NEAR(e(0, 0), 2 * box[0], 1e-6);
  EXPECT_NEAR(e(0, 1), 2 * box[1], 1e-6);
}

}  // namespace
}  // namespace xcsfarm::engine
