#include "engine/manifest.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <set>
#include <utility>

#include "core/checksum.hpp"
#include "core/json_reader.hpp"
#include "engine/trial_memory.hpp"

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

// Whether two JSON values are equal, numbers as numbers (500 equals 500.0) and exactly (integers
// are not rounded to doubles); arrays element by element, objects key by key.
bool same_value(const nlohmann::json& a, const nlohmann::json& b) {
  if (a.is_number() && b.is_number()) {
    const auto ua = exact_integer<std::uint64_t>(a), ub = exact_integer<std::uint64_t>(b);
    if (ua || ub) return ua == ub;
    const auto sa = exact_integer<std::int64_t>(a), sb = exact_integer<std::int64_t>(b);
    if (sa || sb) return sa == sb;
    return a.get<double>() == b.get<double>();
  }
  if (a.type() != b.type() || a.size() != b.size()) return false;
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!same_value(a[i], b[i])) return false;
    }
    return true;
  }
  if (a.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key) || !same_value(value, b.at(key))) return false;
    }
    return true;
  }
  return a == b;
}

// Reports each value of a sweep that repeats an earlier one (`at` is the sweep's pointer in the
// manifest): it would give two experiments with the same configuration.
bool distinct_values(const nlohmann::json& values, const std::string& at,
                     std::vector<InputProblem>& problems) {
  bool distinct = true;
  for (std::size_t i = 1; i < values.size(); ++i) {
    for (std::size_t k = 0; k < i; ++k) {
      if (!same_value(values[i], values[k])) continue;
      problems.push_back({at + "/" + std::to_string(i),
                          "repeats value " + std::to_string(k) + " (" + values[k].dump() +
                              "): the values of a sweep must be distinct"});
      distinct = false;
      break;
    }
  }
  return distinct;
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
    if (values.size() > kMaxExperiments) {  // checked first: checking distinctness is quadratic
      problems.push_back({at, "has " + std::to_string(values.size()) +
                                  " values: a manifest expands to at most " +
                                  std::to_string(kMaxExperiments) + " experiments"});
      continue;
    }
    if (!distinct_values(values, at, problems)) continue;
    sweeps.push_back({path, std::vector<nlohmann::json>(values.begin(), values.end())});
  }
  // A path inside another swept path would write into each of the other's values (or through a
  // value that is no object, such as an arm's name); sweep one or the other.
  for (const Sweep& outer : sweeps) {
    for (const Sweep& inner : sweeps) {
      if (inner.path.rfind(outer.path + "/", 0) != 0) continue;
      problems.push_back({root.pointer_to("sweep") + "/" + pointer_token(inner.path),
                          "lies inside the swept path " + outer.path + "; sweep whole values of " +
                              outer.path + " instead"});
    }
  }
  return sweeps;
}

