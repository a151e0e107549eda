#include "arm/body_change.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <random>

#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "tests/arm/test_util.hpp"

namespace xcsfarm::arm {
namespace {

using testing::random_posture;

BodyChange change_from(const nlohmann::json& j) {
  std::vector<InputProblem> problems;
  const BodyChange change = body_change_from_json(j, "/c", problems);
  EXPECT_TRUE(problems.empty()) << (problems.empty() ? ""
                                                     : problems[0].where + " " + problems[0].rule);
  return change;
}

ArmSpec changed(const nlohmann::json& j, const ArmSpec& spec = paper7_spec()) {
  std::vector<InputProblem> problems;
  const ArmSpec out = apply_body_change(spec, change_from(j), "/c", problems);
  EXPECT_TRUE(problems.empty()) << (problems.empty() ? ""
                                                     : problems[0].where + " " + problems[0].rule);
  return out;
}

// The problems of applying `j` to the paper's arm (of reading it, when it does not read).
std::vector<InputProblem> problems_of(const nlohmann::json& j) {
  std::vector<InputProblem> problems;
  const BodyChange change = body_change_from_json(j, "/c", problems);
  if (problems.empty()) apply_body_change(paper7_spec(), change, "/c", problems);
  return problems;
}

TEST(BodyChange, EveryKindReadsAndWritesBack) {
  const nlohmann::json kinds[] = {
      {{"tool", {0.10, 0, 0}}},
      {{"segment_length", {{"segment", 2}, {"length", 0.30}}}},
      {{"segment_length", {{"segment", 0}, {"scale", 1.5}}}},
      {{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}}}},
      {{"joint_gain", {{"joint", "q2"}, {"gain", 0.5}}}},
      {{"joint_limits", {{"joint", "q1"}, {"min", -0.5}, {"max", 2.0}}}},
      {{"sensor_offset", {0.05, 0, 0}}},
      {{"sensor_rotation", {{"axis", {0, 1, 0}}, {"angle", 0.1745}}}},
      {{"shoulder_shift", {0.05, 0, 0}}},
  };
  for (const nlohmann::json& j : kinds) {
    const nlohmann::json back = to_json(change_from(j));
    // Written back whole: the segment change names its unset alternative by omission.
    EXPECT_EQ(back, j) << j.dump();
  }
}

TEST(BodyChange, EachPatchesTheArmAsItSays) {
  const ArmSpec base = paper7_spec();
  EXPECT_EQ(*changed({{"tool", {0.10, 0, 0}}}).tool, Eigen::Vector3d(0.10, 0, 0));
  // Segments of positive length from the shoulder: 0 upper arm (q3), 1 forearm (q5), 2 hand (q7).
  EXPECT_EQ(changed({{"segment_length", {{"segment", 2}, {"length", 0.30}}}}).joints[6].length,
            0.30);
  EXPECT_DOUBLE_EQ(changed({{"segment_length", {{"segment", 1}, {"scale", 2.0}}}}).joints[4].length,
                   0.70);
  EXPECT_EQ(*changed({{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}}}}).joints[3].locked_at, 1.0);
  EXPECT_EQ(*changed({{"joint_gain", {{"joint", "q2"}, {"gain", -1.0}}}}).joints[1].gain, -1.0);
  const ArmSpec limits =
      changed({{"joint_limits", {{"joint", "q1"}, {"min", -0.5}, {"max", 2.0}}}});
  EXPECT_EQ(limits.joints[0].min, -0.5);
  EXPECT_EQ(limits.joints[0].max, 2.0);
  EXPECT_EQ(*changed({{"sensor_offset", {0.05, 0, 0}}}).sensor_offset, Eigen::Vector3d(0.05, 0, 0));
  EXPECT_TRUE(changed({{"sensor_rotation", {{"axis", {0, 2, 0}}, {"angle", 0.5}}}})
                  .sensor_rotation->isApprox(Eigen::Vector3d(0, 0.5, 0)));
  // The one change that adds: two shifts move the shoulder twice.
  const ArmSpec once = changed({{"shoulder_shift", {0.05, 0, 0}}});
  const ArmSpec twice = changed({{"shoulder_shift", {0.05, 0, 0}}}, once);
  EXPECT_TRUE(twice.shoulder_in_view.isApprox(base.shoulder_in_view + Eigen::Vector3d(0.10, 0, 0)));
}

