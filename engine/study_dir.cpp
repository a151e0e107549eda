#include "engine/study_dir.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include "core/errors.hpp"
#include "core/json_reader.hpp"
#include "engine/files.hpp"
#include "engine/progress.hpp"
#include "engine/trial_file.hpp"
#include "engine/version.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

constexpr int kStudySchema = 1;

const std::map<TrialState, std::string>& state_names() {
  static const std::map<TrialState, std::string> names = {{TrialState::kPending, "pending"},
                                                          {TrialState::kRunning, "running"},
                                                          {TrialState::kDone, "done"},
                                                          {TrialState::kFailed, "failed"},
                                                          {TrialState::kInterrupted, "interrupted"},
                                                          {TrialState::kDamaged, "damaged"}};
  return names;
}

nlohmann::json pointer_value(const nlohmann::json& j, const std::string& pointer) {
  try {
    return j.at(nlohmann::json::json_pointer(pointer));
  } catch (const std::exception&) {
    return nullptr;
  }
}

// Every lock file of a stored study that a live process holds.
std::optional<std::pair<std::string, LockHolder>> any_held_lock(const fs::path& trials_dir) {
  std::error_code ec;
  if (!fs::exists(trials_dir, ec)) return std::nullopt;
  for (const auto& entry : fs::recursive_directory_iterator(trials_dir, ec)) {
    if (entry.path().extension() != ".lock") continue;
    if (auto h = FileLock::holder(entry.path().string()))
      return std::make_pair(entry.path().string(), *h);
  }
  return std::nullopt;
}

// A run's claim as the text after its lock file's first line: {"claims": {experiment: [[first,
// last], ...]}}, the ranges of consecutive trial indices.
std::string claim_text(const std::vector<TrialKey>& trials) {
  std::map<std::string, std::vector<int>> by_experiment;
  for (const auto& [experiment, trial] : trials) by_experiment[experiment].push_back(trial);
  nlohmann::json claims = nlohmann::json::object();
  for (auto& [experiment, indices] : by_experiment) {
    std::sort(indices.begin(), indices.end());
    indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
    nlohmann::json ranges = nlohmann::json::array();
    for (std::size_t i = 0; i < indices.size();) {
      std::size_t j = i;
      while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
      ranges.push_back({indices[i], indices[j]});
      i = j + 1;
    }
    claims[experiment] = std::move(ranges);
  }
  return nlohmann::json{{"claims", claims}}.dump() + "\n";
}

std::atomic<int> g_claims{0};  // numbers the claims of this process

}  // namespace

std::map<TrialKey, LockHolder> live_claims(const std::string& study_dir, bool remove_dead) {
  std::map<TrialKey, LockHolder> out;
  const fs::path runs = fs::path(study_dir) / "runs";
  std::error_code ec;
  if (!fs::is_directory(runs, ec)) return out;
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(runs, ec)) {
    if (entry.path().extension() == ".lock") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  for (const std::string& path : files) {
    const std::optional<LockHolder> holder = FileLock::holder(path);
    if (!holder) {
      if (remove_dead) fs::remove(path, ec);  // its run died (or just ended)
      continue;
    }
    std::string text;
    try {
      text = read_file(path);
    } catch (const std::exception&) {
      continue;  // removed by its run, which just ended
    }
    const std::size_t newline = text.find('\n');
    const std::string note = newline == std::string::npos ? "" : text.substr(newline + 1);
    if (note.empty()) continue;  // (a claim is made under the study lock; none is half-made)
    try {
      const nlohmann::json claim = nlohmann::json::parse(note);
      for (const auto& [experiment, ranges] : claim.at("claims").items()) {
        for (const auto& range : ranges) {
          const int first = range.at(0).get<int>(), last = range.at(1).get<int>();
          for (int t = first; t <= last; ++t) out.emplace(TrialKey{experiment, t}, *holder);
        }
      }
    } catch (const std::exception& error) {
      throw std::runtime_error("cannot read the claim of " + holder_text(*holder) + " in " + path +
                               ": " + error.what());
    }
  }
  return out;
}

