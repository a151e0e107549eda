#include "arm/arm_json.hpp"

#include <utility>

#include "core/json_reader.hpp"

namespace xcsfarm::arm {
namespace {

const std::vector<std::pair<std::string, Axis>> kAxes = {
    {"x", Axis::kX}, {"y", Axis::kY}, {"z", Axis::kZ}};

std::string axis_name(Axis axis) {
  for (const auto& [name, value] : kAxes) {
    if (value == axis) return name;
  }
  return "?";
}

JointSpec read_joint(const nlohmann::json& j, const std::string& at,
                     std::vector<InputProblem>& problems) {
  JointSpec joint;
  JsonReader r(j, at, problems);
  if (!r.ok()) return joint;
  for (const char* required : {"name", "axis", "min", "max"}) {
    if (!r.has(required)) r.problem(required, "is required");
  }
  r.string("name", joint.name);
  r.choice("axis", joint.axis, kAxes);
  r.number("min", joint.min);
  r.number("max", joint.max);
  r.number("length", joint.length, at_least(0));
  r.boolean("active", joint.active);
  r.number("max_velocity", joint.max_velocity, greater_than(0));
  r.finish();
  return joint;
}

void prefix_problems(std::vector<InputProblem>& problems, const std::string& prefix) {
  for (auto& p : problems) p.where = prefix + p.where;
}

}  // namespace

ArmSpec arm_spec_from_json(const nlohmann::json& j, const std::string& pointer) {
  ArmSpec spec = paper7_spec();
  std::vector<InputProblem> problems;
  JsonReader r(j, pointer, problems);
  if (r.ok()) {
    r.string("name", spec.name);
    r.number("velocity_limit", spec.velocity_limit, greater_than(0));
    r.numbers("shoulder_in_view", spec.shoulder_in_view, 3);
    if (const nlohmann::json* joints = r.field("joints"); joints == nullptr) {
      r.problem("joints", "is required");
    } else if (!joints->is_array()) {
      r.problem("joints", "must be an array of joint objects, not " + json_type_name(*joints));
    } else {
      spec.joints.clear();
      for (std::size_t i = 0; i < joints->size(); ++i) {
        spec.joints.push_back(
            read_joint((*joints)[i], r.pointer_to("joints") + "/" + std::to_string(i), problems));
      }
    }
    r.finish();
  }
  if (problems.empty()) {
    problems = validate(spec);
    prefix_problems(problems, pointer);
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return spec;
}

nlohmann::json to_json(const ArmSpec& spec) {
  nlohmann::json joints = nlohmann::json::array();
  for (const JointSpec& joint : spec.joints) {
    nlohmann::json o = {{"name", joint.name},     {"axis", axis_name(joint.axis)},
                        {"min", joint.min},       {"max", joint.max},
                        {"length", joint.length}, {"active", joint.active}};
    if (joint.max_velocity > 0) o["max_velocity"] = joint.max_velocity;
    joints.push_back(std::move(o));
  }
  return {{"name", spec.name},
          {"velocity_limit", spec.velocity_limit},
          {"shoulder_in_view",
           {spec.shoulder_in_view.x(), spec.shoulder_in_view.y(), spec.shoulder_in_view.z()}},
          {"joints", std::move(joints)}};
}

ArmSpec load_arm_file(const std::string& path) {
  const nlohmann::json j = read_json_file(path, "arm file");
  try {
    return arm_spec_from_json(j);
  } catch (const InputError& e) {
    std::vector<InputProblem> problems = e.problems();
    prefix_problems(problems, path + ": ");
    throw InputError(std::move(problems));
  }
}

ArmSpec builtin_arm(const std::string& name, const std::string& where) {
  if (name == "paper7") return paper7_spec();
  if (name == "paper2dof") {
    ArmSpec spec = with_active_joints(paper7_spec(), {"q1", "q4"});
    spec.name = name;
    return spec;
  }
  if (name == "paper3dof") {
    ArmSpec spec = with_active_joints(paper7_spec(), {"q1", "q2", "q4"});
    spec.name = name;
    return spec;
  }
  throw InputError(
      where,
      "must be a built-in arm (paper7, paper2dof, paper3dof) or a file, not \"" + name + "\"");
}

}  // namespace xcsfarm::arm