TEST(BodyChange, BadChangesAreRefusedByPointer) {
  const std::pair<nlohmann::json, std::string> cases[] = {
      {nlohmann::json::array(), "/c"},
      {{{"tool", {0.1, 0, 0}}, {"sensor_offset", {0, 0, 0}}}, "/c"},
      {{{"wings", {0.1, 0, 0}}}, "/c/wings"},
      {{{"tool", {0.1, 0}}}, "/c/tool"},
      {{{"tool", {0.1, "x", 0}}}, "/c/tool"},
      {{{"joint_lock", {{"joint", "q9"}, {"angle", 1.0}}}}, "/c/joint_lock/joint"},
      {{{"joint_lock", {{"joint", "q4"}, {"angle", 3.0}}}}, "/c/joint_lock/angle"},
      {{{"joint_lock", {{"joint", "q4"}}}}, "/c/joint_lock/angle"},
      {{{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}, {"speed", 1}}}}, "/c/joint_lock/speed"},
      {{{"joint_gain", {{"joint", "q2"}, {"gain", 20}}}}, "/c/joint_gain/gain"},
      {{{"joint_limits", {{"joint", "q1"}, {"min", 1.0}, {"max", 0.5}}}}, "/c/joint_limits/max"},
      {{{"segment_length", {{"segment", 3}, {"length", 0.3}}}}, "/c/segment_length/segment"},
      {{{"segment_length", {{"segment", 0}, {"length", 0.3}, {"scale", 2}}}},
       "/c/segment_length/length"},
      {{{"segment_length", {{"segment", 0}}}}, "/c/segment_length/length"},
      {{{"sensor_rotation", {{"axis", {0, 0, 0}}, {"angle", 0.1}}}}, "/c/sensor_rotation/axis"},
      {{{"sensor_rotation", {{"axis", {0, 1, 0}}, {"angle", 4.0}}}}, "/c/sensor_rotation/angle"},
  };
  for (const auto& [j, where] : cases) {
    const std::vector<InputProblem> problems = problems_of(j);
    ASSERT_FALSE(problems.empty()) << j.dump();
    EXPECT_EQ(problems[0].where, where) << j.dump() << ": " << problems[0].rule;
  }
}

TEST(BodyChange, AnInactiveJointCannotBeLockedAndTheArmIsLeftAsItWas) {
  ArmSpec spec = with_active_joints(paper7_spec(), {"q1", "q4"});
  std::vector<InputProblem> problems;
  const ArmSpec out = apply_body_change(
      spec, change_from({{"joint_gain", {{"joint", "q2"}, {"gain", 0.5}}}}), "/c", problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].where, "/c/joint_gain/joint");
  EXPECT_FALSE(out.joints[1].gain.has_value());
}

TEST(BodyChange, AHalfTurnOfTheSensorIsAcceptedAboutAnyAxis) {
  // The normalised axis times pi may round a little above pi: still a valid rotation.
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(0.3, -0.7, 0.2), Eigen::Vector3d(1, 2, 3)}) {
    const nlohmann::json j = {
        {"sensor_rotation",
         {{"axis", {axis.x(), axis.y(), axis.z()}}, {"angle", std::numbers::pi}}}};
    EXPECT_TRUE(problems_of(j).empty()) << j.dump();
  }
}

TEST(BodyChange, AGainOnAnInactiveJointIsRefused) {
  ArmSpec spec = with_active_joints(paper7_spec(), {"q1", "q4"});
  spec.joints[1].gain = 0.5;
  const std::vector<InputProblem> problems = validate(spec);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].where, "/joints/1/gain");
}

TEST(BodyChange, AToolMovesTheHandByTheRotatedExtension) {
  const ArmModel before(paper7_spec());
  const ArmModel after(changed({{"tool", {0.10, 0.02, -0.03}}}));
  Rng rng(3);
  for (int k = 0; k < 200; ++k) {
    const JointVector q = random_posture(before, rng);
    // The last joint's frame: the hand's direction is where a tool along x points.
    Eigen::Vector3d along, up, side;
    const ArmModel probe_x(changed({{"tool", {1.0, 0, 0}}}));
    const ArmModel probe_y(changed({{"tool", {0, 1.0, 0}}}));
    const ArmModel probe_z(changed({{"tool", {0, 0, 1.0}}}));
    const Eigen::Vector3d hand = end_effector(before, q);
    along = end_effector(probe_x, q) - hand;
    up = end_effector(probe_y, q) - hand;
    side = end_effector(probe_z, q) - hand;
    EXPECT_NEAR(along.norm(), 1.0, 1e-12);
    EXPECT_NEAR(along.dot(up), 0.0, 1e-12);
    const Eigen::Vector3d expected = hand + 0.10 * along + 0.02 * up - 0.03 * side;
    EXPECT_LT((end_effector(after, q) - expected).norm(), 1e-12);
  }
}