RunClaim& RunClaim::operator=(RunClaim&& other) noexcept {
  if (this != &other) {
    release();
    path_ = std::move(other.path_);
    lock_ = std::move(other.lock_);
  }
  return *this;
}

RunClaim::~RunClaim() {
  release();
}

void RunClaim::release() {
  if (!lock_.held()) return;
  std::error_code ec;
  fs::remove(path_, ec);  // while still locked: a reader sees a live claim or no file
  lock_ = FileLock();
}

RunClaim RunClaim::make(const std::string& study_dir, const std::vector<TrialKey>& trials) {
  RunClaim claim;
  if (trials.empty()) return claim;
  const std::string path = (fs::path(study_dir) / "runs" /
                            (host_name() + "-" + std::to_string(::getpid()) + "-" +
                             std::to_string(++g_claims) + ".lock"))
                               .string();
  std::optional<FileLock> lock = FileLock::try_acquire(path);
  if (!lock) throw std::runtime_error("cannot claim trials: " + path + " is locked");
  try {
    lock->record(claim_text(trials), path);
  } catch (...) {
    std::error_code ec;
    fs::remove(path, ec);
    throw;
  }
  claim.path_ = path;
  claim.lock_ = std::move(*lock);
  return claim;
}

std::optional<TrialStatus> read_status(const std::string& path) {
  if (!fs::exists(path)) return std::nullopt;
  try {
    return trial_status_from_json(nlohmann::json::parse(read_file(path)));
  } catch (const std::exception&) {
    return std::nullopt;  // written atomically, so only a foreign file gets here: start afresh
  }
}

void write_status(const std::string& path, const TrialStatus& status) {
  write_file_atomically(path, to_json(status).dump(2) + "\n");
}

// Removes a temporary file a killed run left behind (no error when there is none).
void remove_leftover(const std::string& path) {
  std::error_code ec;
  if (fs::remove(path, ec) || !ec) return;
  throw std::runtime_error("cannot remove the leftover temporary file " + path + ": " +
                           ec.message());
}

std::string holder_text(const LockHolder& h) {
  return "process " + std::to_string(h.pid) + (h.host.empty() ? "" : " on " + h.host);
}

std::string trial_name(const std::string& experiment, int trial) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%03d", trial);
  return experiment + "/trial-" + digits;
}

std::string trial_path(const std::string& study_dir, const std::string& experiment, int trial,
                       const std::string& suffix) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%03d", trial);
  return (fs::path(study_dir) / "trials" / experiment / (std::string("trial-") + digits + suffix))
      .string();
}

nlohmann::json study_identity(const Manifest& manifest) {
  nlohmann::json experiments = nlohmann::json::array();
  for (const Experiment& e : manifest.experiments) {
    experiments.push_back({{"name", e.name}, {"hash", e.hash}, {"config", e.resolved}});
  }
  nlohmann::json identity = {{"schema_version", kStudySchema},
                             {"study", manifest.study},
                             {"seed", manifest.seed},
                             {"trials", manifest.trials},
                             {"experiments", experiments},
                             {"manifest", manifest.source},
                             {"manifest_hash", config_hash(manifest.source)},
                             {"engine_version", version_string()}};
  // Written only when set, so that a study without it is stored as before the option existed.
  if (manifest.shared_seeds) identity["shared_seeds"] = true;
  return identity;
}

namespace {

// An experiment's stored configuration read back. The engine that stored it accepted it, so a
// refusal means that this engine bounds a value more tightly (docs/RELIABILITY.md, "Value
// ranges"): each problem is named by the file and pointer, and says so.
TrialConfig stored_config(const std::string& path, const Experiment& x) {
  try {
    return trial_config_from_json(with_stored_defaults(x.resolved),
                                  "/experiments/" + x.name + "/config");
  } catch (const InputError& error) {
    std::vector<InputProblem> problems;
    for (const InputProblem& p : error.problems()) {
      problems.push_back({path + ": " + p.where,
                          p.rule + " (the stored study holds a value that this engine does not "
                                   "accept: run it anew with the value in range)"});
    }
    throw InputError(std::move(problems));
  }
}

}  // namespace

