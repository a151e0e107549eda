#include "arm/kinematics.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "arm/task_space.hpp"
#include "tests/arm/test_util.hpp"

namespace xcsfarm::arm {
namespace {

using testing::joints;
using testing::kPi;
using testing::random_posture;

class Paper7 : public ::testing::Test {
 protected:
  ArmModel model{paper7_spec()};
};

// The check values of docs/DESIGN.md section 3.
TEST_F(Paper7, ExtendedArmPointsAlongX) {
  const Eigen::Vector3d p = end_effector(model, JointVector::Zero(7));
  EXPECT_NEAR((p - Eigen::Vector3d(1.0, 0.0, 0.0)).norm(), 0.0, 1e-12);
}

TEST_F(Paper7, ElbowAtRightAngleFoldsForward) {
  const Eigen::Vector3d p = end_effector(model, joints({0, 0, 0, kPi / 2, 0, 0, 0}));
  EXPECT_NEAR((p - Eigen::Vector3d(0.40, 0.0, -0.60)).norm(), 0.0, 1e-12);
}

TEST_F(Paper7, ShoulderFlexionSwingsToTheFront) {
  const Eigen::Vector3d p = end_effector(model, joints({kPi / 2, 0, 0, 0, 0, 0, 0}));
  EXPECT_NEAR((p - Eigen::Vector3d(0.0, 0.0, -1.0)).norm(), 0.0, 1e-12);
}

TEST_F(Paper7, AbductionRaisesTheArm) {
  const Eigen::Vector3d p = end_effector(model, joints({0, 0.5, 0, 0, 0, 0, 0}));
  EXPECT_GT(p.y(), 0.4);
}

TEST_F(Paper7, ShoulderAndElbowMoveInTheHorizontalPlane) {
  Rng rng(3);
  for (int k = 0; k < 100; ++k) {
    JointVector q = JointVector::Zero(7);
    const JointVector r = random_posture(model, rng);
    q[0] = r[0];
    q[3] = r[3];
    EXPECT_NEAR(end_effector(model, q).y(), 0.0, 1e-12);
  }
}

TEST_F(Paper7, ReachIsAtMostTheArmLength) {
  Rng rng(4);
  for (int k = 0; k < 1000; ++k) {
    EXPECT_LE(end_effector(model, random_posture(model, rng)).norm(), model.length() + 1e-12);
  }
}

// The Jacobian against central finite differences of the forward kinematics, in both task spaces,
// at 1,000 random postures: relative error (Frobenius) below 1e-6.
void expect_jacobian_matches_differences(const ArmModel& model, TaskSpace space) {
  Rng rng(11);
  constexpr double h = 1e-6;
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const JointVector q = random_posture(model, rng);
    Eigen::Vector3d xi;
    Jacobian analytic;
    task_kinematics(model, space, q, xi, &analytic);
    Jacobian numeric(3, model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      JointVector plus = q, minus = q;
      plus[i] += h;
      minus[i] -= h;
      Eigen::Vector3d xp, xm;
      task_kinematics(model, space, plus, xp, nullptr);
      task_kinematics(model, space, minus, xm, nullptr);
      numeric.col(i) = task_difference(space, xp, xm) / (2 * h);
    }
    const double error = (analytic - numeric).norm() / analytic.norm();
    worst = std::max(worst, error);
  }
  EXPECT_LT(worst, 1e-6) << task_space_name(space);
}

TEST_F(Paper7, CartesianJacobianMatchesFiniteDifferences) {
  expect_jacobian_matches_differences(model, TaskSpace::kCartesian);
}

TEST_F(Paper7, EgocentricJacobianMatchesFiniteDifferences) {
  expect_jacobian_matches_differences(model, TaskSpace::kEgocentric);
}

TEST(ReducedArm, JacobiansMatchFiniteDifferences) {
  for (const auto& names : std::vector<std::vector<std::string>>{
           {"q1", "q4"}, {"q1", "q2", "q4"}, {"q3", "q5", "q7"}}) {
    const ArmModel model(with_active_joints(paper7_spec(), names));
    expect_jacobian_matches_differences(model, TaskSpace::kCartesian);
    expect_jacobian_matches_differences(model, TaskSpace::kEgocentric);
  }
}

TEST(ReducedArm, EqualsFullArmWithInactiveJointsAtTheirCentres) {
  const ArmModel full(paper7_spec());
  const ArmModel reduced(with_active_joints(paper7_spec(), {"q1", "q2", "q4"}));
  Rng rng(5);
  for (int k = 0; k < 100; ++k) {
    const JointVector q = random_posture(reduced, rng);
    JointVector q_full = full.centre();
    q_full[0] = q[0];
    q_full[1] = q[1];
    q_full[3] = q[2];
    EXPECT_NEAR((end_effector(reduced, q) - end_effector(full, q_full)).norm(), 0.0, 1e-14);
  }
}

// Two arms place the hand at the same point at 200 random postures.
void expect_same_hand(const ArmModel& a, const ArmModel& b, std::uint64_t seed) {
  Rng rng(seed);
  for (int k = 0; k < 200; ++k) {
    const JointVector q = random_posture(a, rng);
    EXPECT_NEAR((end_effector(a, q) - end_effector(b, q)).norm(), 0.0, 1e-14);
  }
}

// A tool along the last segment is that segment made longer; a tool across it is a further
// segment behind a fixed joint turned by pi/2 about z: two constructions of the same hand.
TEST(Tool, AlongTheLastSegmentLengthensIt) {
  ArmSpec tool = paper7_spec();
  tool.tool = Eigen::Vector3d(0.10, 0.0, 0.0);
  ArmSpec longer = paper7_spec();
  longer.joints.back().length += 0.10;
  const ArmModel with_tool(tool), with_longer(longer);
  EXPECT_NEAR(
      (end_effector(with_tool, JointVector::Zero(7)) - Eigen::Vector3d(1.10, 0.0, 0.0)).norm(), 0.0,
      1e-12);
  expect_same_hand(with_tool, with_longer, 3);
  EXPECT_EQ(with_tool.length(), ArmModel(paper7_spec()).length());  // the tool is not counted
}

TEST(Tool, AcrossTheLastSegmentIsAFixedBend) {
  ArmSpec tool = paper7_spec();
  tool.tool = Eigen::Vector3d(0.0, 0.05, 0.0);
  ArmSpec bent = paper7_spec();
  JointSpec bend;
  bend.name = "bend";
  bend.axis = Axis::kZ;
  bend.min = kPi / 2 - 0.1;
  bend.max = kPi / 2 + 0.1;  // inactive: fixed at the centre, pi / 2
  bend.length = 0.05;
  bend.active = false;
  bent.joints.push_back(bend);
  const ArmModel with_tool(tool), with_bend(bent);
  EXPECT_NEAR(
      (end_effector(with_tool, JointVector::Zero(7)) - Eigen::Vector3d(1.0, 0.05, 0.0)).norm(), 0.0,
      1e-12);
  expect_same_hand(with_tool, with_bend, 4);
}

TEST(Tool, JacobiansMatchFiniteDifferences) {
  ArmSpec spec = paper7_spec();
  spec.tool = Eigen::Vector3d(0.10, -0.03, 0.07);
  const ArmModel model(spec);
  expect_jacobian_matches_differences(model, TaskSpace::kCartesian);
  expect_jacobian_matches_differences(model, TaskSpace::kEgocentric);
}

TEST(Tool, ANonFiniteToolIsRefused) {
  ArmSpec spec = paper7_spec();
  spec.tool = Eigen::Vector3d(0.1, std::numeric_limits<double>::quiet_NaN(), 0.0);
  const std::vector<InputProblem> problems = validate(spec);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].where, "/tool");
}

}  // namespace
}  // namespace xcsfarm::arm
