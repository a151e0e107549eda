#include "arm/task_space.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "arm/kinematics.hpp"
#include "tests/arm/test_util.hpp"

namespace xcsfarm::arm {
namespace {

using testing::kPi;

// The paper's conversion of the Cartesian goal [25, 0, -70] cm (section 4.4). d and psi agree with
// the paper to three decimals; rho is +0.519 as formula (6) gives it (the paper prints -0.519).
TEST(Egocentric, PaperGoalConversion) {
  const ArmModel model(paper7_spec());
  const Eigen::Vector3d ego = to_task(model, TaskSpace::kEgocentric, {0.25, 0.0, -0.70});
  EXPECT_NEAR(ego[0], 0.812, 5e-4);
  EXPECT_NEAR(ego[2], -0.123, 5e-4);
  EXPECT_NEAR(ego[1], std::atan2(0.40, 0.70), 1e-12);
  EXPECT_NEAR(ego[1], 0.519, 5e-4);
}

TEST(Egocentric, MatchesFormulaSixAsPrinted) {
  // psi = sign(y) acos(sqrt(x^2 + z^2) / d); we compute it as atan2(y, sqrt(x^2 + z^2)).
  for (const Eigen::Vector3d& p :
       {Eigen::Vector3d(0.3, 0.2, -0.5), Eigen::Vector3d(-0.4, -0.7, 0.1),
        Eigen::Vector3d(0.1, 0.0, 0.9), Eigen::Vector3d(-0.2, 0.5, -0.1)}) {
    const Eigen::Vector3d e = egocentric_from_view(p);
    const double d = p.norm();
    const double r = std::hypot(p.x(), p.z());
    const double sign = p.y() > 0 ? 1.0 : (p.y() < 0 ? -1.0 : 0.0);
    EXPECT_NEAR(e[0], d, 1e-15);
    EXPECT_NEAR(e[1], std::atan2(p.x(), -p.z()), 1e-15);
    EXPECT_NEAR(e[2], sign * std::acos(std::min(1.0, r / d)), 1e-7);
  }
}

TEST(Egocentric, StraightAheadIsZeroAngles) {
  const Eigen::Vector3d e = egocentric_from_view({0.0, 0.0, -0.5});
  EXPECT_DOUBLE_EQ(e[0], 0.5);
  EXPECT_DOUBLE_EQ(e[1], 0.0);
  EXPECT_DOUBLE_EQ(e[2], 0.0);
}

TEST(Egocentric, RhoFollowsFootnoteSeven) {
  EXPECT_NEAR(egocentric_from_view({1, 0, 0})[1], kPi / 2, 1e-15);                  // z = 0, x > 0
  EXPECT_NEAR(egocentric_from_view({-1, 0, 0})[1], -kPi / 2, 1e-15);                // z = 0, x < 0
  EXPECT_NEAR(egocentric_from_view({0.5, 0, 1})[1], std::atan(-0.5) + kPi, 1e-15);  // z > 0, x >= 0
  EXPECT_NEAR(egocentric_from_view({-0.5, 0, 1})[1], std::atan(0.5) - kPi, 1e-15);  // z > 0, x < 0
  EXPECT_NEAR(egocentric_from_view({0, 0, 1})[1], kPi, 1e-15);  // behind: rho = pi, not -pi
}

TEST(Egocentric, SpecialCases) {
  // x = z = 0, y != 0: rho = sign(y) pi / 2 (the paper's rule); psi = sign(y) pi / 2.
  const Eigen::Vector3d up = egocentric_from_view({0, 0.3, 0});
  EXPECT_DOUBLE_EQ(up[0], 0.3);
  EXPECT_DOUBLE_EQ(up[1], kPi / 2);
  EXPECT_DOUBLE_EQ(up[2], kPi / 2);
  const Eigen::Vector3d down = egocentric_from_view({0, -0.3, 0});
  EXPECT_DOUBLE_EQ(down[1], -kPi / 2);
  EXPECT_DOUBLE_EQ(down[2], -kPi / 2);
  // The origin: both angles undefined, set to zero.
  EXPECT_EQ(egocentric_from_view(Eigen::Vector3d::Zero()), Eigen::Vector3d::Zero());
  // Derivatives stay finite there.
  EXPECT_TRUE(egocentric_derivative({0, 0.3, 0}).allFinite());
  EXPECT_TRUE(egocentric_derivative(Eigen::Vector3d::Zero()).allFinite());
}

TEST(Egocentric, DifferencesOfRhoWrap) {
  const Eigen::Vector3d a(0.5, kPi - 0.01, 0.1);
  const Eigen::Vector3d b(0.5, -kPi + 0.01, 0.1);
  EXPECT_NEAR(task_difference(TaskSpace::kEgocentric, b, a)[1], 0.02, 1e-12);
  EXPECT_NEAR(task_difference(TaskSpace::kEgocentric, a, b)[1], -0.02, 1e-12);
  // Cartesian differences never wrap.
  EXPECT_NEAR(task_difference(TaskSpace::kCartesian, b, a)[1], -2 * kPi + 0.02, 1e-12);
  // psi does not wrap either.
  EXPECT_NEAR(task_difference(TaskSpace::kEgocentric, {0, 0, 1.5}, {0, 0, -1.5})[2], 3.0, 1e-15);
}

TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(std::abs(wrap_angle(3 * kPi)), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(2 * kPi + 0.1), 0.1, 1e-12);
  EXPECT_NEAR(wrap_angle(-2 * kPi - 0.1), -0.1, 1e-12);
  EXPECT_EQ(wrap_angle(std::nan("")), 0.0);
  for (double a = -20; a < 20; a += 0.37) {
    const double w = wrap_angle(a);
    EXPECT_GT(w, -kPi);
    EXPECT_LE(w, kPi);
    EXPECT_NEAR(std::remainder(w - a, 2 * kPi), 0.0, 1e-12);
  }
}

TEST(TaskSpaceNames, RoundTripAndReject) {
  EXPECT_EQ(parse_task_space("cartesian", "x"), TaskSpace::kCartesian);
  EXPECT_EQ(parse_task_space("egocentric", "x"), TaskSpace::kEgocentric);
  EXPECT_EQ(task_space_name(TaskSpace::kEgocentric), "egocentric");
  EXPECT_THROW(parse_task_space("polar", "/task_space"), InputError);
}

}  // namespace
}  // namespace xcsfarm::arm