Manifest load_study(const std::string& study_dir) {
  const std::string path = (fs::path(study_dir) / "study.json").string();
  if (!fs::exists(path)) {
    throw InputError(path, "is missing: " + study_dir +
                               " is not a study directory (xcsf-arm run "
                               "creates one)");
  }
  const nlohmann::json j = read_json_file(path, "study");
  std::vector<InputProblem> problems;
  if (!j.is_object() || j.value("schema_version", 0) != kStudySchema) {
    throw InputError(path, "is not a study file of schema version " + std::to_string(kStudySchema));
  }
  Manifest m;
  try {
    m.study = j.at("study").get<std::string>();
    m.seed = j.at("seed").get<std::uint64_t>();
    m.trials = j.at("trials").get<int>();
    m.shared_seeds = j.value("shared_seeds", false);
    m.source = j.at("manifest");
    // The copy of the manifest goes into results.h5: it must be the one the study was started from
    // (a study.json of an earlier engine has no hash; its copy must still name the study).
    if ((j.contains("manifest_hash") && config_hash(m.source) != j.at("manifest_hash")) ||
        !m.source.is_object() || m.source.value("study", nlohmann::json()) != m.study) {
      throw InputError(path,
                       "its copy of the manifest (/manifest) does not match the study "
                       "(the file was edited or is corrupt)");
    }
    for (const auto& e : j.at("experiments")) {
      Experiment x;
      x.name = e.at("name").get<std::string>();
      x.resolved = e.at("config");
      x.hash = e.at("hash").get<std::string>();
      if (config_hash(x.resolved) != x.hash) {
        throw InputError(path, "experiment \"" + x.name +
                                   "\": its configuration does not match "
                                   "its stored hash (the file was edited or is corrupt)");
      }
      x.config = stored_config(path, x);
      m.experiments.push_back(std::move(x));
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path, std::string("is malformed: ") + e.what());
  }
  return m;
}

std::vector<std::string> study_differences(const nlohmann::json& stored,
                                           const nlohmann::json& current) {
  std::vector<std::string> out;
  for (const char* key : {"study", "seed", "trials", "shared_seeds"}) {
    if (stored.value(key, nlohmann::json()) != current.value(key, nlohmann::json())) {
      out.push_back(std::string(key) + ": the study has " +
                    stored.value(key, nlohmann::json()).dump() + ", the manifest " +
                    current.value(key, nlohmann::json()).dump());
    }
  }
  // Both in this engine's resolved form: an option added since takes its default, a retired one
  // goes (a configuration that no longer reads is compared as it is).
  const auto configurations = [](const nlohmann::json& identity) {
    std::map<std::string, nlohmann::json> out;
    for (const auto& e : identity.value("experiments", nlohmann::json::array())) {
      nlohmann::json config = e.value("config", nlohmann::json());
      try {
        config = upgrade_resolved(config);
      } catch (const std::exception&) {
      }
      out[e.value("name", "")] = std::move(config);
    }
    return out;
  };
  const std::map<std::string, nlohmann::json> before = configurations(stored),
                                              after = configurations(current);
  for (const auto& [name, config] : before) {
    const auto it = after.find(name);
    if (it == after.end()) {
      out.push_back("experiment \"" + name + "\": in the study, not in the manifest");
      continue;
    }
    if (config == it->second) continue;
    const nlohmann::json patch = nlohmann::json::diff(config, it->second);
    std::string changes;
    int shown = 0;
    for (const auto& op : patch) {
      const std::string path = op.value("path", "");
      if (shown++ == 4) {
        changes += ", ...";
        break;
      }
      changes += (changes.empty() ? "" : ", ") + path + " (" + pointer_value(config, path).dump() +
                 " -> " + pointer_value(it->second, path).dump() + ")";
    }
    out.push_back("experiment \"" + name + "\": configuration changed at " + changes);
  }
  for (const auto& [name, config] : after) {
    if (before.count(name) == 0) {
      out.push_back("experiment \"" + name + "\": in the manifest, not in the study");
    }
  }
  return out;
}

