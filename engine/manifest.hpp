#pragma once
// A study manifest (docs/USER_GUIDE.md section 2): a named study, a seed, a number of trials per
// experiment, a base trial configuration, and experiments -- a list of named overrides and/or a
// grid sweep over parameter paths -- expanded into named experiments whose resolved configurations
// are what is stored and hashed.
//
//   {
//     "study": "fig5",                  // safe as a directory name
//     "seed": 1,                        // default 1
//     "trials": 20,                     // per experiment, default 20
//     "shared_seeds": false,            // true: trial k of every experiment has one seed
//     "base": { ...trial config... },   // engine/trial_config.hpp; default: the paper's
//     "experiments": [                  // optional; default one experiment "base"
//       {"name": "n500", "config": {"xcsf": {"max_population": 500}}}
//     ],
//     "sweep": {                        // optional: a grid over JSON pointers into the config
//       "/xcsf/max_population": [500, 2000],
//       "/task_space": ["cartesian", "egocentric"]
//     }
//   }
//
// An experiment's configuration is the base with its "config" merged in (RFC 7386 merge patch:
// objects merge key by key, anything else replaces). With a sweep, every experiment (or the base
// alone) is crossed with every combination of the swept values (paths in sorted order, the last
// varying fastest); the expanded name appends "_<last pointer token>-<value>" per swept path, e.g.
// "n500_task_space-egocentric". A swept value replaces the value at its pointer in the experiment's
// resolved configuration (to_json: defaults filled in, a built-in or file arm inline), so
// "/arm/velocity_limit" sweeps the default or a named arm as well as an arm object; hence each
// experiment must be valid on its own, and a sweep pointer must name a parameter of each one's
// resolved configuration and not lie inside another swept pointer. A sweep's values must be
// distinct as JSON values (500 and 500.0 are one number). A manifest expands to at most
// kMaxExperiments experiments (listed, or listed times the sweep's combinations) and
// kMaxStudyTrials trials in all. Experiment names must differ in more than case: each names a
// directory, and on a case-insensitive file system (macOS, Windows) "n500" and "N500" would be one.
// The records of one experiment's trials must fit within kMaxExperimentRecordBytes together
// (merging results.h5 reads them at once).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/trial_config.hpp"

namespace xcsfarm::engine {

// The most experiments a manifest may expand to (overrides times sweep combinations): each is
// resolved, hashed and kept in memory before anything runs, so a sweep of a few thousand values on
// each of two paths would take minutes and gigabytes just to validate.
inline constexpr std::size_t kMaxExperiments = 10'000;

// The most trials per experiment.
inline constexpr int kMaxTrials = 100'000;

// The most trials of a study (experiments x trials): the scale its scheduler and files are tested
// at the order of (a study directory holds a few files per trial, results.h5 all of them).
inline constexpr std::int64_t kMaxStudyTrials = 100'000;

struct Experiment {
  std::string name;
  nlohmann::json resolved;  // the fully resolved trial configuration (to_json(config))
  TrialConfig config;       // its parsed form; config.seed is overwritten per trial
  std::string hash;         // hex FNV-1a of resolved.dump()
};

struct Manifest {
  std::string study;
  std::uint64_t seed = 1;
  int trials = 20;
  // Every experiment's trial k gets the same seed (the same test tasks, babbling goals and noise
  // streams: paired baselines within a study); false, the default, derives it from the name too.
  bool shared_seeds = false;
  std::vector<Experiment> experiments;
  nlohmann::json source;  // the manifest as given
};

// Parses and validates a manifest; relative arm paths resolve against `base_dir`. Throws
// InputError listing every problem, each named by its JSON pointer in the manifest.
Manifest parse_manifest(const nlohmann::json& j, const std::string& base_dir = ".");
// Reads, parses and validates a manifest file (syntax errors name line and column).
Manifest load_manifest(const std::string& path);

// The seed of trial `trial` of `experiment`: derived from the study seed, the experiment's name
// (so reordering experiments changes nothing; not with shared_seeds) and the trial index.
std::uint64_t trial_seed(const Manifest& manifest, const Experiment& experiment, int trial);

// Whether `name` is safe as one file or directory name: 1 to 100 characters of [A-Za-z0-9._-],
// not starting with '.' or '-'.
bool safe_name(const std::string& name);

// The hash that identifies a resolved trial configuration: hex FNV-1a of its compact dump.
std::string config_hash(const nlohmann::json& resolved);

// This engine's resolved form of `stored`, a resolved configuration that this or an earlier
// engine wrote (study.json, a trial file): a key it lacks takes its default, or the value that
// engine used where the default has changed since (with_stored_defaults), a retired key is
// dropped. Throws InputError when it is not a valid configuration.
nlohmann::json upgrade_resolved(const nlohmann::json& stored);

// Whether `stored` (the JSON text of a resolved configuration, as a trial file keeps it) is
// `experiment`'s configuration: the same text, or the same once upgraded (an earlier engine's).
bool same_configuration(const std::string& stored, const Experiment& experiment);

// RFC 7386 merge patch of `patch` onto `target`.
nlohmann::json merge_patch(nlohmann::json target, const nlohmann::json& patch);

}  // namespace xcsfarm::engine
