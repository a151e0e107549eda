#include "engine/trial_config.hpp"

#include <filesystem>
#include <memory>
#include <utility>

#include "arm/arm_json.hpp"
#include "core/json_reader.hpp"

namespace xcsfarm::engine {
namespace {

const std::vector<std::pair<std::string, arm::TaskSpace>> kSpaces = {
    {"cartesian", arm::TaskSpace::kCartesian}, {"egocentric", arm::TaskSpace::kEgocentric}};
const std::vector<std::pair<std::string, LearnerKind>> kLearners = {
    {"xcsf", LearnerKind::kXcsf}, {"oracle", LearnerKind::kOracle}};
const std::vector<std::pair<std::string, LengthUnit>> kUnits = {{"cm", LengthUnit::kCentimetre},
                                                                {"m", LengthUnit::kMetre}};
const std::vector<std::pair<std::string, arm::NoiseBasis>> kBases = {
    {"command_range", arm::NoiseBasis::kCommandRange},
    {"joint_range", arm::NoiseBasis::kJointRange}};

// Runs `read`, moving the problems of an InputError it throws into `problems`.
template <typename F>
void collect(std::vector<InputProblem>& problems, F read) {
  try {
    read();
  } catch (const InputError& e) {
    problems.insert(problems.end(), e.problems().begin(), e.problems().end());
  }
}

// Reads the arm file `path` that the field `at` names. Its problems are reported at `at`, the
// field in the configuration, with the file and the pointer inside the file in the rule:
// "/arm: arm file configs/arms/x.json: /joints: is required".
void read_arm_file(const std::string& path, const std::string& at, arm::ArmSpec& out,
                   std::vector<InputProblem>& problems) {
  nlohmann::json file;
  try {
    file = read_json_file(path, "arm file");  // its one problem names the path itself
  } catch (const InputError& e) {
    for (const InputProblem& p : e.problems()) {
      problems.push_back({at, "arm file " + path + ": " + p.rule});
    }
    return;
  }
  try {
    out = arm::arm_spec_from_json(file);
  } catch (const InputError& e) {
    for (const InputProblem& p : e.problems()) {
      problems.push_back({at, "arm file " + path + ": " + p.where + ": " + p.rule});
    }
  }
}

void read_arm(const nlohmann::json& j, const std::string& at, const std::string& base_dir,
              arm::ArmSpec& out, std::vector<InputProblem>& problems) {
  if (j.is_object()) {
    collect(problems, [&] { out = arm::arm_spec_from_json(j, at); });
    return;
  }
  if (!j.is_string()) {
    problems.push_back(
        {at, "must be a built-in arm name, an arm file path, or an arm object, not " +
                 json_type_name(j)});
    return;
  }
  const std::string value = j.get<std::string>();
  if (value == "paper7" || value == "paper2dof" || value == "paper3dof") {
    out = arm::builtin_arm(value, at);
    return;
  }
  std::filesystem::path path(value);
  if (path.is_relative()) path = std::filesystem::path(base_dir) / path;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    problems.push_back({at,
                        "is neither a built-in arm (paper7, paper2dof, paper3dof) nor an "
                        "existing arm file: \"" +
                            path.string() + "\""});
    return;
  }
  read_arm_file(path.string(), at, out, problems);
}

void read_noise(JsonReader& parent, arm::MotorNoiseOptions& noise,
                std::vector<InputProblem>& problems) {
  const nlohmann::json* j = parent.field("noise");
  if (j == nullptr) return;
  JsonReader r(*j, parent.pointer_to("noise"), problems);
  r.number("fraction", noise.fraction, in_closed(0, 1));
  r.choice("basis", noise.basis, kBases);
  r.boolean("before_limit", noise.before_limit);
  r.finish();
}

void read_controller(JsonReader& parent, arm::ControllerOptions& c,
                     std::vector<InputProblem>& problems) {
  const nlohmann::json* j = parent.field("controller");
  if (j == nullptr) return;
  JsonReader r(*j, parent.pointer_to("controller"), problems);
  r.number("relative_cutoff", c.inverse.relative_cutoff, in_half_open(0, 1));
  r.number("absolute_cutoff", c.inverse.absolute_cutoff, at_least(0));
  r.number("damping", c.inverse.damping, at_least(0));
  r.boolean("limit_aware", c.limit_aware);
  r.finish();
}

void read_babbling(JsonReader& parent, BabblingOptions& b, std::vector<InputProblem>& problems) {
  const nlohmann::json* j = parent.field("babbling");
  if (j == nullptr) return;
  JsonReader r(*j, parent.pointer_to("babbling"), problems);
  r.number("reach_distance", b.reach_distance, in_half_open(0, 1));
  r.integer("max_steps", b.max_steps, at_least(1));
  r.finish();
}

void read_test(JsonReader& parent, TestOptions& t, std::vector<InputProblem>& problems) {
  const nlohmann::json* j = parent.field("test");
  if (j == nullptr) return;
  JsonReader r(*j, parent.pointer_to("test"), problems);
  r.integer("interval", t.interval, at_least(1));
  r.integer("tasks", t.tasks, in_closed(1, 1e7));
  r.number("start_margin", t.start_margin,
           [](double v) { return (v >= 0 && v < 0.5) ? "" : std::string("must be in [0, 0.5)"); });
  r.number("goal_offset", t.goal_offset, in_closed(0, 1));
  r.number("success_distance", t.success_distance, in_half_open(0, 1));
  r.integer("max_steps", t.max_steps, in_closed(1, 1e6));
  r.boolean("noise", t.noise);
  r.finish();
}

void read_movement(JsonReader& parent, MovementOptions& m, std::vector<InputProblem>& problems) {
  const nlohmann::json* j = parent.field("movement");
  if (j == nullptr) return;
  JsonReader r(*j, parent.pointer_to("movement"), problems);
  r.boolean("enabled", m.enabled);
  if (const nlohmann::json* start = r.field("start"); start != nullptr) {
    if (!start->is_array()) {
      r.problem("start", "must be an array of angles (rad), one per active joint");
    } else {
      std::vector<double> values(start->size());
      if (r.numbers("start", values, static_cast<int>(start->size()))) m.start = values;
    }
  }
  r.numbers("goal", m.goal, 3);
  r.integer("steps", m.steps, in_closed(1, 1e7));
  r.integer("switch_at", m.switch_at, at_least(0));
  r.string("joint", m.joint);
  r.number("angle", m.angle);
  r.boolean("noise", m.noise);
  r.finish();
}

// Rules that involve more than one field.
void cross_check(const TrialConfig& c, const std::string& pointer,
                 std::vector<InputProblem>& problems) {
  if (c.iterations % c.test.interval != 0) {
    problems.push_back({pointer + "/iterations", "must be a multiple of /test/interval (" +
                                                     std::to_string(c.test.interval) + ")"});
  }
  std::unique_ptr<arm::ArmModel> checked;
  try {
    checked = std::make_unique<arm::ArmModel>(c.arm);
  } catch (const InputError&) {
    return;  // the arm's own problems are reported where it was read
  }
  const arm::ArmModel& model = *checked;
  if (c.movement.enabled) {
    if (model.active_index(c.movement.joint) < 0) {
      problems.push_back({pointer + "/movement/joint",
                          "names no active joint of the arm: \"" + c.movement.joint + "\""});
    }
    if (!c.movement.start.empty() && static_cast<int>(c.movement.start.size()) != model.dof()) {
      problems.push_back({pointer + "/movement/start", "needs one angle per active joint (" +
                                                           std::to_string(model.dof()) + ")"});
    }
  }
}

}  // namespace

