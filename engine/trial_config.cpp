#include "engine/trial_config.hpp"

#include <algorithm>
#include <filesystem>
#include <utility>

#include "arm/arm_json.hpp"
#include "core/fields_json.hpp"
#include "core/fields_schema.hpp"
#include "core/json_reader.hpp"
#include "engine/trial_memory.hpp"

namespace xcsfarm::engine {
namespace {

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

constexpr const char* kBuiltinArms[] = {"paper7", "paper2dof", "paper3dof"};

bool is_builtin_arm(const std::string& name) {
  for (const char* builtin : kBuiltinArms) {
    if (name == builtin) return true;
  }
  return false;
}

}  // namespace

void ArmFieldCodec::read(const nlohmann::json& j, const std::string& at, const ReadContext& ctx,
                         arm::ArmSpec& out, std::vector<InputProblem>& problems) {
  if (j.is_object()) {
    try {
      out = arm::arm_spec_from_json(j, at);
    } catch (const InputError& e) {
      problems.insert(problems.end(), e.problems().begin(), e.problems().end());
    }
    return;
  }
  if (!j.is_string()) {
    problems.push_back(
        {at, "must be a built-in arm name, an arm file path, or an arm object, not " +
                 json_type_name(j)});
    return;
  }
  const std::string value = j.get<std::string>();
  if (is_builtin_arm(value)) {
    out = arm::builtin_arm(value, at);
    return;
  }
  std::filesystem::path path(value);
  if (path.is_relative()) path = std::filesystem::path(ctx.base_dir) / path;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    problems.push_back({at, "names a directory, not an arm file: \"" + path.string() + "\""});
    return;
  }
  if (!std::filesystem::is_regular_file(path, ec)) {
    problems.push_back({at,
                        "is neither a built-in arm (paper7, paper2dof, paper3dof) nor an "
                        "existing arm file: \"" +
                            path.string() + "\""});
    return;
  }
  read_arm_file(path.string(), at, out, problems);
}

nlohmann::json ArmFieldCodec::write(const arm::ArmSpec& spec) {
  return arm::to_json(spec);
}

nlohmann::json ArmFieldCodec::schema(SchemaBuilder& b) {
  if (!b.defined("arm")) {
    nlohmann::json builtins = nlohmann::json::array();
    for (const char* name : kBuiltinArms) builtins.push_back(name);
    const nlohmann::json by_name = {
        {"type", "string"}, {"enum", builtins}, {"description", "A built-in arm."}};
    const nlohmann::json by_path = {
        {"type", "string"},
        {"minLength", 1},
        {"description",
         "An arm file path, relative to the configuration's directory (checked by the engine "
         "only: the file must exist and hold a valid arm)."},
        {"examples", {"configs/arms/paper7.json"}}};
    b.define("arm",
             {{"description", "The arm: a built-in name, an arm file path or an arm object."},
              {"anyOf", {by_name, by_path, b.object_ref<arm::ArmSpec>()}}});
    b.define("armPatch",
             {{"description",
               "An arm in a merge patch: a built-in name or a file path replaces the base's arm; "
               "an object merges into the base's arm when that is an object (then joints may be "
               "omitted), else replaces it and must be a whole arm (checked by the engine only). "
               "Arrays (joints) replace."},
              {"anyOf", {by_name, by_path, b.patch_ref<arm::ArmSpec>()}}});
  }
  return SchemaBuilder::ref("arm");
}

nlohmann::json ArmFieldCodec::patch_schema(SchemaBuilder& b) {
  schema(b);
  return SchemaBuilder::ref("armPatch");
}

std::string length_unit_name(LengthUnit unit) {
  return enum_name(unit);
}

double length_unit_per_metre(LengthUnit unit) {
  return unit == LengthUnit::kCentimetre ? 100.0 : 1.0;
}

std::string learner_name(LearnerKind kind) {
  return enum_name(kind);
}

TrialConfig trial_config_from_json(const nlohmann::json& j, const std::string& pointer,
                                   const std::string& base_dir) {
  return read_described<TrialConfig>(j, pointer, TrialConfig{}, ReadContext{base_dir});
}

nlohmann::json to_json(const TrialConfig& c) {
  return write_described(c);
}

std::vector<std::int64_t> test_iterations(const TrialConfig& c) {
  std::vector<std::int64_t> at;
  for (std::int64_t t = c.test.interval; t <= c.iterations; t += c.test.interval) at.push_back(t);
  if (c.test.after_event_interval > 0) {
    for (const BodyEvent& e : c.events) {
      for (std::int64_t t = e.at; t <= c.iterations && t - e.at <= c.test.after_event_span;
           t += c.test.after_event_interval) {
        at.push_back(t);
      }
    }
  }
  std::sort(at.begin(), at.end());
  at.erase(std::unique(at.begin(), at.end()), at.end());
  return at;
}

std::vector<arm::ArmSpec> bodies(const TrialConfig& c) {
  std::vector<InputProblem> problems;
  std::vector<arm::ArmSpec> out = apply_events(c, "", problems);
  if (!problems.empty()) throw InputError(std::move(problems));
  return out;
}