// Reports a manifest whose `overrides` crossed with every combination of `sweeps` would give more
// than kMaxExperiments experiments, or more than kMaxStudyTrials trials of `trials` each.
void check_experiment_count(const std::vector<Sweep>& sweeps, std::size_t overrides, int trials,
                            std::vector<InputProblem>& problems) {
  if (overrides == 0) return;
  std::size_t count = overrides;
  std::string product = std::to_string(overrides) + " experiment(s)";
  for (const Sweep& s : sweeps) {
    // Saturates above the limit (no overflow): each factor is at most kMaxExperiments.
    count = std::min(count * s.values.size(), kMaxExperiments + 1);
    product += " x " + std::to_string(s.values.size());
  }
  if (count > kMaxExperiments) {
    problems.push_back({"/sweep", "expands to more than " + std::to_string(kMaxExperiments) +
                                      " experiments (" + product + " values)"});
    return;
  }
  const auto total = static_cast<std::int64_t>(count) * trials;
  if (total <= kMaxStudyTrials) return;
  problems.push_back({"/trials", "gives " + std::to_string(total) + " trials (" +
                                     std::to_string(count) + " experiment(s) x " +
                                     std::to_string(trials) + "): a study has at most " +
                                     std::to_string(kMaxStudyTrials) + " trials in all"});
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
  if (j->size() > kMaxExperiments) {  // refused before any is read
    root.problem("experiments", "has " + std::to_string(j->size()) +
                                    " experiments: a manifest expands to at most " +
                                    std::to_string(kMaxExperiments) + " experiments");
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

// How many leading reference tokens of `pointer` name a value in `j`: 2 for "/arm/joints/0" in
// {"arm": {"joints": []}}, 0 when not even the first does.
std::size_t present_depth(const nlohmann::json& j, const std::string& pointer) {
  std::size_t depth = 0;
  for (std::size_t end = pointer.find('/', 1);; end = pointer.find('/', end + 1)) {
    if (!contains_pointer(j, pointer.substr(0, end))) break;
    ++depth;
    if (end == std::string::npos) break;
  }
  return depth;
}

// Attributes a problem found in an experiment's configuration to where the manifest set the
// field: the sweep value at `choice` when it is at or below a swept path, else the override or
// the base, whichever holds more of its path (the override on a tie: it replaced or patched that
// part). A required key that neither gives is so named under the object that lacks it, e.g.
// /experiments/0/config/arm/joints for an override's arm patch onto the default arm.
std::string locate(const std::string& where, const nlohmann::json& base, const Override& o,
                   const std::vector<Sweep>& sweeps, const std::vector<std::size_t>& choice) {
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    const std::string& path = sweeps[k].path;
    if (where == path || where.rfind(path + "/", 0) == 0) {
      return "/sweep/" + pointer_token(path) + "/" + std::to_string(choice[k]) +
             where.substr(path.size());
    }
  }
  if (where == "/") return "/base";
  const std::size_t in_override = o.pointer.empty() ? 0 : present_depth(o.config, where);
  if (in_override > 0 && in_override >= present_depth(base, where)) return o.pointer + where;
  return "/base" + where;
}

std::string lower_case(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// Reports an experiment whose trials' records would need more than kMaxExperimentRecordBytes
// together (at /trials, the factor every experiment shares; the trial count is checked before).
void check_study_size(const Manifest& m, std::vector<InputProblem>& problems) {
  const Experiment* largest = nullptr;
  double largest_bytes = 0.0;
  for (const Experiment& e : m.experiments) {
    const double bytes = estimate_trial_memory(e.config).kept * m.trials;
    if (bytes > largest_bytes) {
      largest_bytes = bytes;
      largest = &e;
    }
  }
  if (largest_bytes <= kMaxExperimentRecordBytes) return;
  const TrialMemory one = estimate_trial_memory(largest->config);
  problems.push_back(
      {"/trials",
       "with experiment \"" + largest->name + "\", needs about " + format_bytes(largest_bytes) +
           " to merge its trials into results.h5 (" + std::to_string(m.trials) + " trials x " +
           format_bytes(one.kept) + " of records each), more than the " +
           format_bytes(kMaxExperimentRecordBytes) + " an experiment's records may take together"});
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
  root.integer("trials", m.trials, in_closed(1, kMaxTrials));
  root.boolean("shared_seeds", m.shared_seeds);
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
  check_experiment_count(sweeps, overrides.size(), m.trials, problems);
  root.finish();
  if (!problems.empty()) throw InputError(std::move(problems));

  std::set<std::pair<std::string, std::string>> seen_problems;
  const auto report = [&](const InputError& error, const Override& o,
                          const std::vector<Sweep>& swept, const std::vector<std::size_t>& choice) {
    for (const InputProblem& p : error.problems()) {
      InputProblem located{locate(p.where, base, o, swept, choice), p.rule};
      if (seen_problems.insert({located.where, located.rule}).second) {
        problems.push_back(std::move(located));
      }
    }
  };
  std::map<std::string, std::string> names;  // expanded name -> where it was defined
  // Lower-cased expanded name -> the name and where it was defined.
  std::map<std::string, std::pair<std::string, std::string>> folded_names;
  for (const Override& o : overrides) {
    // The experiment's resolved configuration (defaults filled in, the arm inline): the sweep's
    // values replace values in it, so a sweep reaches a default or a built-in or file arm too.
    nlohmann::json resolved;
    try {
      resolved = to_json(trial_config_from_json(merge_patch(base, o.config), "", base_dir));
    } catch (const InputError& error) {
      report(error, o, {}, {});
      continue;
    }
    bool reachable = true;
    for (const Sweep& s : sweeps) {
      if (contains_pointer(resolved, s.path)) continue;
      problems.push_back({"/sweep/" + pointer_token(s.path),
                          "names no parameter of the configuration of experiment \"" + o.name +
                              "\" (" + o.name_pointer + ")"});
      reachable = false;
    }
    if (!reachable) continue;
    std::vector<std::size_t> choice(sweeps.size(), 0);
    while (true) {
      nlohmann::json config = resolved;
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
        } else if (const auto [other, unique] =
                       folded_names.emplace(lower_case(e.name), std::pair{e.name, where});
                   !unique) {
          const auto& [first_name, first_where] = other->second;
          problems.push_back({where, "expands to the experiment name \"" + e.name +
                                         "\", which differs only in case from \"" + first_name +
                                         "\" (" + first_where +
                                         "): their directories would be one on a "
                                         "case-insensitive file system"});
        }
        m.experiments.push_back(std::move(e));
      } catch (const InputError& error) {
        report(error, o, sweeps, choice);
      }
      // Next combination of the sweep (odometer order, last path fastest).
      std::size_t k = sweeps.size();
      while (k > 0 && ++choice[k - 1] == sweeps[k - 1].values.size()) choice[--k] = 0;
      if (k == 0) break;
    }
  }
  if (problems.empty()) check_study_size(m, problems);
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

nlohmann::json upgrade_resolved(const nlohmann::json& stored) {
  return to_json(trial_config_from_json(with_stored_defaults(stored)));
}

bool same_configuration(const std::string& stored, const Experiment& experiment) {
  try {
    const nlohmann::json j = nlohmann::json::parse(stored);
    return j == experiment.resolved || upgrade_resolved(j) == experiment.resolved;
  } catch (const std::exception&) {
    return false;
  }
}

std::string config_hash(const nlohmann::json& resolved) {
  return hex(fnv1a64(resolved.dump()));
}

std::uint64_t trial_seed(const Manifest& manifest, const Experiment& experiment, int trial) {
  // With shared seeds every experiment takes the seeds of an experiment named "".
  const std::uint64_t name = fnv1a64(manifest.shared_seeds ? std::string() : experiment.name);
  std::seed_seq seq{static_cast<std::uint32_t>(manifest.seed),
                    static_cast<std::uint32_t>(manifest.seed >> 32),
                    static_cast<std::uint32_t>(name), static_cast<std::uint32_t>(name >> 32),
                    static_cast<std::uint32_t>(trial)};
  std::uint32_t words[2];
  seq.generate(words, words + 2);
  return (static_cast<std::uint64_t>(words[0]) << 32) | words[1];
}

}  // namespace xcsfarm::engine