std::string length_unit_name(LengthUnit unit) {
  return unit == LengthUnit::kCentimetre ? "cm" : "m";
}

double length_unit_per_metre(LengthUnit unit) {
  return unit == LengthUnit::kCentimetre ? 100.0 : 1.0;
}

std::string learner_name(LearnerKind kind) {
  return kind == LearnerKind::kXcsf ? "xcsf" : "oracle";
}

TrialConfig trial_config_from_json(const nlohmann::json& j, const std::string& pointer,
                                   const std::string& base_dir) {
  TrialConfig c;
  std::vector<InputProblem> problems;
  JsonReader r(j, pointer, problems);
  if (!r.ok()) throw InputError(std::move(problems));
  if (const nlohmann::json* arm = r.field("arm"); arm != nullptr) {
    read_arm(*arm, r.pointer_to("arm"), base_dir, c.arm, problems);
  }
  r.choice("task_space", c.task_space, kSpaces);
  r.choice("learner", c.learner, kLearners);
  if (const nlohmann::json* x = r.field("xcsf"); x != nullptr) {
    collect(problems, [&] { c.xcsf = learners::xcsf_options_from_json(*x, r.pointer_to("xcsf")); });
  }
  r.choice("learner_length_unit", c.learner_length_unit, kUnits);
  r.integer("iterations", c.iterations, in_closed(0, 1e12));
  read_noise(r, c.noise, problems);
  r.number("null_space_gain", c.null_space_gain, in_closed(0, 1));
  read_controller(r, c.controller, problems);
  read_babbling(r, c.babbling, problems);
  read_test(r, c.test, problems);
  r.integer("record_interval", c.record_interval, at_least(1));
  r.integer("seed", c.seed);
  read_movement(r, c.movement, problems);
  r.finish();
  cross_check(c, pointer, problems);
  if (!problems.empty()) throw InputError(std::move(problems));
  return c;
}

nlohmann::json to_json(const TrialConfig& c) {
  return {
      {"arm", arm::to_json(c.arm)},
      {"task_space", arm::task_space_name(c.task_space)},
      {"learner", learner_name(c.learner)},
      {"xcsf", learners::to_json(c.xcsf)},
      {"learner_length_unit", length_unit_name(c.learner_length_unit)},
      {"iterations", c.iterations},
      {"noise",
       {{"fraction", c.noise.fraction},
        {"basis", arm::noise_basis_name(c.noise.basis)},
        {"before_limit", c.noise.before_limit}}},
      {"null_space_gain", c.null_space_gain},
      {"controller",
       {{"relative_cutoff", c.controller.inverse.relative_cutoff},
        {"absolute_cutoff", c.controller.inverse.absolute_cutoff},
        {"damping", c.controller.inverse.damping},
        {"limit_aware", c.controller.limit_aware}}},
      {"babbling",
       {{"reach_distance", c.babbling.reach_distance}, {"max_steps", c.babbling.max_steps}}},
      {"test",
       {{"interval", c.test.interval},
        {"tasks", c.test.tasks},
        {"start_margin", c.test.start_margin},
        {"goal_offset", c.test.goal_offset},
        {"success_distance", c.test.success_distance},
        {"max_steps", c.test.max_steps},
        {"noise", c.test.noise}}},
      {"record_interval", c.record_interval},
      {"seed", c.seed},
      {"movement",
       {{"enabled", c.movement.enabled},
        {"start", c.movement.start},
        {"goal", {c.movement.goal.x(), c.movement.goal.y(), c.movement.goal.z()}},
        {"steps", c.movement.steps},
        {"switch_at", c.movement.switch_at},
        {"joint", c.movement.joint},
        {"angle", c.movement.angle},
        {"noise", c.movement.noise}}},
  };
}

}  // namespace xcsfarm::engine
