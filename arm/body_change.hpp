#pragma once
// Body changes (tool use, motor and sensor failures: the paper's motivation, docs/DESIGN.md
// section 3): a change is a patch of an arm's description, applied at an iteration of a trial
// (the trial configuration's `events`, engine/trial_config.hpp). Its JSON has one key, the kind
// (metres, radians):
//
//   {"tool": [0.10, 0, 0]}                                      sets ArmSpec::tool
//   {"segment_length": {"segment": 2, "length": 0.30}}          sets segment 2's length ("scale":
//                                                               1.2 scales it instead)
//   {"joint_lock": {"joint": "q4", "angle": 1.0}}               sets JointSpec::locked_at
//   {"joint_gain": {"joint": "q2", "gain": 0.5}}                sets JointSpec::gain
//   {"joint_limits": {"joint": "q1", "min": -0.5, "max": 2.0}}  sets the joint's min and max
//   {"sensor_offset": [0.05, 0, 0]}                             sets ArmSpec::sensor_offset
//   {"sensor_rotation": {"axis": [0, 1, 0], "angle": 0.1745}}   sets ArmSpec::sensor_rotation
//   {"shoulder_shift": [0.05, 0, 0]}                            adds to ArmSpec::shoulder_in_view
//
// Segments are the chain's segments of positive length, counted from the shoulder from 0 (the
// paper's arm: 0 the upper arm, 1 the forearm, 2 the hand). Every change but shoulder_shift sets
// the body's state, so a later change of the same kind replaces an earlier one.
//
// Every number has a physical range (the tables below, kVectorChangeRange for the three vector
// kinds), and the arm a change leaves must be valid (arm/arm_model.hpp validate(): its ranges
// and its rules relative to the arm's length).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "arm/arm_model.hpp"
#include "core/errors.hpp"
#include "core/fields.hpp"

namespace xcsfarm::arm {

enum class BodyChangeKind {
  kTool,
  kSegmentLength,
  kJointLock,
  kJointGain,
  kJointLimits,
  kSensorOffset,
  kSensorRotation,
  kShoulderShift,
};

struct SegmentLengthChange {
  int segment = 0;
  std::optional<double> length;  // m; exactly one of length and scale
  std::optional<double> scale;
};

struct JointLockChange {
  std::string joint;
  double angle = 0.0;  // rad, within the joint's limits
};

struct JointGainChange {
  std::string joint;
  double gain = 1.0;
};

struct JointLimitsChange {
  std::string joint;
  double min = 0.0;  // rad
  double max = 0.0;
};

struct SensorRotationChange {
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  // any finite, non-zero vector
  double angle = 0.0;                               // rad, in [-pi, pi]
};

// The range of every component of the vector kinds (tool, sensor_offset, shoulder_shift), m: that
// of the arm's positions (kMaxCoordinate).
inline constexpr Range kVectorChangeRange{-kMaxCoordinate, kMaxCoordinate};

// `axis` scaled to length 1, or nothing when it is zero or not finite. Any finite non-zero axis
// has a direction, however long or short: where its squared norm is a normal number this is
// axis.normalized() (bit for bit); otherwise (the squared norm overflows, underflows or is
// subnormal) the axis is first divided by its largest-magnitude component.
std::optional<Eigen::Vector3d> unit_axis(const Eigen::Vector3d& axis);

// One change: its kind and that kind's parameters (the other members keep their defaults).
struct BodyChange {
  BodyChangeKind kind = BodyChangeKind::kTool;
  Eigen::Vector3d vector = Eigen::Vector3d::Zero();  // tool, sensor_offset, shoulder_shift
  SegmentLengthChange segment_length;
  JointLockChange joint_lock;
  JointGainChange joint_gain;
  JointLimitsChange joint_limits;
  SensorRotationChange sensor_rotation;
};

// The change's JSON key ("tool", "joint_lock", ...).
std::string body_change_name(BodyChangeKind kind);

// Reads a change (the object at `pointer`); every problem of its shape is added to `problems`,
// named by its JSON pointer. What depends on the arm (the joint exists, the angle is within its
// limits) is checked by apply_body_change().
BodyChange body_change_from_json(const nlohmann::json& j, const std::string& pointer,
                                 std::vector<InputProblem>& problems);
nlohmann::json to_json(const BodyChange& change);

// `spec` with `change` applied. Problems (an unknown or inactive joint, an unknown segment, a
// lock angle outside the limits, an arm that the change makes invalid) are added to `problems`
// named below `pointer` (the change's own pointer), and `spec` is then returned unchanged.
ArmSpec apply_body_change(const ArmSpec& spec, const BodyChange& change, const std::string& pointer,
                          std::vector<InputProblem>& problems);

// The `change` field's codec (core/fields_json.hpp, core/fields_schema.hpp).
struct BodyChangeCodec {
  static void read(const nlohmann::json& j, const std::string& pointer, const ReadContext& ctx,
                   BodyChange& out, std::vector<InputProblem>& problems);
  static nlohmann::json write(const BodyChange& change) { return to_json(change); }
  static nlohmann::json schema(SchemaBuilder& b);
  static nlohmann::json patch_schema(SchemaBuilder& b) { return schema(b); }
  static nlohmann::json default_json() { return nullptr; }
  static std::string type_text() { return "object"; }
};

}  // namespace xcsfarm::arm

