#include "arm/arm_json.hpp"

#include <utility>

#include "core/fields_json.hpp"

namespace xcsfarm::arm {
namespace {

void prefix_problems(std::vector<InputProblem>& problems, const std::string& prefix) {
  for (auto& p : problems) p.where = prefix + p.where;
}

}  // namespace

ArmSpec arm_spec_from_json(const nlohmann::json& j, const std::string& pointer) {
  ArmSpec spec = read_described<ArmSpec>(j, pointer);
  std::vector<InputProblem> problems = validate(spec);
  prefix_problems(problems, pointer);
  if (!problems.empty()) throw InputError(std::move(problems));
  return spec;
}

nlohmann::json to_json(const ArmSpec& spec) {
  return write_described(spec);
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
