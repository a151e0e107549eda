// xcsf-arm arm: forward kinematics and Jacobians of an arm at one posture, as JSON. The quick check
// of an arm description before spending hours on a study.

#include <iostream>
#include <nlohmann/json.hpp>

#include "arm/arm_json.hpp"
#include "arm/task_space.hpp"
#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"

namespace xcsfarm::cli {
namespace {

struct ArmFlags {
  std::string arm = "paper7";
  std::string q;
};

nlohmann::json rows(const arm::Jacobian& j) {
  nlohmann::json out = nlohmann::json::array();
  for (int r = 0; r < j.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < j.cols(); ++c) row.push_back(j(r, c));
    out.push_back(std::move(row));
  }
  return out;
}

nlohmann::json vec(const Eigen::Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}

int run_arm(const ArmFlags& flags) {
  const arm::ArmModel model(resolve_arm(flags.arm, "--arm"));
  const std::vector<double> values = parse_number_list(flags.q, "--q");
  if (static_cast<int>(values.size()) != model.dof()) {
    throw InputError("--q", "needs one angle per active joint: " + std::to_string(model.dof()) +
                                " for arm \"" + model.name() + "\" (got " +
                                std::to_string(values.size()) + ")");
  }
  arm::JointVector q(model.dof());
  for (int i = 0; i < model.dof(); ++i) q[i] = values[static_cast<std::size_t>(i)];

  Eigen::Vector3d cartesian, egocentric;
  arm::Jacobian j_cartesian, j_egocentric;
  arm::task_kinematics(model, arm::TaskSpace::kCartesian, q, cartesian, &j_cartesian);
  arm::task_kinematics(model, arm::TaskSpace::kEgocentric, q, egocentric, &j_egocentric);

  nlohmann::json limits = nlohmann::json::object();
  nlohmann::json joints = nlohmann::json::array();
  bool within = true;
  for (int i = 0; i < model.dof(); ++i) {
    const auto& joint = model.active_joint(i);
    joints.push_back(joint.name);
    limits[joint.name] = {
        {"min", joint.min}, {"max", joint.max}, {"max_velocity", model.max_velocity()[i]}};
    within = within && q[i] >= joint.min && q[i] <= joint.max;
  }
  if (!within) std::cerr << "xcsf-arm: warning: the posture lies outside the joint limits\n";
  const nlohmann::json out = {{"arm", model.name()},
                              {"joints", joints},
                              {"q", values},
                              {"within_limits", within},
                              {"length", model.length()},
                              {"cartesian", vec(cartesian)},
                              {"egocentric", vec(egocentric)},
                              {"jacobian_cartesian", rows(j_cartesian)},
                              {"jacobian_egocentric", rows(j_egocentric)},
                              {"limits", limits}};
  std::cout << out.dump(2) << "\n";
  return kExitOk;
}

}  // namespace

void add_arm_command(CLI::App& app, std::function<int()>& action) {
  auto flags = std::make_shared<ArmFlags>();
  CLI::App* cmd = app.add_subcommand(
      "arm", "Print the end effector (Cartesian and egocentric) and both Jacobians at a posture");
  cmd->add_option(
         "--arm", flags->arm,
         "Arm file (JSON, see configs/arms/) or built-in arm: paper7, paper2dof, paper3dof")
      ->default_val("paper7");
  cmd->add_option("--q", flags->q, "Joint angles in rad, one per active joint: q1,q2,...")
      ->required();
  cmd->callback([flags, &action] { action = [flags] { return run_arm(*flags); }; });
}

}  // namespace xcsfarm::cli
