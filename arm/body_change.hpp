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
  Eigen::Vector3d axis = Eigen::Vector3d::UnitY();  // any non-zero length
  double angle = 0.0;                               // rad, in [-pi, pi]
};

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
          Field("segment", g, "the segment, from 0 at the shoulder").required().at_least(0));
    visit(c.length, Field("length", g, "its new length; or give scale").unit("m").greater_than(0));
    visit(c.scale, Field("scale", g, "its length times this; or give length").greater_than(0));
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
    visit(c.angle, Field("angle", g, "where it stays, within its limits").unit("rad").required());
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
    visit(c.min, Field("min", g, "the new lower limit").unit("rad").required());
    visit(c.max, Field("max", g, "the new upper limit, greater than min").unit("rad").required());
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
  static bool axis_nonzero(const arm::SensorRotationChange& c) { return c.axis.norm() > 0; }
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(c.axis, Field("axis", g, "the rotation axis, in the task space's frame").required());
    visit(c.angle, Field("angle", g, "the rotation angle")
                       .unit("rad")
                       .required()
                       .in_closed(-3.141592653589793, 3.141592653589793));
  }
  static constexpr CrossRule<arm::SensorRotationChange> kCrossRules[] = {
      {"axis", "must not be the zero vector", axis_nonzero}};
};

}  // namespace xcsfarm
