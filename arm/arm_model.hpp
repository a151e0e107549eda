#pragma once
// The kinematic chain of a simulated arm, described by data (docs/DESIGN.md section 3).
//
// ArmSpec is the plain description (what a JSON arm file holds); ArmModel is built from a validated
// spec and is immutable, so the trials of a study share one model and own their state. Units:
// metres and radians; velocities are per control step.
//
// Postures and commands are in *active coordinates*: one entry per active joint, in chain order.
// Inactive joints are fixed at the centre of their range and never move.

#include <Eigen/Core>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "core/errors.hpp"
#include "core/fields.hpp"

namespace xcsfarm::arm {

// The most joints a chain may have. Postures and Jacobians use fixed-capacity Eigen storage of
// this size, so no kinematics or control step touches the heap.
inline constexpr int kMaxJoints = 16;

// The physical ranges of an arm's numbers (the option tables below state them; docs/OPTIONS.md).
// The paper's arm is 1 m long and moves 0.01 rad per step; the ranges are far beyond any arm the
// project models and keep every product the kinematics, the controller and the learner form
// (squared norms, a Jacobian's entries in cm) many orders of magnitude from overflow and
// underflow, so that no accepted value puts NaN or inf into a result.
//   Every component of a position or offset (tool, sensor_offset, shoulder_in_view, the
//   body-change vectors), m.
inline constexpr double kMaxCoordinate = 100.0;
//   A segment's length, m (a 16-joint arm is then at most 1.6 km long).
inline constexpr double kMaxSegmentLength = 100.0;
//   Joint limits, lock, start and preferred angles, rad: two full turns either way, room for
//   multi-turn joints (the paper's are within [-1.5, 2.9]); a joint range is then at most 8 pi,
//   so the motor noise of the joint_range basis (5 % of it) stays below 1.3 rad per step.
inline constexpr double kMaxJointAngle = 4 * std::numbers::pi;
//   A velocity limit, rad per step: half a turn per step (configs and tests use 0.002 to 0.02);
//   a step's motion is the linear model's q_dot, meaningless long before.
inline constexpr double kMaxVelocity = std::numbers::pi;
//   The tool, the sensor offset and the shoulder's place in the view are at most this many arm
//   lengths (ArmModel::length()) long: relative to the arm, so that a small arm's motion is not
//   lost in the rounding of a reading taken far from it.
inline constexpr double kMaxArmLengths = 100.0;

// A posture, a joint velocity or a joint-space vector in active coordinates (dof entries).
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxJoints, 1>;
// A task-space Jacobian: 3 x dof, task units per radian.
using Jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, kMaxJoints>;

enum class Axis { kX, kY, kZ };

// One revolute joint and the segment that follows it.
struct JointSpec {
  std::string name;      // e.g. "q1"; unique within the arm
  Axis axis = Axis::kY;  // rotation axis in the joint's local frame (the frame after the previous
                         // joint's rotation and segment)
  double min = 0.0;      // lower limit, rad
  double max = 0.0;      // upper limit, rad; min < max
  double length = 0.0;   // m, >= 0: translation along the local +x axis after this joint's
                         // rotation (the segment to the next joint or the end effector)
  bool active = true;    // inactive joints stay fixed at (min + max) / 2
  std::optional<double> max_velocity = std::nullopt;  // rad per step; unset: velocity_limit
  // A changed motor (body changes, docs/DESIGN.md section 3): the executed motion is gain x the
  // command (motor noise included). Unset: 1.
  std::optional<double> gain = std::nullopt;
  // A stuck joint: it stays at this angle (within min and max) whatever it is commanded; the
  // posture still holds it. Unset: free.
  std::optional<double> locked_at = std::nullopt;
};

struct ArmSpec {
  std::string name = "paper7";
  std::vector<JointSpec> joints;  // from the shoulder outward, 1 to kMaxJoints of them
  double velocity_limit = 0.01;   // rad per step for every joint without its own max_velocity
  // The shoulder (origin of the Cartesian task space) in the egocentric frame, whose origin is the
  // centre of view (paper section 4.2: [15, -10, 0] cm). Axes are parallel to the shoulder frame.
  Eigen::Vector3d shoulder_in_view{0.15, -0.10, 0.0};
  // A rigid extension of the end effector (a held tool), m, in the frame of the last joint after
  // its rotation and segment: the end effector is the chain's end plus this vector rotated into
  // the shoulder frame. Not part of length() (the paper's arm length). Unset: no tool (and no key
  // in the arm's JSON, so that a tool-less arm reads and hashes as before tools existed).
  std::optional<Eigen::Vector3d> tool = std::nullopt;
  // A moved sensor (a displaced or turned camera): the task-space reading is taken from the point
  // R p + sensor_offset instead of p, where p is the end effector in the task space's frame (the
  // shoulder frame for the Cartesian space, the view frame for the egocentric one) and R rotates
  // by the rotation vector sensor_rotation (axis x angle, rad). The true position, which decides
  // whether a goal is reached, is unchanged. Unset: the true reading.
  std::optional<Eigen::Vector3d> sensor_offset = std::nullopt;
  std::optional<Eigen::Vector3d> sensor_rotation = std::nullopt;
};

// The paper's 7-DoF anthropomorphic arm as read in docs/DESIGN.md section 3: upper arm 0.40 m,
// forearm 0.35 m, hand 0.25 m; q1 about y, q2 about z, q3 about x, q4 about y, q5 about x, q6 about
// z, q7 about y; the paper's joint limits; 0.01 rad per step.
ArmSpec paper7_spec();
// A generated chain of `joints` revolute joints (1 to kMaxJoints) built like the paper's arm:
// joint k takes the axis and limits of paper7's joint k mod 7 (alternating axes), every joint is
// followed by a segment of 1 m / joints (about the paper arm's length), 0.01 rad per step, the
// paper's shoulder in view; named q1, q2, ... For arms beyond the paper's seven joints.
ArmSpec chain_spec(int joints);

// `spec` with exactly the named joints active (the others fixed at their centres). Throws
// InputError naming `where` for an unknown name or an empty list.
ArmSpec with_active_joints(ArmSpec spec, const std::vector<std::string>& names,
                           const std::string& where = "active");

// Every violated rule of `spec`, each named by its JSON pointer in an arm file ("/joints/2/min").
std::vector<InputProblem> validate(const ArmSpec& spec);

class ArmModel {
 public:
  // Throws InputError listing every problem when the spec is invalid.
  explicit ArmModel(ArmSpec spec);