TEST(BodyChange, ALockedJointNeverMovesAndTheOthersDo) {
  const ArmModel model(changed({{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}}}}));
  ASSERT_TRUE(model.has_locks());
  EXPECT_EQ(model.motor_gain()[3], 0.0);
  MotorNoise noise(model, MotorNoiseOptions{});
  Rng rng(5);
  std::normal_distribution<double> command(0.0, 0.02);
  JointVector q = model.clamp(model.centre());
  EXPECT_EQ(q[3], 1.0);
  double others = 0.0;
  for (int k = 0; k < 2000; ++k) {
    JointVector c(model.dof());
    for (int i = 0; i < model.dof(); ++i) c[i] = command(rng);
    MotorStep step;
    execute(model, q, c, &noise, &rng, step);
    EXPECT_EQ(step.posture[3], 1.0);
    EXPECT_EQ(step.executed[3], 0.0);
    others += step.executed.cwiseAbs().sum();
    q = step.posture;
  }
  EXPECT_GT(others, 1.0);
}

TEST(BodyChange, AGainScalesTheExecutedStep) {
  for (const double gain : {0.5, -1.0}) {
    const ArmModel model(changed({{"joint_gain", {{"joint", "q2"}, {"gain", gain}}}}));
    const ArmModel plain(paper7_spec());
    const JointVector q = plain.centre();
    JointVector c = JointVector::Constant(7, 0.004);
    MotorStep changed_step, plain_step;
    execute(model, q, c, nullptr, nullptr, changed_step);
    execute(plain, q, c, nullptr, nullptr, plain_step);
    for (int i = 0; i < 7; ++i) {
      EXPECT_DOUBLE_EQ(changed_step.executed[i], (i == 1 ? gain : 1.0) * plain_step.executed[i]);
    }
  }
}

TEST(BodyChange, AMovedSensorReadsTheMovedPointAndItsJacobianFollows) {
  const ArmModel plain(paper7_spec());
  const Eigen::Vector3d offset(0.05, -0.02, 0.01);
  const double angle = 0.1745;
  ArmSpec spec = changed({{"sensor_offset", {offset.x(), offset.y(), offset.z()}}});
  spec = changed({{"sensor_rotation", {{"axis", {0, 1, 0}}, {"angle", angle}}}}, spec);
  const ArmModel sensed(spec);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Rng rng(9);
  for (int k = 0; k < 200; ++k) {
    const JointVector q = random_posture(plain, rng);
    Eigen::Vector3d xi, truth, cartesian;
    Jacobian j, j_true;
    task_kinematics(plain, TaskSpace::kCartesian, q, truth, &j_true);
    task_kinematics(sensed, TaskSpace::kCartesian, q, xi, &j, &cartesian);
    EXPECT_LT((cartesian - truth).norm(), 1e-15);  // the true hand is unchanged
    EXPECT_LT((xi - (r * truth + offset)).norm(), 1e-12);
    EXPECT_LT((j - r * j_true).norm(), 1e-12);
    EXPECT_LT((to_task(sensed, TaskSpace::kCartesian, truth) - xi).norm(), 1e-15);
    // Egocentric: eq. 6 of the moved point in the view frame.
    Eigen::Vector3d ego;
    task_kinematics(sensed, TaskSpace::kEgocentric, q, ego, &j);
    const Eigen::Vector3d view = r * (truth + plain.spec().shoulder_in_view) + offset;
    EXPECT_LT((ego - egocentric_from_view(view)).norm(), 1e-12);
    EXPECT_LT((true_task(sensed, TaskSpace::kEgocentric, truth) -
               true_task(plain, TaskSpace::kEgocentric, truth))
                  .norm(),
              1e-15);
    // The Jacobian of the reading against central differences.
    constexpr double h = 1e-6;
    for (int i = 0; i < 7; ++i) {
      JointVector plus = q, minus = q;
      plus[i] += h;
      minus[i] -= h;
      Eigen::Vector3d xp, xm;
      task_kinematics(sensed, TaskSpace::kEgocentric, plus, xp, nullptr);
      task_kinematics(sensed, TaskSpace::kEgocentric, minus, xm, nullptr);
      const Eigen::Vector3d numeric = task_difference(TaskSpace::kEgocentric, xp, xm) / (2 * h);
      EXPECT_LT((j.col(i) - numeric).norm(), 1e-6 * (1 + j.col(i).norm()));
    }
  }
}