namespace {

// The keys whose default changed (learners::with_stored_defaults) that some experiment's stored
// configuration lacks and the manifest's sets otherwise: "a, b" or empty.
std::string changed_default_keys(const nlohmann::json& stored, const nlohmann::json& current) {
  std::map<std::string, nlohmann::json> now;
  for (const auto& e : current.value("experiments", nlohmann::json::array())) {
    now[e.value("name", "")] = e.value("config", nlohmann::json()).value("xcsf", nlohmann::json());
  }
  std::string out;
  for (const StoredDefault& k : Described<learners::XcsfOptions>::kStoredDefaults) {
    bool differs = false;
    for (const auto& e : stored.value("experiments", nlohmann::json::array())) {
      const nlohmann::json config = e.value("config", nlohmann::json());
      const nlohmann::json xcsf =
          config.is_object() ? config.value("xcsf", nlohmann::json()) : nlohmann::json();
      const auto it = now.find(e.value("name", ""));
      if (!xcsf.is_object() || xcsf.contains(k.key) || it == now.end() || !it->second.is_object()) {
        continue;
      }
      differs =
          differs || it->second.value(k.key, nlohmann::json()) != nlohmann::json::parse(k.json);
    }
    if (differs) out += (out.empty() ? "" : ", ") + std::string(k.key);
  }
  return out;
}

}  // namespace

std::string trial_state_name(TrialState state) {
  return state_names().at(state);
}

nlohmann::json to_json(const TrialStatus& s) {
  nlohmann::json j = {{"state", trial_state_name(s.state)},
                      {"attempts", s.attempts},
                      {"iteration", s.iteration},
                      {"iterations", s.iterations},
                      {"seconds", s.seconds},
                      {"message", s.message},
                      {"pid", s.pid},
                      {"host", s.host},
                      {"updated", utc_now()}};
  j["reach"] = s.reach ? nlohmann::json(*s.reach) : nlohmann::json(nullptr);
  return j;
}

TrialStatus trial_status_from_json(const nlohmann::json& j) {
  TrialStatus s;
  const std::string state = j.at("state").get<std::string>();
  bool known = false;
  for (const auto& [value, name] : state_names()) {
    if (name == state) {
      s.state = value;
      known = true;
    }
  }
  if (!known) throw std::runtime_error("unknown trial state \"" + state + "\"");
  s.attempts = j.at("attempts").get<int>();
  s.iteration = j.at("iteration").get<std::int64_t>();
  s.iterations = j.at("iterations").get<std::int64_t>();
  s.seconds = j.at("seconds").get<double>();
  s.message = j.at("message").get<std::string>();
  s.pid = j.at("pid").get<long>();
  s.host = j.at("host").get<std::string>();
  if (j.contains("reach") && j["reach"].is_number()) s.reach = j["reach"].get<double>();
  return s;
}

std::vector<TrialView> study_status(const std::string& study_dir, const Manifest& manifest) {
  std::vector<TrialView> out;
  for (const Experiment& e : manifest.experiments) {
    for (int t = 0; t < manifest.trials; ++t) {
      TrialView v{e.name, t, {}};
      v.status =
          read_status(trial_path(study_dir, e.name, t, ".status.json")).value_or(TrialStatus{});
      if (v.status.iterations == 0) v.status.iterations = e.config.iterations;
      const std::string file = trial_path(study_dir, e.name, t, ".h5");
      if (fs::exists(file)) {
        try {
          read_trial_file(file, manifest, e, t);
          v.status.state = TrialState::kDone;
        } catch (const std::exception& error) {
          v.status.state = TrialState::kDamaged;
          v.status.message =
              std::string(error.what()) + "; the next run sets it aside and runs the trial again";
        }
      } else if (v.status.state == TrialState::kRunning &&
                 !FileLock::holder(trial_path(study_dir, e.name, t, ".lock"))) {
        v.status.state = TrialState::kInterrupted;
        v.status.message = "its run stopped without finishing it (killed?); run again to resume";
      } else if (v.status.state == TrialState::kDone) {
        v.status.state = TrialState::kPending;  // the status says done but the file is missing
        v.status.message = "its result file is missing; run again to recompute it";
      }
      out.push_back(std::move(v));
    }
  }
  return out;
}