  const ArmSpec& spec() const { return spec_; }
  const std::string& name() const { return spec_.name; }
  int dof() const { return static_cast<int>(active_.size()); }  // active joints
  int joint_count() const { return static_cast<int>(spec_.joints.size()); }
  // Index into spec().joints of active joint i.
  int joint_index(int active) const { return active_[static_cast<std::size_t>(active)]; }
  // Active index of the joint called `name`, or -1 when it is unknown or inactive.
  int active_index(const std::string& name) const;
  const JointSpec& active_joint(int i) const { return spec_.joints[joint_index(i)]; }

  // Limits, centres, ranges and velocity limits in active coordinates (dof entries each).
  const JointVector& lower() const { return lower_; }
  const JointVector& upper() const { return upper_; }
  const JointVector& centre() const { return centre_; }
  const JointVector& range() const { return range_; }
  const JointVector& max_velocity() const { return max_velocity_; }

  // Angle of every joint of the chain (joint_count entries): the active ones from `q`, the others
  // at their fixed centres.
  double full_angle(int joint, const JointVector& q) const;
  // Sum of the segment lengths (the paper's "arm length"; the tool is not counted), m.
  double length() const { return length_; }

  // Maps a posture to [0, 1]^dof by each joint's range, and back.
  JointVector normalise(const JointVector& q) const;
  JointVector denormalise(const JointVector& x) const;
  // `q` clamped to the joint limits, with non-finite entries replaced by the joint's centre, and
  // every locked joint at its lock angle.
  JointVector clamp(const JointVector& q) const;

  // The changed body's motors and sensor (JointSpec::gain and locked_at, ArmSpec::sensor_*).
  // The effective gain of each active joint: its gain, 0 when locked, else 1.
  const JointVector& motor_gain() const { return motor_gain_; }
  bool has_motor_change() const { return has_motor_change_; }  // a gain or a lock anywhere
  bool has_locks() const { return has_locks_; }
  bool has_sensor_change() const { return has_sensor_change_; }
  const Eigen::Matrix3d& sensor_rotation() const { return sensor_rotation_; }
  const Eigen::Vector3d& sensor_offset() const { return sensor_offset_; }

 private:
  ArmSpec spec_;
  std::vector<int> active_;
  std::vector<int> active_of_joint_;  // -1 for inactive joints
  JointVector lower_, upper_, centre_, range_, max_velocity_;
  double length_ = 0.0;
  JointVector motor_gain_, lock_angle_;
  std::vector<bool> locked_;
  bool has_motor_change_ = false, has_locks_ = false, has_sensor_change_ = false;
  Eigen::Matrix3d sensor_rotation_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d sensor_offset_ = Eigen::Vector3d::Zero();
};

}  // namespace xcsfarm::arm