TEST(BodyChange, ACartesianOffsetCancelsInEveryDifference) {
  const ArmModel plain(paper7_spec());
  const ArmModel sensed(changed({{"sensor_offset", {0.05, 0, 0}}}));
  Rng rng(4);
  const JointVector a = random_posture(plain, rng), b = random_posture(plain, rng);
  Eigen::Vector3d pa, pb, sa, sb;
  Jacobian jp, js;
  task_kinematics(plain, TaskSpace::kCartesian, a, pa, &jp);
  task_kinematics(plain, TaskSpace::kCartesian, b, pb, nullptr);
  task_kinematics(sensed, TaskSpace::kCartesian, a, sa, &js);
  task_kinematics(sensed, TaskSpace::kCartesian, b, sb, nullptr);
  EXPECT_LT(((sb - sa) - (pb - pa)).norm(), 1e-12);
  EXPECT_EQ(js, jp);
}

TEST(BodyChange, AnArmWithoutChangesTakesTheUnchangedPaths) {
  const ArmModel model(paper7_spec());
  EXPECT_FALSE(model.has_motor_change());
  EXPECT_FALSE(model.has_sensor_change());
  EXPECT_FALSE(model.has_locks());
}

// A rotation axis is any finite non-zero vector, however long or short: [1e-300, 0, 0] and
// [1e300, 0, 0] turn the sensor about x exactly as [1, 0, 0] does (they used to be refused as zero
// and silently turned into no rotation). Zero, inf and NaN are refused by pointer.
TEST(BodyChange, ARotationAxisOfAnyFiniteLengthGivesItsDirection) {
  const ArmSpec unit = changed({{"sensor_rotation", {{"axis", {1, 0, 0}}, {"angle", 0.5}}}});
  ASSERT_TRUE(unit.sensor_rotation.has_value());
  EXPECT_EQ(*unit.sensor_rotation, Eigen::Vector3d(0.5, 0, 0));
  for (const double length : {1e-300, 1e300, 1e200, 1e-320, 5e-324, 1e308, -1e308, 1e154, 1e-154}) {
    const ArmSpec spec = changed({{"sensor_rotation", {{"axis", {length, 0, 0}}, {"angle", 0.5}}}});
    ASSERT_TRUE(spec.sensor_rotation.has_value()) << length;
    const Eigen::Vector3d expected(length > 0 ? 0.5 : -0.5, 0, 0);
    EXPECT_LT((*spec.sensor_rotation - expected).norm(), 1e-15) << length;
    // Exactly where the axis is scaled first (its squared norm is not a normal number).
    if (!std::isnormal(length * length)) {
      EXPECT_EQ(*spec.sensor_rotation, expected) << length;
    }
    const ArmModel model(spec);
    EXPECT_TRUE(model.sensor_rotation().isApprox(
        Eigen::AngleAxisd(expected.x(), Eigen::Vector3d::UnitX()).toRotationMatrix(), 1e-15))
        << length;
  }
  // Off an axis too: tiny and huge vectors give the direction of their unit-sized multiple.
  for (const double scale : {1e-160, 1e-300, 1e160, 1e300}) {
    const Eigen::Vector3d direction(0.3, -0.7, 0.2);
    const std::optional<Eigen::Vector3d> axis = unit_axis(direction * scale);
    ASSERT_TRUE(axis.has_value()) << scale;
    EXPECT_LT((*axis - direction.normalized()).norm(), 1e-12) << scale;
  }
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::pair<nlohmann::json, std::string> refused[] = {
      {{0, 0, 0}, "/c/sensor_rotation/axis"},     {{-0.0, 0, 0}, "/c/sensor_rotation/axis"},
      {{inf, 0, 0}, "/c/sensor_rotation/axis/0"}, {{0, -inf, 0}, "/c/sensor_rotation/axis/1"},
      {{0, 1, nan}, "/c/sensor_rotation/axis/2"},
  };
  for (const auto& [axis, where] : refused) {
    const auto problems = problems_of({{"sensor_rotation", {{"axis", axis}, {"angle", 0.5}}}});
    ASSERT_FALSE(problems.empty()) << axis.dump();
    EXPECT_EQ(problems[0].where, where) << axis.dump() << ": " << problems[0].rule;
  }
  EXPECT_FALSE(unit_axis(Eigen::Vector3d::Zero()).has_value());
  EXPECT_FALSE(unit_axis(Eigen::Vector3d(inf, 0, 0)).has_value());
  EXPECT_FALSE(unit_axis(Eigen::Vector3d(nan, 1, 0)).has_value());
  // A change built in code with a zero axis does not apply either.
  BodyChange c;
  c.kind = BodyChangeKind::kSensorRotation;
  c.sensor_rotation.axis = Eigen::Vector3d::Zero();
  std::vector<InputProblem> problems;
  apply_body_change(paper7_spec(), c, "/c", problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].where, "/c/sensor_rotation/axis");
}

