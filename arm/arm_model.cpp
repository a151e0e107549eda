#include "arm/arm_model.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <set>
#include <utility>

#include "core/check.hpp"
#include "core/fields_json.hpp"
#include "core/json_reader.hpp"

namespace xcsfarm::arm {

ArmSpec paper7_spec() {
  ArmSpec spec;
  spec.name = "paper7";
  spec.velocity_limit = 0.01;
  spec.shoulder_in_view = {0.15, -0.10, 0.0};
  // name, axis, min, max, length of the following segment (docs/DESIGN.md section 3, paper Fig. 3).
  spec.joints = {
      {"q1", Axis::kY, -1.0, 2.9, 0.00},  // shoulder flexion-extension
      {"q2", Axis::kZ, -1.5, 1.5, 0.00},  // shoulder abduction-adduction
      {"q3", Axis::kX, -1.0, 1.0, 0.40},  // shoulder internal-external rotation; upper arm
      {"q4", Axis::kY, 0.0, 2.8, 0.00},   // elbow flexion-extension
      {"q5", Axis::kX, -0.7, 1.0, 0.35},  // pronation-supination; forearm
      {"q6", Axis::kZ, -1.5, 1.5, 0.00},  // wrist abduction-adduction
      {"q7", Axis::kY, -0.5, 0.7, 0.25},  // wrist flexion-extension; hand
  };
  return spec;
}

namespace {

// "q3", "chain10": built in a buffer and moved in (GCC 12 warns falsely, -Wrestrict and
// -Wstringop-overflow, about concatenating or assigning such short strings once inlined).
std::string numbered(const char* prefix, int number) {
  char text[32];
  std::snprintf(text, sizeof text, "%s%d", prefix, number);
  return std::string(text);
}

}  // namespace

ArmSpec chain_spec(int joints) {
  XCSFARM_CHECK(joints >= 1 && joints <= kMaxJoints, "chain_spec: joints out of range");
  const ArmSpec paper = paper7_spec();
  ArmSpec spec = paper;
  spec.name = numbered("chain", joints);
  spec.joints.clear();
  for (int k = 0; k < joints; ++k) {
    JointSpec joint = paper.joints[static_cast<std::size_t>(k % 7)];
    joint.name = numbered("q", k + 1);
    joint.length = 1.0 / joints;
    spec.joints.push_back(joint);
  }
  return spec;
}

ArmSpec with_active_joints(ArmSpec spec, const std::vector<std::string>& names,
                           const std::string& where) {
  if (names.empty()) throw InputError(where, "must name at least one joint");
  std::set<std::string> wanted(names.begin(), names.end());
  for (const auto& name : names) {
    bool found = false;
    for (const auto& joint : spec.joints) found = found || joint.name == name;
    if (!found) throw InputError(where, "names no joint of the arm: \"" + name + "\"");
  }
  for (auto& joint : spec.joints) joint.active = wanted.count(joint.name) != 0;
  return spec;
}

std::vector<InputProblem> validate(const ArmSpec& spec) {
  // Every number finite and within its table's range (for the vectors, each component), names
  // not empty, axes named: the option tables' rules (Described<ArmSpec>, Described<JointSpec>).
  std::vector<InputProblem> problems = validate_described(spec);
  std::set<std::string> broken;  // pointers with a problem already
  for (const InputProblem& p : problems) broken.insert(p.where);
  auto add = [&problems](std::string where, std::string rule) {
    problems.push_back({std::move(where), std::move(rule)});
  };
  if (spec.sensor_rotation && broken.count("/sensor_rotation") == 0 &&
      !(spec.sensor_rotation->norm() <= std::numbers::pi * (1 + 1e-12))) {
    add("/sensor_rotation", "must have an angle (its norm) of at most pi");
  }
  const auto n = spec.joints.size();
  if (n == 0 || n > static_cast<std::size_t>(kMaxJoints)) {
    add("/joints",
        "must hold 1 to " + std::to_string(kMaxJoints) + " joints (got " + std::to_string(n) + ")");
  }
  std::set<std::string> names;
  int active = 0;
  double total = 0.0;
  bool lengths_valid = true;
  for (std::size_t i = 0; i < n; ++i) {
    const JointSpec& j = spec.joints[i];
    const std::string at = "/joints/" + std::to_string(i);
    const auto fine = [&](const char* key) { return broken.count(at + "/" + key) == 0; };
    if (!j.name.empty() && !names.insert(j.name).second) {
      add(at + "/name", "duplicates the name of an earlier joint (\"" + j.name + "\")");
    }
    const bool limits_valid = fine("min") && fine("max");
    if (limits_valid && !(j.min < j.max)) {
      add(at + "/max", "must be greater than min (min " + format_number(j.min) + ", max " +
                           format_number(j.max) + ")");
    }
    if (fine("length")) {
      total += j.length;
    } else {
      lengths_valid = false;
    }
    if (j.gain && fine("gain") && !j.active) {
      add(at + "/gain", "must be unset on an inactive joint (it never moves)");
    }
    if (j.locked_at && fine("locked_at")) {
      if (!j.active) {
        add(at + "/locked_at", "must be unset on an inactive joint (it is fixed already)");
      } else if (limits_valid && !(*j.locked_at >= j.min && *j.locked_at <= j.max)) {
        add(at + "/locked_at", "must be an angle within min and max (" + format_number(j.min) +
                                   ", " + format_number(j.max) + ")");
      }
    }
    active += j.active ? 1 : 0;
  }
  if (n > 0 && active == 0) add("/joints", "must have at least one active joint");
  if (n > 0 && lengths_valid && !(total > 0)) {
    add("/joints", "segment lengths must add up to more than 0");
  }
  // Relative to the arm: the points the readings are taken from stay within 100 arm lengths.
  if (lengths_valid && total > 0) {
    const auto near_enough = [&](const char* where, const Eigen::Vector3d& v) {
      if (broken.count(where) != 0 || v.norm() <= kMaxArmLengths * total) return;
      add(where, "must be at most " + format_number(kMaxArmLengths) +
                     " arm lengths long (its length is " + format_number(v.norm()) +
                     " m, the arm's " + format_number(total) + " m)");
    };
    near_enough("/shoulder_in_view", spec.shoulder_in_view);
    if (spec.tool) near_enough("/tool", *spec.tool);
    if (spec.sensor_offset) near_enough("/sensor_offset", *spec.sensor_offset);
  }
  return problems;
}

ArmModel::ArmModel(ArmSpec spec) : spec_(std::move(spec)) {
  if (auto problems = validate(spec_); !problems.empty()) throw InputError(std::move(problems));
  active_of_joint_.assign(spec_.joints.size(), -1);
  for (std::size_t i = 0; i < spec_.joints.size(); ++i) {
    length_ += spec_.joints[i].length;
    if (!spec_.joints[i].active) continue;
    active_of_joint_[i] = static_cast<int>(active_.size());
    active_.push_back(static_cast<int>(i));
  }
  const int n = dof();
  lower_.resize(n);
  upper_.resize(n);
  max_velocity_.resize(n);
  for (int i = 0; i < n; ++i) {
    const JointSpec& j = active_joint(i);
    lower_[i] = j.min;
    upper_[i] = j.max;
    max_velocity_[i] = j.max_velocity.value_or(spec_.velocity_limit);
  }
  centre_ = 0.5 * (lower_ + upper_);
  range_ = upper_ - lower_;
  motor_gain_ = JointVector::Ones(n);
  lock_angle_ = centre_;
  locked_.assign(static_cast<std::size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    const JointSpec& j = active_joint(i);
    if (j.gain) motor_gain_[i] = *j.gain;
    if (j.locked_at) {
      locked_[static_cast<std::size_t>(i)] = true;
      lock_angle_[i] = *j.locked_at;
      motor_gain_[i] = 0.0;
      has_locks_ = true;
    }
    has_motor_change_ = has_motor_change_ || j.gain || j.locked_at;
  }
  if (spec_.sensor_rotation) {
    const double angle = spec_.sensor_rotation->norm();
    if (angle > 0) {
      sensor_rotation_ =
          Eigen::AngleAxisd(angle, *spec_.sensor_rotation / angle).toRotationMatrix();
    }
  }
  if (spec_.sensor_offset) sensor_offset_ = *spec_.sensor_offset;
  has_sensor_change_ = spec_.sensor_rotation || spec_.sensor_offset;
}

int ArmModel::active_index(const std::string& name) const {
  for (std::size_t i = 0; i < spec_.joints.size(); ++i) {
    if (spec_.joints[i].name == name) return active_of_joint_[i];
  }
  return -1;
}

double ArmModel::full_angle(int joint, const JointVector& q) const {
  const int a = active_of_joint_[static_cast<std::size_t>(joint)];
  if (a >= 0) return q[a];
  const JointSpec& j = spec_.joints[static_cast<std::size_t>(joint)];
  return 0.5 * (j.min + j.max);
}

JointVector ArmModel::normalise(const JointVector& q) const {
  return (q - lower_).cwiseQuotient(range_);
}

JointVector ArmModel::denormalise(const JointVector& x) const {
  return lower_ + x.cwiseProduct(range_);
}

JointVector ArmModel::clamp(const JointVector& q) const {
  JointVector out(dof());
  for (int i = 0; i < dof(); ++i) {
    const double v = (i < q.size() && std::isfinite(q[i])) ? q[i] : centre_[i];
    out[i] = std::min(std::max(v, lower_[i]), upper_[i]);
  }
  if (has_locks_) {
    for (int i = 0; i < dof(); ++i) {
      if (locked_[static_cast<std::size_t>(i)]) out[i] = lock_angle_[i];
    }
  }
  return out;
}

}  // namespace xcsfarm::arm