namespace xcsfarm {

template <>
struct EnumNames<arm::Axis> {
  static constexpr std::array<std::pair<std::string_view, arm::Axis>, 3> kNames = {
      {{"x", arm::Axis::kX}, {"y", arm::Axis::kY}, {"z", arm::Axis::kZ}}};
};

template <>
struct Described<arm::JointSpec> {
  static constexpr const char* kName = "joint";
  static constexpr const char* kDoc =
      "One revolute joint (arm/arm_model.hpp): a rotation about `axis` of the local frame, then a "
      "segment of `length` along the local x axis.";
  template <typename Self, typename Visit>
  static void fields(Self& j, Visit&& visit) {
    constexpr FieldGroup paper = FieldGroup::kPaper;
    visit(j.name,
          Field("name", paper, "the joint's name, e.g. q1; unique within the arm").required());
    visit(j.axis, Field("axis", paper, "rotation axis in the joint's local frame").required());
    visit(j.min, Field("min", paper,
                       "lower limit, within two full turns either way (4 pi: multi-turn joints)")
                     .unit("rad")
                     .required()
                     .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
    visit(j.max, Field("max", paper,
                       "upper limit, greater than min, within two full turns either way (4 pi)")
                     .unit("rad")
                     .required()
                     .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
    visit(j.length,
          Field("length", paper,
                "the segment after this joint; at most 100 m, a hundred times the paper's arm")
              .unit("m")
              .in_closed(0, arm::kMaxSegmentLength));
    visit(j.active, Field("active", paper,
                          "inactive joints stay fixed at the centre of their range (the paper's "
                          "reduced arms)"));
    visit(j.max_velocity,
          Field("max_velocity", paper,
                "this joint's velocity limit, at most half a turn (pi) per step; absent: the "
                "arm's velocity_limit")
              .unit("rad per step")
              .in_left_open(0, arm::kMaxVelocity));
    visit(j.gain, Field("gain", FieldGroup::kExperimental,
                        "a changed motor: the executed motion is gain x the command, motor noise "
                        "included (0.5 a weak motor, -1 a reversed one); absent: 1")
                      .in_closed(-10, 10));
    visit(j.locked_at, Field("locked_at", FieldGroup::kExperimental,
                             "a stuck joint: it stays at this angle, within min and max, whatever "
                             "it is commanded (the posture still holds it); within two full turns "
                             "either way (4 pi) like the limits; absent: free")
                           .unit("rad")
                           .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
  }
};

template <>
struct Described<arm::ArmSpec> {
  static constexpr const char* kName = "armObject";
  static constexpr const char* kDoc =
      "An arm described inline, as in configs/arms/*.json (arm/arm_json.hpp). Checked by the "
      "engine only: joint names are unique, every min is below its max, at least one joint is "
      "active, the segment lengths add up to more than 0, a lock angle is within its joint's "
      "limits, the sensor rotation's angle (its norm) is at most pi, and shoulder_in_view, tool "
      "and sensor_offset are at most 100 arm lengths (the sum of the segment lengths) long.";
  static arm::ArmSpec defaults() { return arm::paper7_spec(); }
  template <typename Self, typename Visit>
  static void fields(Self& a, Visit&& visit) {
    constexpr FieldGroup paper = FieldGroup::kPaper;
    visit(a.name, Field("name", FieldGroup::kEngine, "the arm's name (reported by validate)"));
    visit(a.velocity_limit,
          Field("velocity_limit", paper,
                "velocity limit of every joint without its own max_velocity (paper: 0.01); at "
                "most half a turn (pi) per step")
              .unit("rad per step")
              .in_left_open(0, arm::kMaxVelocity));
    visit(a.shoulder_in_view,
          Field("shoulder_in_view", paper,
                "the shoulder (origin of the Cartesian task space) in the egocentric frame, "
                "whose origin is the centre of view (paper section 4.2: [15, -10, 0] cm); at most "
                "100 arm lengths from it")
              .unit("m")
              .in_closed(-arm::kMaxCoordinate, arm::kMaxCoordinate));
    visit(a.tool, Field("tool", FieldGroup::kExperimental,
                        "a rigid extension of the end effector (a held tool) in the frame of the "
                        "last joint after its rotation and segment; not part of the arm length; "
                        "at most 100 arm lengths long; absent: none")
                      .unit("m")
                      .in_closed(-arm::kMaxCoordinate, arm::kMaxCoordinate));
    visit(a.sensor_offset,
          Field("sensor_offset", FieldGroup::kExperimental,
                "a displaced sensor: the task-space reading is taken from R p + sensor_offset, p "
                "the end effector in the task space's frame (shoulder frame for cartesian, view "
                "frame for egocentric); reaching is judged on the true position; at most 100 arm "
                "lengths long; absent: none")
              .unit("m")
              .in_closed(-arm::kMaxCoordinate, arm::kMaxCoordinate));
    visit(a.sensor_rotation,
          Field("sensor_rotation", FieldGroup::kExperimental,
                "a turned sensor: R of sensor_offset's reading, as a rotation vector (unit axis "
                "x angle, at most pi); absent: none")
              .unit("rad")
              .in_closed(-std::numbers::pi, std::numbers::pi));
    visit(a.joints, Field("joints", paper, "the joints from the shoulder outward")
                        .required()
                        .count(1, arm::kMaxJoints));
  }
};

}  // namespace xcsfarm