// Wherever the squared norm is a normal number the axis is normalised as before, bit for bit
// (configs/adaptation/camera_rotation.json's [0, 1, 0] among them): the scaled path is only
// taken where the old one failed.
TEST(BodyChange, ARotationAxisOfNormalLengthIsNormalisedAsBefore) {
  Rng rng(11);
  std::uniform_real_distribution<double> component(-1.0, 1.0), exponent(-150.0, 150.0);
  std::vector<Eigen::Vector3d> axes = {
      {0, 1, 0}, {0, 2, 0}, {1, 1, 0}, {1, 2, 3}, {0.3, -0.7, 0.2}};
  for (int k = 0; k < 1000; ++k) {
    const double scale = std::pow(10.0, exponent(rng));
    axes.push_back(Eigen::Vector3d(component(rng), component(rng), component(rng)) * scale);
  }
  for (const Eigen::Vector3d& axis : axes) {
    if (!std::isnormal(axis.squaredNorm())) continue;
    const std::optional<Eigen::Vector3d> unit = unit_axis(axis);
    ASSERT_TRUE(unit.has_value());
    EXPECT_EQ(*unit, axis.normalized()) << axis.transpose();
    for (const double angle : {0.1745, -std::numbers::pi, 1.0}) {
      const ArmSpec spec = changed(
          {{"sensor_rotation", {{"axis", {axis.x(), axis.y(), axis.z()}}, {"angle", angle}}}});
      EXPECT_EQ(*spec.sensor_rotation, axis.normalized() * angle) << axis.transpose();
    }
  }
}

// The vector kinds' components are positions: in [-100, 100] m like the arm's, each refused by
// its own pointer beyond; and the arm they leave must be valid (at most 100 arm lengths).
TEST(BodyChange, TheVectorKindsAreBoundedLikeTheArmsPositions) {
  const double inf = std::numeric_limits<double>::infinity();
  for (const char* kind : {"tool", "sensor_offset", "shoulder_shift"}) {
    SCOPED_TRACE(kind);
    const std::string at = std::string("/c/") + kind;
    for (const double v : {std::nextafter(100.0, 200.0), -100.5, 1e154, -1e154, 1e308, -1e308}) {
      auto problems = problems_of({{kind, {0, 0, v}}});
      ASSERT_EQ(problems.size(), 1u) << v;
      EXPECT_EQ(problems[0].where, at + "/2") << v;
      EXPECT_NE(problems[0].rule.find("must be in [-100, 100]"), std::string::npos)
          << problems[0].rule;
    }
    auto problems = problems_of({{kind, {inf, 0, 0}}});
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].where, at + "/0");
    EXPECT_EQ(problems[0].rule, "must be a finite number");
  }
  // At the ends, on the paper's 1 m arm: 100 m is 100 arm lengths.
  EXPECT_EQ(*changed({{"tool", {-100, 0, 0}}}).tool, Eigen::Vector3d(-100, 0, 0));
  EXPECT_EQ(*changed({{"sensor_offset", {0, 100, 0}}}).sensor_offset, Eigen::Vector3d(0, 100, 0));
  ArmSpec centred = paper7_spec();
  centred.shoulder_in_view = Eigen::Vector3d::Zero();
  EXPECT_EQ(changed({{"shoulder_shift", {0, 0, 100}}}, centred).shoulder_in_view,
            Eigen::Vector3d(0, 0, 100));
  // Each component in range, but the tool 173 arm lengths long: the arm it leaves is invalid.
  auto problems = problems_of({{"tool", {100, 100, 100}}});
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].where, "/c/tool");
  EXPECT_NE(problems[0].rule.find("makes the arm invalid: /tool must be at most 100 arm lengths"),
            std::string::npos)
      << problems[0].rule;
  // Shifts add up: the second of two 60 m shifts leaves the shoulder out of its range.
  std::vector<InputProblem> shifted;
  const BodyChange shift = change_from({{"shoulder_shift", {60, 0, 0}}});
  const ArmSpec once = apply_body_change(centred, shift, "/c", shifted);
  EXPECT_TRUE(shifted.empty());
  apply_body_change(once, shift, "/d", shifted);
  ASSERT_EQ(shifted.size(), 1u);
  EXPECT_EQ(shifted[0].where, "/d/shoulder_shift");
  EXPECT_NE(shifted[0].rule.find("/shoulder_in_view must have every element in [-100, 100]"),
            std::string::npos)
      << shifted[0].rule;
}

