// xcsf-arm reach: one reaching movement controlled by the arm's analytic Jacobian (the oracle
// learner of engine/learner.hpp: a single local model of weight 1), with the centre constraint and,
// optionally, a switch to preferring one joint angle (the protocol of the paper's section 4.4
// without learning). A demonstration of the arm and the controller, and the ceiling any learnt
// model can reach on the same movement.

#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "arm/controller.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"
#include "core/local_models.hpp"
#include "engine/control_step.hpp"
#include "engine/files.hpp"
#include "engine/learner.hpp"
#include "engine/outputs.hpp"
#include "engine/stop.hpp"

namespace xcsfarm::cli {
namespace {

// The most control steps of one movement, as a trial's /movement/steps: the trace is held in
// memory and written as JSON.
constexpr int kMaxReachSteps = 10'000'000;

struct ReachFlags {
  std::string arm = "paper7";
  std::string space = "cartesian";
  std::string start;  // default: q = 0 clamped to the limits
  std::string goal = "0.25,0,-0.70";
  int steps = 1000;
  double gain = 0.1;
  double noise = 0.0;
  std::string noise_basis = "command_range";
  std::uint64_t seed = 1;
  std::string prefer;  // "q6=-1.4"
  int switch_at = 500;
  std::string trace;
};

arm::JointVector to_joints(const std::vector<double>& v) {
  arm::JointVector q(static_cast<int>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) q[static_cast<int>(i)] = v[i];
  return q;
}

int run_reach(const ReachFlags& f) {
  engine::OutputCheck outputs;
  std::error_code ec;
  if (std::filesystem::is_regular_file(f.arm, ec)) outputs.input("--arm", f.arm);
  outputs.output("--trace", f.trace);
  outputs.verify();
  const arm::ArmModel model(resolve_arm(f.arm, "--arm"));
  const arm::TaskSpace space = arm::parse_task_space(f.space, "--task-space");
  if (f.steps < 1 || f.steps > kMaxReachSteps) {
    throw InputError("--steps", "must be in [1, " + std::to_string(kMaxReachSteps) + "] (got " +
                                    std::to_string(f.steps) + ")");
  }
  if (!(f.gain >= 0 && f.gain <= 1)) throw InputError("--gain", "must be in [0, 1]");
  if (!(f.noise >= 0 && f.noise <= 1)) throw InputError("--noise", "must be in [0, 1]");
  arm::MotorNoiseOptions noise_options;
  noise_options.fraction = f.noise;
  if (const auto basis = enum_from_name<arm::NoiseBasis>(f.noise_basis)) {
    noise_options.basis = *basis;
  } else {
    throw InputError("--noise-basis", "must be one of " + enum_name_list<arm::NoiseBasis>());
  }

  arm::JointVector q = arm::JointVector::Zero(model.dof());
  if (!f.start.empty()) {
    const auto v = parse_number_list(f.start, "--start");
    if (static_cast<int>(v.size()) != model.dof()) {
      throw InputError("--start",
                       "needs one angle per active joint (" + std::to_string(model.dof()) + ")");
    }
    q = to_joints(v);
    for (int i = 0; i < model.dof(); ++i) {
      if (q[i] >= model.lower()[i] && q[i] <= model.upper()[i]) continue;
      throw InputError("--start", "element " + std::to_string(i + 1) + " (" +
                                      model.active_joint(i).name + " = " + format_number(q[i]) +
                                      ") must be within the joint's limits [" +
                                      format_number(model.lower()[i]) + ", " +
                                      format_number(model.upper()[i]) + "]");
    }
  }
  q = model.clamp(q);  // locked joints at their lock angles
  const auto g = parse_number_list(f.goal, "--goal");
  if (g.size() != 3) throw InputError("--goal", "needs 3 Cartesian coordinates in m");
  const Eigen::Vector3d goal_cartesian(g[0], g[1], g[2]);

  arm::SecondaryTask centre = arm::SecondaryTask::centre(model, f.gain);
  arm::SecondaryTask switched = centre;
  if (!f.prefer.empty()) {
    const auto eq = f.prefer.find('=');
    if (eq == std::string::npos) throw InputError("--prefer", "must look like q6=-1.4");
    const auto angle = parse_number_list(f.prefer.substr(eq + 1), "--prefer");
    if (angle.size() != 1) throw InputError("--prefer", "must look like q6=-1.4");
    switched.prefer(model, f.prefer.substr(0, eq), angle[0], "--prefer");
  }

  const auto started = std::chrono::steady_clock::now();
  const arm::Controller controller(model);
  engine::TrialConfig oracle;  // the analytic Jacobian in this task space
  oracle.learner = engine::LearnerKind::kOracle;
  oracle.task_space = space;
  const std::unique_ptr<engine::KinematicsLearner> learner = engine::make_learner(model, oracle);
  const std::unique_ptr<engine::LearnerWorkspace> ws = learner->make_workspace();
  const engine::Plant plant{model, space, controller};
  arm::MotorNoise noise(model, noise_options);
  Rng rng(f.seed);
  LocalModelSet models(3, model.dof());
  arm::MotorStep step;
  const Eigen::Vector3d goal = arm::to_task(model, space, goal_cartesian);
  const double tolerance = 0.05 * model.length();
  Eigen::Vector3d xi, cartesian, previous;
  arm::task_kinematics(model, space, q, xi, nullptr, &previous);
  const Eigen::Vector3d start_cartesian = previous;
  double travelled = 0.0, travelled_to_goal = 0.0, displacement_to_goal = 0.0, max_speed = 0.0;
  int reached_at = -1;
  nlohmann::json trace = nlohmann::json::array();
  engine::install_stop_handlers();
  for (int t = 0; t < f.steps; ++t) {
    engine::check_stop_every(t, 1024);
    arm::task_kinematics(model, space, q, xi, nullptr, &cartesian);
    const double distance = (goal_cartesian - cartesian).norm();
    if (reached_at < 0 && distance < tolerance) {
      reached_at = t;
      travelled_to_goal = travelled;
      displacement_to_goal = (cartesian - start_cartesian).norm();
    }
    if (!f.trace.empty()) {
      trace.push_back({{"t", t},
                       {"q", std::vector<double>(q.data(), q.data() + q.size())},
                       {"cartesian", {cartesian.x(), cartesian.y(), cartesian.z()}},
                       {"distance", distance}});
    }
    const arm::SecondaryTask& task = (!f.prefer.empty() && t >= f.switch_at) ? switched : centre;
    engine::control_step(plant, *learner, *ws, task, q, xi, goal, f.noise > 0 ? &noise : nullptr,
                         &rng, models, step);
    max_speed = std::max(max_speed, step.commanded.cwiseAbs().maxCoeff());
    q = step.posture;
    arm::task_kinematics(model, space, q, xi, nullptr, &cartesian);
    travelled += (cartesian - previous).norm();
    previous = cartesian;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const double straight = (goal_cartesian - start_cartesian).norm();
  const nlohmann::json out = {
      {"arm", model.name()},
      {"task_space", arm::task_space_name(space)},
      {"goal_cartesian", {goal_cartesian.x(), goal_cartesian.y(), goal_cartesian.z()}},
      {"goal_task", {goal.x(), goal.y(), goal.z()}},
      {"steps", f.steps},
      {"reached_at", reached_at < 0 ? nlohmann::json(nullptr) : nlohmann::json(reached_at)},
      {"final_distance", (goal_cartesian - previous).norm()},
      {"final_q", std::vector<double>(q.data(), q.data() + q.size())},
      // Until the goal was first within 5 % of the arm length: the straight-line distance from the
      // start to where the end effector was then, over the distance it travelled (over the whole
      // movement when it never got there).
      {"path_efficiency",
       reached_at < 0 ? (travelled > 0 ? straight / travelled : 0.0)
                      : (travelled_to_goal > 0 ? displacement_to_goal / travelled_to_goal : 1.0)},
      {"max_commanded_velocity", max_speed},
      {"seconds", seconds}};
  if (!f.trace.empty()) engine::write_file_atomically(f.trace, trace.dump() + "\n");
  std::cout << out.dump(2) << "\n";
  return kExitOk;
}

}  // namespace

void add_reach_command(CLI::App& app, std::function<int()>& action) {
  auto f = std::make_shared<ReachFlags>();
  CLI::App* cmd = app.add_subcommand(
      "reach", "Reach a goal with the analytic Jacobian (oracle) and the centre constraint");
  cmd->add_option("--arm", f->arm, "Arm file or built-in arm")->default_val("paper7");
  cmd->add_option("--task-space", f->space, "cartesian or egocentric")->default_val("cartesian");
  cmd->add_option("--start", f->start, "Start posture in rad, one per active joint (default 0)");
  cmd->add_option("--goal", f->goal, "Goal in Cartesian m (shoulder frame)")
      ->default_val("0.25,0,-0.70");
  add_integer_option(cmd, "--steps", f->steps, "Control steps")->default_val(1000);
  cmd->add_option("--gain", f->gain, "Null-space gain s of the secondary task")->default_val(0.1);
  cmd->add_option("--noise", f->noise, "Motor noise fraction (0: off; the paper's is 0.05)")
      ->default_val(0.0);
  cmd->add_option("--noise-basis", f->noise_basis, "command_range or joint_range")
      ->default_val("command_range");
  add_integer_option(cmd, "--seed", f->seed, "Seed of the motor noise")->default_val(1);
  cmd->add_option("--prefer", f->prefer, "Switch to preferring a joint angle, e.g. q6=-1.4");
  add_integer_option(cmd, "--switch-at", f->switch_at, "Step of the switch to --prefer")
      ->default_val(500);
  cmd->add_option("--trace", f->trace, "Write q(t), the end effector and the distance as JSON");
  cmd->callback([f, &action] { action = [f] { return run_reach(*f); }; });
}

}  // namespace xcsfarm::cli