FileLock claim_study(const Manifest& manifest, const std::string& dir, bool restart,
                     std::string* version_note) {
  const fs::path root(dir);
  const std::string study_file = (root / "study.json").string();
  const nlohmann::json identity = study_identity(manifest);
  std::error_code ec;
  fs::create_directories(root, ec);
  if (ec)
    throw std::runtime_error("cannot create the study directory " + dir + ": " + ec.message());
  FileLock study_lock = FileLock::acquire((root / "study.lock").string());
  bool fresh = !fs::exists(study_file);
  if (!fresh) {
    nlohmann::json stored;
    try {
      stored = nlohmann::json::parse(read_file(study_file));
    } catch (const std::exception& e) {
      throw std::runtime_error("cannot read " + study_file + ": " + e.what() +
                               " (use --restart to start the study over)");
    }
    const std::vector<std::string> differences = study_differences(stored, identity);
    if (!differences.empty() && !restart) {
      std::vector<InputProblem> problems;
      for (const std::string& d : differences) problems.push_back({study_file, d});
      const std::string changed_defaults = changed_default_keys(stored, identity);
      if (!changed_defaults.empty()) {
        problems.push_back(
            {dir, "was started by an engine whose defaults of " + changed_defaults +
                      " differ from this one's (CHANGELOG.md): `xcsf-arm resume " + dir +
                      "` continues it as it was started; to run this manifest on it, set those "
                      "keys to the study's values"});
      }
      problems.push_back({dir,
                          "holds a study started from another manifest: use --restart to "
                          "discard it and start over, or --out for another directory"});
      throw InputError(std::move(problems));
    }
    if (restart) {
      if (auto held = any_held_lock(root / "trials")) {
        throw std::runtime_error("cannot restart " + dir + ": " + holder_text(held->second) +
                                 " is running it (" + held->first + ")");
      }
      if (const auto claims = live_claims(dir, true); !claims.empty()) {
        const auto& [trial, holder] = *claims.begin();
        throw std::runtime_error("cannot restart " + dir + ": " + holder_text(holder) +
                                 " is running it (trial " + trial_name(trial.first, trial.second) +
                                 " is claimed)");
      }
      fs::remove_all(root / "trials");
      fs::remove(root / "results.h5");
      fresh = true;
    } else if (version_note != nullptr && stored.value("engine_version", "") != version_string()) {
      *version_note = "note: the study was started by engine " +
                      stored.value("engine_version", std::string("?")) + "; this run is " +
                      version_string() + " (results mix both if they differ)";
    }
  }
  if (fresh) {
    write_file_atomically(study_file, identity.dump(2) + "\n");
    write_file_atomically((root / "manifest.json").string(), manifest.source.dump(2) + "\n");
  }
  return study_lock;
}

std::vector<const Experiment*> select_experiments(const Manifest& manifest,
                                                  const std::vector<std::string>& names,
                                                  const std::string& where) {
  std::vector<const Experiment*> out;
  if (names.empty()) {
    for (const Experiment& e : manifest.experiments) out.push_back(&e);
    return out;
  }
  std::vector<InputProblem> problems;
  for (const Experiment& e : manifest.experiments) {
    if (std::find(names.begin(), names.end(), e.name) != names.end()) out.push_back(&e);
  }
  for (const std::string& name : names) {
    const bool known = std::any_of(manifest.experiments.begin(), manifest.experiments.end(),
                                   [&](const Experiment& e) { return e.name == name; });
    if (!known) {
      std::string list;
      for (const Experiment& e : manifest.experiments) list += (list.empty() ? "" : ", ") + e.name;
      problems.push_back({where, "study " + manifest.study + " has no experiment \"" + name +
                                     "\" (its experiments: " + list + ")"});
    }
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return out;
}

}  // namespace xcsfarm::engine