TEST(BodyChange, SegmentsLimitsAndLocksAreBounded) {
  const double pi4 = kMaxJointAngle;
  // The ends: a segment of 100 m, scaled by a thousandth (the hand: 0.25 mm) or 400 times.
  EXPECT_EQ(changed({{"segment_length", {{"segment", 2}, {"length", 100}}}}).joints[6].length, 100);
  EXPECT_EQ(changed({{"segment_length", {{"segment", 2}, {"scale", 1e-3}}}}).joints[6].length,
            0.25 * 1e-3);
  EXPECT_EQ(changed({{"segment_length", {{"segment", 2}, {"scale", 400}}}}).joints[6].length, 100);
  const ArmSpec wide = changed({{"joint_limits", {{"joint", "q1"}, {"min", -pi4}, {"max", pi4}}}});
  EXPECT_EQ(wide.joints[0].min, -pi4);
  EXPECT_EQ(*changed({{"joint_lock", {{"joint", "q1"}, {"angle", pi4}}}}, wide).joints[0].locked_at,
            pi4);
  const std::pair<nlohmann::json, std::string> cases[] = {
      {{{"segment_length", {{"segment", 2}, {"length", 100.5}}}}, "/c/segment_length/length"},
      {{{"segment_length", {{"segment", 2}, {"length", 1e308}}}}, "/c/segment_length/length"},
      {{{"segment_length", {{"segment", 2}, {"length", 0}}}}, "/c/segment_length/length"},
      {{{"segment_length", {{"segment", 2}, {"scale", 9.99e-4}}}}, "/c/segment_length/scale"},
      {{{"segment_length", {{"segment", 2}, {"scale", 1e154}}}}, "/c/segment_length/scale"},
      // In range, but 250 m long: the arm it leaves is invalid.
      {{{"segment_length", {{"segment", 2}, {"scale", 1e3}}}}, "/c/segment_length"},
      {{{"segment_length", {{"segment", 16}, {"length", 0.3}}}}, "/c/segment_length/segment"},
      {{{"joint_limits", {{"joint", "q1"}, {"min", -1e308}, {"max", 2.0}}}}, "/c/joint_limits/min"},
      {{{"joint_limits", {{"joint", "q1"}, {"min", -1}, {"max", std::nextafter(pi4, 13.0)}}}},
       "/c/joint_limits/max"},
      {{{"joint_lock", {{"joint", "q4"}, {"angle", 1e154}}}}, "/c/joint_lock/angle"},
      {{{"joint_lock", {{"joint", "q1"}, {"angle", pi4}}}}, "/c/joint_lock/angle"},
  };
  for (const auto& [j, where] : cases) {
    const std::vector<InputProblem> problems = problems_of(j);
    ASSERT_FALSE(problems.empty()) << j.dump();
    EXPECT_EQ(problems[0].where, where) << j.dump() << ": " << problems[0].rule;
  }
}

}  // namespace
}  // namespace xcsfarm::arm
