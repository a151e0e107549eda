#include "engine/manifest.hpp"

#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <utility>

#include "core/json_reader.hpp"
#include "learners/checksum.hpp"

namespace xcsfarm::engine {
namespace {

struct Sweep {
  std::string path;  // JSON pointer into the trial configuration
  std::vector<nlohmann::json> values;
};

std::string hex(std::uint64_t v) {
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(v));
  return buffer;
}

// The value's text for an experiment name: strings as they are, numbers as JSON.
std::string value_label(const nlohmann::json& v) {
  std::string text = v.is_string() ? v.get<std::string>() : v.dump();
  for (char& c : text) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_')) c = '_';
  }
  return text;
}

std::string last_token(const std::string& pointer) {
  const auto slash = pointer.rfind('/');
  return pointer.substr(slash == std::string::npos ? 0 : slash + 1);
}

bool contains_pointer(const nlohmann::json& j, const std::string& pointer) {
  try {
    return j.contains(nlohmann::json::json_pointer(pointer));
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}

std::vector<Sweep> read_sweep(JsonReader& root, const nlohmann::json& defaults,
                              std::vector<InputProblem>& problems) {
  std::vector<Sweep> sweeps;
  const nlohmann::json* j = root.field("sweep");
  if (j == nullptr) return sweeps;
  if (!j->is_object()) {
    root.problem("sweep", "must be an object of JSON pointers to arrays of values");
    return sweeps;
  }
  for (const auto& [path, values] : j->items()) {
    const std::string at = root.pointer_to("sweep") + "/" + pointer_token(path);
    bool valid_syntax = true;
    try {
      nlohmann::json::json_pointer check(path);
    } catch (const nlohmann::json::exception&) {
      valid_syntax = false;
    }
    if (!valid_syntax || path.empty()) {
      problems.push_back({at, "must be a JSON pointer such as \"/xcsf/max_population\""});
      continue;
    }
    if (path == "/seed") {
      problems.push_back({at, "cannot sweep the seed: every trial's seed derives from /seed"});
      continue;
    }
    if (!contains_pointer(defaults, path)) {
      problems.push_back({at, "names no parameter of the trial configuration"});
      continue;
    }
    if (!values.is_array() || values.empty()) {
      problems.push_back({at, "must be a non-empty array of values"});
      continue;
    }
    sweeps.push_back({path, std::vector<nlohmann::json>(values.begin(), values.end())});
  }
  return sweeps;
}

struct Override {
  std::string name;
  nlohmann::json config = nlohmann::json::object();
  std::string pointer;       // where its "config" sits in the manifest ("" for the base alone)
  std::string name_pointer;  // where its name is defined
};

std::vector<Override> read_experiments(JsonReader& root, std::vector<InputProblem>& problems) {
  const nlohmann::json* j = root.field("experiments");
  if (j == nullptr) return {{"base", nlohmann::json::object(), "", "/sweep"}};
  if (!j->is_array() || j->empty()) {
    root.problem("experiments", "must be a non-empty array of {\"name\", \"config\"} objects");
    return {};
  }
  std::vector<Override> out;
  for (std::size_t i = 0; i < j->size(); ++i) {
    const std::string at = root.pointer_to("experiments") + "/" + std::to_string(i);
    JsonReader r((*j)[i], at, problems);
    if (!r.ok()) continue;
    Override o;
    if (!r.has("name")) r.problem("name", "is required");
    if (r.string("name", o.name) && !safe_name(o.name)) {
      r.problem("name",
                "must be safe as a file name: 1 to 100 of A-Z a-z 0-9 . _ -, not "
                "starting with . or - (got \"" +
                    o.name + "\")");
    }
    if (const nlohmann::json* config = r.field("config"); config != nullptr) {
      if (config->is_object()) {
        o.config = *config;
      } else {
        r.problem("config", "must be an object (a partial trial configuration)");
      }
    }
    if (o.config.contains("seed")) {
      problems.push_back({r.pointer_to("config") + "/seed",
                          "is set per trial from the manifest's /seed; remove it here"});
    }
    r.finish();
    o.pointer = r.pointer_to("config");
    o.name_pointer = r.pointer_to("name");
    out.push_back(std::move(o));
  }
  return out;
}

// Attributes a problem found in a merged configuration to where the manifest set the field.
std::string locate(const std::string& where, const Override& o, const std::vector<Sweep>& sweeps,
                   const std::vector<std::size_t>& choice) {
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    const std::string& path = sweeps[k].path;
    if (where == path || where.rfind(path + "/", 0) == 0) {
      return "/sweep/" + pointer_token(path) + "/" + std::to_string(choice[k]) +
             where.substr(path.size());
    }
  }
  if (!o.pointer.empty() && where != "/" && contains_pointer(o.config, where)) {
    return o.pointer + where;
  }
  return "/base" + (where == "/" ? std::string() : where);
}

}  // namespace