std::vector<arm::ArmSpec> apply_events(const TrialConfig& c, const std::string& pointer,
                                       std::vector<InputProblem>& problems) {
  std::vector<arm::ArmSpec> out{c.arm};
  for (std::size_t k = 0; k < c.events.size(); ++k) {
    out.push_back(arm::apply_body_change(out.back(), c.events[k].change,
                                         pointer + "/events/" + std::to_string(k) + "/change",
                                         problems));
  }
  return out;
}

nlohmann::json with_stored_defaults(nlohmann::json stored) {
  if (!stored.is_object()) return stored;
  stored["xcsf"] = learners::with_stored_defaults(stored.value("xcsf", nlohmann::json::object()));
  return stored;
}

}  // namespace xcsfarm::engine

namespace xcsfarm {

namespace {
// The arm of `c` when it is valid (its problems are reported where it was read).
std::optional<arm::ArmModel> valid_arm(const engine::TrialConfig& c) {
  if (!arm::validate(c.arm).empty()) return std::nullopt;
  return arm::ArmModel(c.arm);
}
}  // namespace

void Described<engine::TrialConfig>::check(const Config& c, const std::string& pointer,
                                           std::vector<InputProblem>& problems) {
  if (!arm::validate(c.arm).empty()) return;
  for (std::size_t k = 0; k < c.events.size(); ++k) {
    const engine::BodyEvent& e = c.events[k];
    const std::string at = pointer + "/events/" + std::to_string(k);
    if (e.at >= c.iterations) {
      problems.push_back(
          {at + "/at", "must be below /iterations (" + std::to_string(c.iterations) + ")"});
    }
    if (k > 0 && e.at < c.events[k - 1].at) {
      problems.push_back({at + "/at", "must not be below the previous event's (" +
                                          std::to_string(c.events[k - 1].at) + ")"});
    }
    if (e.change.kind == arm::BodyChangeKind::kShoulderShift &&
        c.task_space != arm::TaskSpace::kEgocentric) {
      problems.push_back({at + "/change/shoulder_shift",
                          "has no effect in the cartesian task space (only the egocentric one "
                          "sees the shoulder's place in the view)"});
    }
  }
  // An event whose change did not read has its problems named below it already; applied with
  // defaults in place of what did not read, it would add problems of its own, so the events are
  // applied (and the movement checked) only when every change read.
  const std::size_t before = problems.size();
  for (std::size_t k = 0; k < c.events.size(); ++k) {
    const std::string at = pointer + "/events/" + std::to_string(k) + "/change";
    for (std::size_t p = 0; p < before; ++p) {
      const std::string& where = problems[p].where;
      if (where == at || where.rfind(at + "/", 0) == 0) return;
    }
  }
  const std::vector<arm::ArmSpec> bodies = engine::apply_events(c, pointer, problems);
  // The single movement runs after learning, on the body the last event left (Trial::movement):
  // its start must be a posture of that body. (A locked joint starts at its lock angle.)
  if (!c.movement.enabled || c.movement.start.empty() || problems.size() != before) return;
  const arm::ArmModel body(bodies.back());
  if (static_cast<int>(c.movement.start.size()) != body.dof()) return;  // a cross rule's
  for (int i = 0; i < body.dof(); ++i) {
    const double q = c.movement.start[static_cast<std::size_t>(i)];
    if (q >= body.lower()[i] && q <= body.upper()[i]) continue;
    problems.push_back({pointer + "/movement/start/" + std::to_string(i),
                        "must be within the limits of joint " + body.active_joint(i).name + " [" +
                            format_number(body.lower()[i]) + ", " + format_number(body.upper()[i]) +
                            "]" +
                            (c.events.empty() ? ""
                                              : " on the body the movement runs on, after "
                                                "the events") +
                            " (got " + format_number(q) + ")"});
  }
}

bool Described<engine::TrialConfig>::movement_joint_active(const Config& c) {
  if (!c.movement.enabled) return true;
  const auto model = valid_arm(c);
  return !model || model->active_index(c.movement.joint) >= 0;
}

bool Described<engine::TrialConfig>::memory_fits(const Config& c) {
  if (!valid_arm(c)) return true;  // reported where the arm is read
  return engine::estimate_trial_memory(c).total() <= engine::kMaxTrialBytes;
}

std::string Described<engine::TrialConfig>::memory_detail(const Config& c) {
  return ": " + engine::describe_memory(engine::estimate_trial_memory(c));
}

const char* Described<engine::TrialConfig>::memory_key(const Config& c) {
  return engine::largest_memory_key(engine::estimate_trial_memory(c));
}

bool Described<engine::TrialConfig>::movement_start_fits(const Config& c) {
  if (!c.movement.enabled || c.movement.start.empty()) return true;
  const auto model = valid_arm(c);
  return !model || static_cast<int>(c.movement.start.size()) == model->dof();
}

}  // namespace xcsfarm