namespace xcsfarm {

template <>
struct Described<arm::SegmentLengthChange> {
  static constexpr const char* kName = "segmentLengthChange";
  static constexpr const char* kDoc =
      "A segment's length set or scaled; segments are those of positive length, from the "
      "shoulder, from 0.";
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(c.segment,
          Field("segment", g, "the segment, from 0 at the shoulder (an arm has at most 16 joints)")
              .required()
              .in_closed(0, arm::kMaxJoints - 1));
    visit(c.length, Field("length", g,
                          "its new length, at most 100 m (a joint's length); or give scale. Not "
                          "0: a segment of length 0 would be no segment, and renumber the others")
                        .unit("m")
                        .in_left_open(0, arm::kMaxSegmentLength));
    visit(c.scale, Field("scale", g,
                         "its length times this, from a thousandth to a thousandfold (the result "
                         "at most 100 m); or give length")
                       .in_closed(1e-3, 1e3));
  }
  static bool one_of(const arm::SegmentLengthChange& c) {
    return c.length.has_value() != c.scale.has_value();
  }
  static constexpr CrossRule<arm::SegmentLengthChange> kCrossRules[] = {
      {"length", "exactly one of length and scale must be given", one_of}};
};

template <>
struct Described<arm::JointLockChange> {
  static constexpr const char* kName = "jointLockChange";
  static constexpr const char* kDoc = "A joint stuck at an angle (JointSpec::locked_at).";
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(c.joint, Field("joint", g, "an active joint's name").required());
    visit(c.angle, Field("angle", g, "where it stays, within its limits")
                       .unit("rad")
                       .required()
                       .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
  }
};

template <>
struct Described<arm::JointGainChange> {
  static constexpr const char* kName = "jointGainChange";
  static constexpr const char* kDoc = "A changed motor: executed motion = gain x command.";
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(c.joint, Field("joint", g, "an active joint's name").required());
    visit(c.gain,
          Field("gain", g, "0.5 a weak motor, -1 a reversed one").required().in_closed(-10, 10));
  }
};

template <>
struct Described<arm::JointLimitsChange> {
  static constexpr const char* kName = "jointLimitsChange";
  static constexpr const char* kDoc = "A joint's new range.";
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(c.joint, Field("joint", g, "an active joint's name").required());
    visit(c.min, Field("min", g, "the new lower limit (the range of a joint's limits)")
                     .unit("rad")
                     .required()
                     .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
    visit(c.max, Field("max", g, "the new upper limit, greater than min")
                     .unit("rad")
                     .required()
                     .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
  }
  static constexpr CrossRule<arm::JointLimitsChange> kCrossRules[] = {
      {"max", "must be greater than min",
       [](const arm::JointLimitsChange& c) { return c.min < c.max; }}};
};

template <>
struct Described<arm::SensorRotationChange> {
  static constexpr const char* kName = "sensorRotationChange";
  static constexpr const char* kDoc =
      "A turned sensor: its reading rotated by angle about axis (ArmSpec::sensor_rotation).";
  static bool axis_nonzero(const arm::SensorRotationChange& c) {
    return arm::unit_axis(c.axis).has_value();
  }
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(c.axis, Field("axis", g,
                        "the rotation axis, in the task space's frame: any finite vector but "
                        "zero, of any length (only its direction counts)")
                      .required());
    visit(c.angle, Field("angle", g, "the rotation angle")
                       .unit("rad")
                       .required()
                       .in_closed(-3.141592653589793, 3.141592653589793));
  }
  static constexpr CrossRule<arm::SensorRotationChange> kCrossRules[] = {
      {"axis", "must not be the zero vector", axis_nonzero}};
};

}  // namespace xcsfarm
