#include "arm/motor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/arm/test_util.hpp"

namespace xcsfarm::arm {
namespace {

using testing::joints;
using testing::random_posture;

class Motor : public ::testing::Test {
 protected:
  ArmModel model{paper7_spec()};
};

TEST_F(Motor, CommandWithinLimitsIsUnchanged) {
  const JointVector c = joints({0.005, -0.01, 0, 0.001, 0, 0, -0.002});
  EXPECT_EQ(limit_velocity(model, c), c);
}

TEST_F(Motor, ScalingKeepsDirection) {
  const JointVector c = joints({0.5, -0.2, 0.1, 0, 0.05, 0, -1.0});
  const JointVector s = limit_velocity(model, c);
  EXPECT_NEAR(s.cwiseAbs().maxCoeff(), 0.01, 1e-15);
  EXPECT_NEAR((s.normalized() - c.normalized()).norm(), 0.0, 1e-12);
}

TEST_F(Motor, PerJointLimitsScaleTheWholeCommand) {
  ArmSpec spec = paper7_spec();
  spec.joints[1].max_velocity = 0.002;
  const ArmModel slow(spec);
  const JointVector s = limit_velocity(slow, joints({0.01, 0.01, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(s[0], 0.002, 1e-15);
  EXPECT_NEAR(s[1], 0.002, 1e-15);
}

TEST_F(Motor, NonFiniteCommandsGiveFiniteSteps) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const JointVector& c :
       {joints({nan, 0, 0, 0, 0, 0, 0}), joints({inf, 0.5, 0, 0, 0, 0, 0}),
        joints({-inf, inf, nan, 0, 0, 0, 0}), joints({nan, nan, nan, nan, nan, nan, nan}),
        joints({1e308, -1e308, 1e300, 0, 0, 0, 0})}) {
    MotorStep step;
    Rng rng(1);
    MotorNoise noise(model, {});
    execute(model, model.centre(), c, &noise, &rng, step);
    EXPECT_TRUE(step.commanded.allFinite());
    EXPECT_TRUE(step.posture.allFinite());
    EXPECT_TRUE(step.executed.allFinite());
    EXPECT_LE(step.commanded.cwiseAbs().maxCoeff(), 0.01 + 1e-15);
  }
  const JointVector s = limit_velocity(model, joints({inf, 0.5, 0, 0, 0, 0, -inf}));
  EXPECT_EQ(s, joints({0.01, 0, 0, 0, 0, 0, -0.01}));
}

TEST_F(Motor, NonFinitePostureIsReplacedByTheCentre) {
  MotorStep step;
  JointVector q = model.centre();
  q[2] = std::numeric_limits<double>::quiet_NaN();
  execute(model, q, JointVector::Zero(7), nullptr, nullptr, step);
  EXPECT_TRUE(step.posture.allFinite());
  EXPECT_DOUBLE_EQ(step.posture[2], model.centre()[2]);
}

TEST_F(Motor, PostureIsClampedToTheLimits) {
  MotorStep step;
  JointVector q = model.upper();
  execute(model, q, JointVector::Constant(7, 0.01), nullptr, nullptr, step);
  EXPECT_EQ(step.posture, model.upper());
  EXPECT_EQ(step.executed, JointVector::Zero(7));
  execute(model, model.lower(), JointVector::Constant(7, -0.01), nullptr, nullptr, step);
  EXPECT_EQ(step.posture, model.lower());
}

TEST_F(Motor, NoiseSigmaBases) {
  const JointVector command = noise_sigma(model, {0.05, NoiseBasis::kCommandRange});
  EXPECT_NEAR((command - JointVector::Constant(7, 0.001)).norm(), 0.0, 1e-15);
  const JointVector range = noise_sigma(model, {0.05, NoiseBasis::kJointRange});
  EXPECT_NEAR(range[0], 0.05 * 3.9, 1e-15);
  EXPECT_NEAR(range[6], 0.05 * 1.2, 1e-15);
}

// The sample standard deviation of 100,000 draws is within 2 % of the configured sigma, per joint,
// for both bases, and the mean is near zero.
TEST_F(Motor, NoiseStandardDeviationMatches) {
  for (const NoiseBasis basis : {NoiseBasis::kCommandRange, NoiseBasis::kJointRange}) {
    MotorNoise noise(model, {0.05, basis});
    Rng rng(2024);
    constexpr int kDraws = 100'000;
    JointVector sum = JointVector::Zero(7), sum_sq = JointVector::Zero(7), draw;
    for (int k = 0; k < kDraws; ++k) {
      noise.sample(rng, draw);
      sum += draw;
      sum_sq += draw.cwiseProduct(draw);
    }
    for (int i = 0; i < 7; ++i) {
      const double mean = sum[i] / kDraws;
      const double sd = std::sqrt((sum_sq[i] - kDraws * mean * mean) / (kDraws - 1));
      EXPECT_NEAR(sd / noise.sigma()[i], 1.0, 0.02) << "joint " << i;
      EXPECT_NEAR(mean / noise.sigma()[i], 0.0, 0.02) << "joint " << i;
    }
  }
}

TEST_F(Motor, NoiseIsSeededByTheEnginePassedIn) {
  MotorNoise a(model, {}), b(model, {});
  Rng ra(9), rb(9), rc(10);
  JointVector da, db, dc;
  a.sample(ra, da);
  b.sample(rb, db);
  EXPECT_EQ(da, db);
  MotorNoise c(model, {});
  c.sample(rc, dc);
  EXPECT_NE(da, dc);
}

TEST_F(Motor, ZeroFractionIsNoiseFree) {
  MotorNoise noise(model, {0.0, NoiseBasis::kCommandRange});
  Rng rng(1);
  MotorStep step;
  const JointVector c = joints({0.004, 0, 0, 0, 0, 0, 0});
  execute(model, model.centre(), c, &noise, &rng, step);
  EXPECT_LT((step.executed - step.commanded).norm(), 1e-15);
}

TEST(ReducedArmMotor, InactiveJointsNeverMove) {
  const ArmModel full(paper7_spec());
  const ArmModel reduced(with_active_joints(paper7_spec(), {"q1", "q4"}));
  ASSERT_EQ(reduced.dof(), 2);
  MotorNoise noise(reduced, {0.05, NoiseBasis::kJointRange});
  Rng rng(8);
  JointVector q = random_posture(reduced, rng);
  MotorStep step;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int t = 0; t < 1000; ++t) {
    execute(reduced, q, joints({u(rng), u(rng)}), &noise, &rng, step);
    q = step.posture;
    ASSERT_EQ(q.size(), 2);
    for (int j = 0; j < reduced.joint_count(); ++j) {
      const auto& spec = reduced.spec().joints[static_cast<std::size_t>(j)];
      if (!spec.active) {
        ASSERT_DOUBLE_EQ(reduced.full_angle(j, q), 0.5 * (spec.min + spec.max));
      }
    }
  }
}

// Noise before the limit (MotorNoiseOptions::before_limit): the device's velocity bound applies to
// command plus noise, so the executed motion never exceeds it, whatever the noise.
TEST_F(Motor, NoiseBeforeTheLimitIsBoundedByTheVelocityLimit) {
  const MotorNoiseOptions options{0.05, NoiseBasis::kJointRange, true};
  MotorNoise noise(model, options);
  Rng rng(5);
  MotorStep step;
  for (int k = 0; k < 200; ++k) {
    const JointVector command = random_posture(model, rng) - model.centre();
    execute(model, model.centre(), command, &noise, &rng, step);
    EXPECT_LE(step.executed.cwiseQuotient(model.max_velocity()).cwiseAbs().maxCoeff(), 1.0 + 1e-12);
    EXPECT_EQ(step.commanded, limit_velocity(model, command));
  }
  // A zero command: the noise (sigma 0.0195 to 0.195 rad, far above 0.01) is scaled to the limit.
  execute(model, model.centre(), JointVector::Zero(7), &noise, &rng, step);
  EXPECT_NEAR(step.executed.cwiseQuotient(model.max_velocity()).cwiseAbs().maxCoeff(), 1.0, 1e-12);
}

TEST_F(Motor, NoiseBeforeTheLimitIsTheLimitOfCommandPlusTheSameDraw) {
  const MotorNoiseOptions options{0.05, NoiseBasis::kJointRange, true};
  MotorNoise noise(model, options), replay(model, options);
  Rng rng(6), replay_rng(6);
  MotorStep step;
  const JointVector command = joints({0.5, -0.2, 0.1, 0, 0.05, 0, -1.0});
  execute(model, model.centre(), command, &noise, &rng, step);
  JointVector draw;
  replay.sample(replay_rng, draw);
  EXPECT_EQ(step.noisy, limit_velocity(model, command + draw));
  // After the limit (the default), the same draw is added to the limited command.
  MotorNoise after(model, {0.05, NoiseBasis::kJointRange, false});
  Rng after_rng(6);
  execute(model, model.centre(), command, &after, &after_rng, step);
  EXPECT_EQ(step.noisy, limit_velocity(model, command) + draw);
}

}  // namespace
}  // namespace xcsfarm::arm
