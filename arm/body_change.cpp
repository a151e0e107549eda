#include "arm/body_change.hpp"

#include <array>
#include <cmath>
#include <optional>
#include <utility>

#include "core/fields_json.hpp"
#include "core/fields_schema.hpp"

namespace xcsfarm::arm {
namespace {

constexpr std::array<std::pair<const char*, BodyChangeKind>, 8> kKinds = {{
    {"tool", BodyChangeKind::kTool},
    {"segment_length", BodyChangeKind::kSegmentLength},
    {"joint_lock", BodyChangeKind::kJointLock},
    {"joint_gain", BodyChangeKind::kJointGain},
    {"joint_limits", BodyChangeKind::kJointLimits},
    {"sensor_offset", BodyChangeKind::kSensorOffset},
    {"sensor_rotation", BodyChangeKind::kSensorRotation},
    {"shoulder_shift", BodyChangeKind::kShoulderShift},
}};

// Calls `f` with the described struct that holds the parameters of `c`'s kind (none for the
// vector kinds).
template <typename Change, typename F>
void with_parameters(Change& c, F&& f) {
  switch (c.kind) {
    case BodyChangeKind::kSegmentLength:
      f(c.segment_length);
      break;
    case BodyChangeKind::kJointLock:
      f(c.joint_lock);
      break;
    case BodyChangeKind::kJointGain:
      f(c.joint_gain);
      break;
    case BodyChangeKind::kJointLimits:
      f(c.joint_limits);
      break;
    case BodyChangeKind::kSensorRotation:
      f(c.sensor_rotation);
      break;
    default:
      break;
  }
}

bool is_vector_kind(BodyChangeKind kind) {
  return kind == BodyChangeKind::kTool || kind == BodyChangeKind::kSensorOffset ||
         kind == BodyChangeKind::kShoulderShift;
}

std::string kind_list() {
  std::string out;
  for (const auto& [name, kind] : kKinds) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

template <typename T>
void read_part(const nlohmann::json& j, const std::string& at, T& out,
               std::vector<InputProblem>& problems) {
  try {
    out = read_described<T>(j, at);
  } catch (const InputError& e) {
    problems.insert(problems.end(), e.problems().begin(), e.problems().end());
  }
}

// The index into spec.joints of segment `segment` (of positive length, from the shoulder), or -1.
int segment_joint(const ArmSpec& spec, int segment) {
  int seen = 0;
  for (std::size_t i = 0; i < spec.joints.size(); ++i) {
    if (!(spec.joints[i].length > 0)) continue;
    if (seen++ == segment) return static_cast<int>(i);
  }
  return -1;
}

int segment_count(const ArmSpec& spec) {
  int count = 0;
  for (const JointSpec& j : spec.joints) count += j.length > 0 ? 1 : 0;
  return count;
}

// The index into spec.joints of the active joint `name`, or -1 with a problem at `at`.
int active_joint(const ArmSpec& spec, const std::string& name, const std::string& at,
                 std::vector<InputProblem>& problems) {
  for (std::size_t i = 0; i < spec.joints.size(); ++i) {
    if (spec.joints[i].name != name) continue;
    if (spec.joints[i].active) return static_cast<int>(i);
    problems.push_back({at, "names an inactive joint (fixed at its centre): \"" + name + "\""});
    return -1;
  }
  problems.push_back({at, "names no joint of the arm: \"" + name + "\""});
  return -1;
}

}  // namespace

std::optional<Eigen::Vector3d> unit_axis(const Eigen::Vector3d& axis) {
  if (!axis.allFinite()) return std::nullopt;
  // Where the squared norm is a normal number, axis.normalized() is right, and it is what earlier
  // engines used: the same bits (configs/adaptation/camera_rotation.json's [0, 1, 0] among them).
  if (std::isnormal(axis.squaredNorm())) return axis.normalized();
  // The squared norm overflowed (1e200: normalized() gave the zero vector), underflowed (1e-320:
  // it was refused as zero) or lost precision as a subnormal: scaled by its largest-magnitude
  // component the axis has a norm in [1, sqrt(3)].
  const double largest = axis.cwiseAbs().maxCoeff();
  if (!(largest > 0)) return std::nullopt;
  return (axis / largest).normalized();
}

std::string body_change_name(BodyChangeKind kind) {
  for (const auto& [name, k] : kKinds) {
    if (k == kind) return name;
  }
  return "?";
}

BodyChange body_change_from_json(const nlohmann::json& j, const std::string& at,
                                 std::vector<InputProblem>& problems) {
  BodyChange change;
  if (!j.is_object() || j.size() != 1) {
    problems.push_back(
        {at, "must be an object with exactly one key, the change (" + kind_list() + ")"});
    return change;
  }
  const std::string key = j.begin().key();
  const nlohmann::json& value = j.begin().value();
  const std::string where = at + "/" + pointer_token(key);
  bool known = false;
  for (const auto& [name, kind] : kKinds) {
    if (key == name) {
      change.kind = kind;
      known = true;
    }
  }
  if (!known) {
    problems.push_back({where, "is not a body change (one of " + kind_list() + ")"});
    return change;
  }
  if (is_vector_kind(change.kind)) {
    bool ok = value.is_array() && value.size() == 3;
    for (std::size_t i = 0; ok && i < 3; ++i) ok = value[i].is_number();
    if (!ok) {
      problems.push_back({where, "must be an array of three finite numbers (m)"});
      return change;
    }
    // Each component finite and within the arm's positions' range, named by its own pointer.
    for (std::size_t i = 0; i < 3; ++i) {
      const double v = value[i].get<double>();
      const std::string element = where + "/" + std::to_string(i);
      if (!std::isfinite(v)) {
        problems.push_back({element, "must be a finite number"});
      } else if (!kVectorChangeRange.contains(v)) {
        problems.push_back(
            {element, kVectorChangeRange.rule() + " (m; got " + format_number(v) + ")"});
      } else {
        change.vector[static_cast<Eigen::Index>(i)] = v;
      }
    }
    return change;
  }
  with_parameters(change, [&](auto& part) { read_part(value, where, part, problems); });
  return change;
}

nlohmann::json to_json(const BodyChange& c) {
  const std::string key = body_change_name(c.kind);
  if (is_vector_kind(c.kind)) {
    return {{key, nlohmann::json::array({c.vector.x(), c.vector.y(), c.vector.z()})}};
  }
  nlohmann::json out;
  with_parameters(c, [&](const auto& part) { out = {{key, write_described(part)}}; });
  return out;
}

ArmSpec apply_body_change(const ArmSpec& spec, const BodyChange& c, const std::string& pointer,
                          std::vector<InputProblem>& problems) {
  const std::size_t before = problems.size();
  const std::string at = pointer + "/" + body_change_name(c.kind);
  ArmSpec out = spec;
  switch (c.kind) {
    case BodyChangeKind::kTool:
      out.tool = c.vector;
      break;
    case BodyChangeKind::kSensorOffset:
      out.sensor_offset = c.vector;
      break;
    case BodyChangeKind::kShoulderShift:
      out.shoulder_in_view += c.vector;
      break;
    case BodyChangeKind::kSensorRotation: {
      const std::optional<Eigen::Vector3d> axis = unit_axis(c.sensor_rotation.axis);
      if (!axis) {
        problems.push_back({at + "/axis", "must be finite and not the zero vector"});
        break;
      }
      out.sensor_rotation = *axis * c.sensor_rotation.angle;
      break;
    }
    case BodyChangeKind::kSegmentLength: {
      const int j = segment_joint(spec, c.segment_length.segment);
      if (j < 0) {
        problems.push_back({at + "/segment", "names no segment of the arm (it has " +
                                                 std::to_string(segment_count(spec)) +
                                                 " of positive length, from 0)"});
        break;
      }
      double& length = out.joints[static_cast<std::size_t>(j)].length;
      length = c.segment_length.length ? *c.segment_length.length
                                       : length * c.segment_length.scale.value_or(1.0);
      break;
    }
    case BodyChangeKind::kJointLock: {
      const int j = active_joint(spec, c.joint_lock.joint, at + "/joint", problems);
      if (j < 0) break;
      JointSpec& joint = out.joints[static_cast<std::size_t>(j)];
      if (!(c.joint_lock.angle >= joint.min && c.joint_lock.angle <= joint.max)) {
        problems.push_back({at + "/angle", "must be within the joint's limits [" +
                                               format_number(joint.min) + ", " +
                                               format_number(joint.max) + "]"});
        break;
      }
      joint.locked_at = c.joint_lock.angle;
      break;
    }
    case BodyChangeKind::kJointGain: {
      const int j = active_joint(spec, c.joint_gain.joint, at + "/joint", problems);
      if (j >= 0) out.joints[static_cast<std::size_t>(j)].gain = c.joint_gain.gain;
      break;
    }
    case BodyChangeKind::kJointLimits: {
      const int j = active_joint(spec, c.joint_limits.joint, at + "/joint", problems);
      if (j < 0) break;
      JointSpec& joint = out.joints[static_cast<std::size_t>(j)];
      joint.min = c.joint_limits.min;
      joint.max = c.joint_limits.max;
      if (joint.locked_at && !(*joint.locked_at >= joint.min && *joint.locked_at <= joint.max)) {
        problems.push_back({at, "leaves the joint's lock angle (" +
                                    format_number(*joint.locked_at) + ") outside its limits"});
      }
      break;
    }
  }
  if (problems.size() == before) {
    for (const InputProblem& p : validate(out)) {
      problems.push_back({at, "makes the arm invalid: " + p.where + " " + p.rule});
    }
  }
  return problems.size() == before ? out : spec;
}

void BodyChangeCodec::read(const nlohmann::json& j, const std::string& pointer, const ReadContext&,
                           BodyChange& out, std::vector<InputProblem>& problems) {
  out = body_change_from_json(j, pointer, problems);
}

nlohmann::json BodyChangeCodec::schema(SchemaBuilder& b) {
  if (!b.defined("bodyChange")) {
    const nlohmann::json vector = {
        {"type", "array"},
        {"items",
         {{"type", "number"},
          {"minimum", kVectorChangeRange.min},
          {"maximum", kVectorChangeRange.max}}},
        {"minItems", 3},
        {"maxItems", 3},
        {"description",
         "m, in the frame the change names; each element in " + kVectorChangeRange.text()}};
    auto one = [](const std::string& key, nlohmann::json value, const std::string& doc) {
      value["description"] = doc;
      return nlohmann::json{{"type", "object"},
                            {"properties", {{key, std::move(value)}}},
                            {"required", {key}},
                            {"additionalProperties", false}};
    };
    nlohmann::json kinds = nlohmann::json::array();
    kinds.push_back(one("tool", vector,
                        "a held tool: the end effector extended by this vector in the last "
                        "joint's frame (m)"));
    kinds.push_back(one("segment_length", b.object_ref<SegmentLengthChange>(),
                        "a segment's length set or scaled"));
    kinds.push_back(one("joint_lock", b.object_ref<JointLockChange>(), "a stuck joint"));
    kinds.push_back(one("joint_gain", b.object_ref<JointGainChange>(), "a changed motor"));
    kinds.push_back(one("joint_limits", b.object_ref<JointLimitsChange>(), "a joint's new range"));
    kinds.push_back(
        one("sensor_offset", vector, "a displaced sensor: the reading taken from p + offset (m)"));
    kinds.push_back(
        one("sensor_rotation", b.object_ref<SensorRotationChange>(), "a turned sensor"));
    kinds.push_back(one("shoulder_shift", vector,
                        "the shoulder moved in the egocentric view frame (m, added to "
                        "shoulder_in_view)"));
    b.define("bodyChange",
             {{"description",
               "A body change (arm/body_change.hpp): an object with exactly one key, the kind."},
              {"oneOf", kinds}});
  }
  return SchemaBuilder::ref("bodyChange");
}

}  // namespace xcsfarm::arm