bool safe_name(const std::string& name) {
  if (name.empty() || name.size() > 100 || name[0] == '.' || name[0] == '-') return false;
  for (const char c : name) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

nlohmann::json merge_patch(nlohmann::json target, const nlohmann::json& patch) {
  target.merge_patch(patch);
  return target;
}

Manifest parse_manifest(const nlohmann::json& j, const std::string& base_dir) {
  Manifest m;
  m.source = j;
  std::vector<InputProblem> problems;
  JsonReader root(j, "", problems);
  if (!root.ok()) throw InputError(std::move(problems));
  if (!root.has("study")) root.problem("study", "is required");
  if (root.string("study", m.study) && !safe_name(m.study)) {
    root.problem("study",
                 "must be safe as a directory name: 1 to 100 of A-Z a-z 0-9 . _ -, not "
                 "starting with . or - (got \"" +
                     m.study + "\")");
  }
  root.integer("seed", m.seed);
  root.integer("trials", m.trials, in_closed(1, 100'000));
  nlohmann::json base = nlohmann::json::object();
  if (const nlohmann::json* b = root.field("base"); b != nullptr) {
    if (b->is_object()) {
      base = *b;
    } else {
      root.problem("base", "must be an object (a trial configuration)");
    }
  }
  if (base.contains("seed")) {
    problems.push_back(
        {"/base/seed", "is set per trial from the manifest's /seed; remove it here"});
  }
  // The defaults, for checking sweep paths: the base's resolved form when it parses.
  nlohmann::json defaults = to_json(TrialConfig{});
  try {
    defaults = to_json(trial_config_from_json(base, "", base_dir));
  } catch (const InputError&) {
    // Reported below, per experiment.
  }
  const std::vector<Sweep> sweeps = read_sweep(root, defaults, problems);
  const std::vector<Override> overrides = read_experiments(root, problems);
  root.finish();
  if (!problems.empty()) throw InputError(std::move(problems));

  std::set<std::pair<std::string, std::string>> seen_problems;
  std::map<std::string, std::string> names;  // expanded name -> where it was defined
  for (const Override& o : overrides) {
    const nlohmann::json merged = merge_patch(base, o.config);
    std::vector<std::size_t> choice(sweeps.size(), 0);
    while (true) {
      nlohmann::json config = merged;
      std::string name = o.name;
      for (std::size_t k = 0; k < sweeps.size(); ++k) {
        config[nlohmann::json::json_pointer(sweeps[k].path)] = sweeps[k].values[choice[k]];
        const std::string suffix =
            last_token(sweeps[k].path) + "-" + value_label(sweeps[k].values[choice[k]]);
        name = (o.pointer.empty() && k == 0) ? suffix : name + "_" + suffix;
      }
      try {
        Experiment e;
        e.config = trial_config_from_json(config, "", base_dir);
        e.resolved = to_json(e.config);
        e.hash = config_hash(e.resolved);
        e.name = name;
        const std::string& where = o.name_pointer;
        if (!safe_name(e.name)) {
          problems.push_back(
              {where, "expands to a name that is not safe as a file name: \"" + e.name + "\""});
        } else if (const auto [it, fresh] = names.emplace(e.name, where); !fresh) {
          problems.push_back({where, "expands to the experiment name \"" + e.name + "\", which " +
                                         it->second + " already defines"});
        }
        m.experiments.push_back(std::move(e));
      } catch (const InputError& error) {
        for (const InputProblem& p : error.problems()) {
          InputProblem located{locate(p.where, o, sweeps, choice), p.rule};
          if (seen_problems.insert({located.where, located.rule}).second) {
            problems.push_back(std::move(located));
          }
        }
      }
      // Next combination of the sweep (odometer order, last path fastest).
      std::size_t k = sweeps.size();
      while (k > 0 && ++choice[k - 1] == sweeps[k - 1].values.size()) choice[--k] = 0;
      if (k == 0) break;
    }
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return m;
}

Manifest load_manifest(const std::string& path) {
  const nlohmann::json j = read_json_file(path, "manifest");
  const std::string dir = std::filesystem::path(path).parent_path().string();
  try {
    return parse_manifest(j, dir.empty() ? "." : dir);
  } catch (const InputError& e) {
    std::vector<InputProblem> problems = e.problems();
    for (auto& p : problems) p.where = path + ": " + p.where;
    throw InputError(std::move(problems));
  }
}

std::string config_hash(const nlohmann::json& resolved) {
  return hex(learners::fnv1a64(resolved.dump()));
}

std::uint64_t trial_seed(const Manifest& manifest, const Experiment& experiment, int trial) {
  const std::uint64_t name = learners::fnv1a64(experiment.name);
  std::seed_seq seq{static_cast<std::uint32_t>(manifest.seed),
                    static_cast<std::uint32_t>(manifest.seed >> 32),
                    static_cast<std::uint32_t>(name), static_cast<std::uint32_t>(name >> 32),
                    static_cast<std::uint32_t>(trial)};
  std::uint32_t words[2];
  seq.generate(words, words + 2);
  return (static_cast<std::uint64_t>(words[0]) << 32) | words[1];
}

}  // namespace xcsfarm::engine
