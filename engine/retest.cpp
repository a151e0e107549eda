#include "engine/retest.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <thread>

#include "arm/task_space.hpp"
#include "core/errors.hpp"
#include "core/json_reader.hpp"
#include "core/local_models.hpp"
#include "engine/files.hpp"
#include "engine/hdf5.hpp"
#include "engine/results_layout.hpp"
#include "engine/stop.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
#include "engine/trial_file.hpp"

namespace xcsfarm::engine {

using namespace h5;

namespace {

RetestSource::StoredTrial stored_trial(std::uint64_t seed, ReceptiveFields population,
                                       const std::vector<TestPoint>& tests) {
  RetestSource::StoredTrial t;
  t.seed = seed;
  t.population = std::move(population);
  if (!tests.empty()) {
    t.reach = tests.back().result.reach_share;
    t.path_efficiency = tests.back().result.path_efficiency;
  }
  return t;
}

// A stored population holds finite numbers only (a trial whose numbers were not finite is never
// recorded, Trial::records()): one that does not was changed after it was written, and is
// refused, named by its file and column (`where`, e.g. "results.h5: /population"), before it is
// tested.
void require_finite_population(const ReceptiveFields& p, const std::string& where) {
  for (const FieldColumn& c : p.columns) {
    if (c.integer) continue;
    const std::size_t width = c.entries_per_field();
    for (std::size_t k = 0; k < c.reals.size(); ++k) {
      const double v = c.reals[k];
      if (std::isfinite(v)) continue;
      throw InputError(where + "/" + c.name,
                       "holds a non-finite value (" +
                           std::string(std::isnan(v) ? "nan"
                                       : v > 0       ? "inf"
                                                     : "-inf") +
                           ", field " + std::to_string(k / width) + ", entry " +
                           std::to_string(k % width) +
                           "): a trial records finite numbers only, so the file was changed "
                           "after it was written");
    }
  }
}

void read_trial_source(const Group& root, RetestSource& s) {
  const Object o = root.object();
  s.study = read_string_attribute(o, "study");
  s.engine_version = read_string_attribute(o, "engine_version");
  s.manifest = nlohmann::json();
  const int trial = read_attribute<std::int32_t>(o, "trial");
  if (trial < 0) throw InputError(s.path, "/trial: must be at least 0");
  s.seed = 0;
  s.trials = trial + 1;
  RetestSource::StoredExperiment e;
  e.name = read_string_attribute(o, "experiment");
  const std::string config = read_string_attribute(o, "config");
  try {
    e.config = nlohmann::json::parse(config);
  } catch (const std::exception&) {
    throw InputError(s.path, "/config: is not JSON");
  }
  e.trials.resize(static_cast<std::size_t>(s.trials));
  ReceptiveFields population = read_population(root.open("population"));
  require_finite_population(population, s.path + ": /population");
  e.trials[static_cast<std::size_t>(trial)] =
      stored_trial(read_attribute<std::uint64_t>(o, "seed"), std::move(population),
                   read_records<TestPoint>(root.open("tests")));
  s.experiments.push_back(std::move(e));
}

void read_results_source(const Group& root, RetestSource& s) {
  const Object o = root.object();
  s.study = read_string_attribute(o, "study");
  s.engine_version = read_string_attribute(o, "engine_version");
  s.seed = read_attribute<std::uint64_t>(o, "seed");
  s.trials = read_attribute<std::int32_t>(o, "trials");
  nlohmann::json names;
  try {
    s.manifest = nlohmann::json::parse(read_string_attribute(o, "manifest"));
    names = nlohmann::json::parse(read_string_attribute(o, "experiments"));
  } catch (const std::exception&) {
    throw InputError(s.path, "/manifest or /experiments: is not JSON");
  }
  if (!names.is_array() || s.trials < 0) {
    throw InputError(s.path, "/experiments: must list the experiments' names");
  }
  const Group experiments = root.open("experiments");
  for (const auto& name : names) {
    if (!name.is_string()) throw InputError(s.path, "/experiments: must list names");
    RetestSource::StoredExperiment e;
    e.name = name.get<std::string>();
    const Group g = experiments.open(e.name);
    try {
      e.config = nlohmann::json::parse(read_string_attribute(g.object(), "config"));
    } catch (const std::exception&) {
      throw InputError(s.path, "/experiments/" + e.name + "/config: is not JSON");
    }
    const auto seeds = read_vector<std::uint64_t>(g, "trial_seeds");
    const auto present = read_vector<std::uint8_t>(g, "present");
    const Rows reach = read_rows(g, "reach"), efficiency = read_rows(g, "path_efficiency");
    const auto n = static_cast<std::size_t>(s.trials);
    if (seeds.size() != n || present.size() != n || static_cast<std::size_t>(reach.rows()) != n ||
        reach.rows() != efficiency.rows() || reach.cols() != efficiency.cols()) {
      throw InputError(s.path, "/experiments/" + e.name +
                                   ": trial_seeds, present and reach do not have a row per trial");
    }
    const Group populations = g.open("populations");
    e.trials.resize(n);
    for (std::size_t t = 0; t < n; ++t) {
      if (present[t] == 0) continue;
      RetestSource::StoredTrial stored;
      stored.seed = seeds[t];
      const std::string group = trial_group_name(static_cast<int>(t));
      stored.population = read_population(populations.open(group));
      require_finite_population(stored.population,
                                s.path + ": /experiments/" + e.name + "/populations/" + group);
      const auto i = static_cast<Eigen::Index>(t);
      if (reach.cols() > 0) {
        stored.reach = reach(i, reach.cols() - 1);
        stored.path_efficiency = efficiency(i, efficiency.cols() - 1);
      }
      e.trials[t] = std::move(stored);
    }
    s.experiments.push_back(std::move(e));
  }
}

// The experiment `e` of the source as a retest tests it: its stored configuration in this
// The JSON pointers of the values `changes` sets (its leaves, "/test/interval").
void change_pointers(const nlohmann::json& j, const std::string& at,
                     std::vector<std::string>& out) {
  if (!j.is_object() || j.empty()) {
    out.push_back(at);
    return;
  }
  for (const auto& [key, value] : j.items())
    change_pointers(value, at + "/" + pointer_token(key), out);
}

// The problems of a changed configuration, named by the changes' source: a problem at a value
// the changes set, or inside one, by its pointer; one elsewhere (a cross rule naming a stored
// value, "/iterations must be a multiple of /test/interval") by the changed values that caused
// it, with the stored value's pointer in the rule.
std::vector<InputProblem> attribute_to_changes(const InputError& error,
                                               const RetestOptions& options) {
  std::vector<std::string> changed;
  change_pointers(options.changes, "", changed);
  std::string changed_list;
  for (const std::string& c : changed) changed_list += (changed_list.empty() ? "" : ", ") + c;
  std::vector<InputProblem> problems;
  for (const InputProblem& p : error.problems()) {
    bool inside = false;
    for (const std::string& c : changed) {
      inside = inside || p.where == c || p.where.rfind(c + "/", 0) == 0 ||
               c.rfind(p.where + "/", 0) == 0;
    }
    if (inside) {
      problems.push_back({options.changes_source + ": " + p.where, p.rule});
    } else {
      problems.push_back({options.changes_source + ": " + changed_list,
                          "makes the stored configuration invalid: " + p.where + " " + p.rule});
    }
  }
  return problems;
}

// engine's resolved form (a key an earlier engine did not write takes the value that engine
// used), with the changes merged on.
Experiment retest_experiment(const RetestSource& source, const RetestSource::StoredExperiment& e,
                             const RetestOptions& options) {
  nlohmann::json stored;
  try {
    stored = upgrade_resolved(e.config);
  } catch (const InputError& error) {
    std::vector<InputProblem> problems;
    for (const InputProblem& p : error.problems()) {
      problems.push_back({source.path + ": experiment " + e.name + ": config" + p.where, p.rule});
    }
    throw InputError(std::move(problems));
  }
  Experiment x;
  x.name = e.name;
  try {
    x.config = trial_config_from_json(merge_patch(stored, options.changes));
  } catch (const InputError& error) {
    throw InputError(attribute_to_changes(error, options));
  }
  x.resolved = to_json(x.config);
  x.hash = config_hash(x.resolved);
  return x;
}

// Every task's start posture, normalised, and the learnt model's error there (RetestTask).
std::vector<RetestTask> task_records(const Trial& trial, const std::vector<TaskOutcome>& outcomes) {
  const arm::ArmModel& model = trial.model();
  const KinematicsLearner& learner = trial.learner();
  const std::unique_ptr<LearnerWorkspace> ws = learner.make_workspace();
  LocalModelSet models(3, model.dof());
  Eigen::MatrixXd mean(3, model.dof());
  std::vector<RetestTask> out;
  out.reserve(outcomes.size());
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    check_stop_every(static_cast<long long>(i), 256);
    const arm::JointVector& q = trial.test_tasks()[i].start;
    RetestTask t;
    t.outcome = outcomes[i];
    t.start = model.normalise(q);
    learner.look_at(q, *ws);
    learner.models(*ws, models);
    t.models = models.size();
    Eigen::Vector3d xi;
    arm::Jacobian truth;
    arm::task_kinematics(trial.body(), trial.config().task_space, q, xi, &truth);
    mean.setZero();
    double activity = 0.0;
    for (int k = 0; k < models.size(); ++k) {
      mean += models.activity(k) * models.jacobian(k);
      activity += models.activity(k);
    }
    t.jacobian_error = activity > 0.0 ? (mean / activity - truth).norm() / truth.norm()
                                      : std::numeric_limits<double>::quiet_NaN();
    out.push_back(std::move(t));
  }
  return out;
}

std::string population_source(const RetestSource& s, const std::string& experiment, int trial) {
  if (s.format == "xcsf-arm trial") return s.path + ": /population";
  return s.path + ": /experiments/" + experiment + "/populations/" + trial_group_name(trial);
}

}  // namespace

RetestSource read_retest_source(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{path, true};
  RetestSource s;
  s.path = path;
  const Handle file = open_for_reading(ctx, std::vector<std::string>{kTrialFormat, kResultsFormat},
                                       kResultsSchemaVersion, &s.format);
  const Group root = Group::root(file.get(), ctx);
  if (s.format == kTrialFormat) {
    read_trial_source(root, s);
  } else {
    read_results_source(root, s);
  }
  return s;
}

const std::vector<std::string>& retest_keys() {
  static const std::vector<std::string> keys = {"test", "controller", "null_space_gain", "noise",
                                                "movement"};
  return keys;
}

nlohmann::json read_retest_changes(const std::string& path) {
  const nlohmann::json j = read_json_file(path, "test configuration");
  if (!j.is_object()) {
    throw InputError(path,
                     "must hold a JSON object with any of test, controller, "
                     "null_space_gain, noise and movement (not " +
                         json_type_name(j) + ")");
  }
  std::vector<InputProblem> problems;
  for (const auto& [key, value] : j.items()) {
    const auto& keys = retest_keys();
    if (std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
    problems.push_back({path + ": /" + key,
                        "a retest changes only how the stored populations are tested: test, "
                        "controller, null_space_gain, noise and movement (what was learnt stays "
                        "as stored)"});
  }
  if (!problems.empty()) throw InputError(std::move(problems));
  return j;
}

RetestResult retest(const RetestSource& source, const RetestOptions& options) {
  RetestResult result;
  result.manifest.study = source.study;
  result.manifest.seed = source.seed;
  result.manifest.trials = source.trials;
  result.manifest.source = source.manifest;
  struct Job {
    const RetestSource::StoredTrial* stored;
    const Experiment* experiment;
    int trial;
  };
  std::vector<Job> jobs;
  result.manifest.experiments.reserve(source.experiments.size());
  for (const RetestSource::StoredExperiment& e : source.experiments) {
    result.manifest.experiments.push_back(retest_experiment(source, e, options));
  }
  for (std::size_t k = 0; k < source.experiments.size(); ++k) {
    const RetestSource::StoredExperiment& e = source.experiments[k];
    for (std::size_t t = 0; t < e.trials.size(); ++t) {
      if (e.trials[t])
        jobs.push_back({&*e.trials[t], &result.manifest.experiments[k], static_cast<int>(t)});
    }
  }
  result.trials.resize(jobs.size());
  std::vector<std::exception_ptr> errors(jobs.size());
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t j = next++; j < jobs.size(); j = next++) {
      try {
        const auto started = std::chrono::steady_clock::now();
        const Job& job = jobs[j];
        TrialConfig config = job.experiment->config;
        config.seed = job.stored->seed;
        const std::unique_ptr<Trial> trial =
            Trial::at_end(config, job.stored->population,
                          population_source(source, job.experiment->name, job.trial));
        RetestedTrial& out = result.trials[j];
        out.experiment = job.experiment->name;
        out.trial = job.trial;
        std::vector<TaskOutcome> outcomes;
        out.test = trial->test(options.tasks ? &outcomes : nullptr);
        if (options.tasks) out.tasks = task_records(*trial, outcomes);
        if (config.movement.enabled) out.movement = trial->movement();
        out.stored_reach = job.stored->reach;
        out.stored_path_efficiency = job.stored->path_efficiency;
        out.seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      } catch (...) {
        errors[j] = std::current_exception();
        next = jobs.size();  // the first error ends the retest; the others are not started
      }
    }
  };
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int wanted = options.jobs > 0 ? options.jobs : cores;
  const int workers = std::max(1, std::min<int>(wanted, static_cast<int>(jobs.size())));
  std::vector<std::thread> threads;
  for (int w = 1; w < workers; ++w) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return result;
}

void write_retest_tasks(const std::string& path, const RetestResult& result) {
  std::string csv = "experiment,trial,task,reached,steps,path_efficiency,models,jacobian_error";
  const int n = result.trials.empty() || result.trials[0].tasks.empty()
                    ? 0
                    : static_cast<int>(result.trials[0].tasks[0].start.size());
  for (int j = 1; j <= n; ++j) csv.append(",x").append(std::to_string(j));
  csv += "\n";
  char number[64];
  const auto put = [&](double v) {
    std::snprintf(number, sizeof number, "%.17g", v);
    csv += ',';
    csv += number;
  };
  for (const RetestedTrial& t : result.trials) {
    for (std::size_t i = 0; i < t.tasks.size(); ++i) {
      const RetestTask& task = t.tasks[i];
      csv.append(t.experiment).append(1, ',').append(std::to_string(t.trial));
      csv.append(1, ',').append(std::to_string(i));
      csv.append(task.outcome.reached ? ",1," : ",0,").append(std::to_string(task.outcome.steps));
      put(task.outcome.efficiency);
      csv.append(1, ',').append(std::to_string(task.models));
      put(task.jacobian_error);
      for (Eigen::Index j = 0; j < task.start.size(); ++j) put(task.start[j]);
      csv += "\n";
    }
  }
  write_file_atomically(path, csv);
}

void write_retest_results(const std::string& out_path, const RetestSource& source,
                          const RetestOptions& options, const RetestResult& result) {
  nlohmann::json configs = nlohmann::json::object();
  for (const RetestSource::StoredExperiment& e : source.experiments) {
    configs[e.name] = config_hash(e.config);
  }
  const std::vector<std::pair<std::string, std::string>> provenance = {
      {"retest_source", source.path},
      {"retest_source_format", source.format},
      {"retest_source_engine_version", source.engine_version},
      {"retest_source_configs", configs.dump()},
      {"retest_changes", options.changes.dump()}};
  write_results_file(
      out_path, result.manifest,
      [&](const Experiment& e) {
        ExperimentTrials x;
        const auto n = static_cast<std::size_t>(result.manifest.trials);
        x.trials.resize(n);
        x.present.assign(n, 0);
        x.seeds.assign(n, 0);
        x.test_iterations = {e.config.iterations};
        const auto stored =
            std::find_if(source.experiments.begin(), source.experiments.end(),
                         [&](const RetestSource::StoredExperiment& s) { return s.name == e.name; });
        for (const RetestedTrial& t : result.trials) {
          if (t.experiment != e.name) continue;
          const auto i = static_cast<std::size_t>(t.trial);
          const RetestSource::StoredTrial& s = *stored->trials[i];
          TrialRecords records;
          records.tests = {t.test};
          records.population = s.population;
          records.movement = t.movement;
          records.seconds = t.seconds;
          x.trials[i] = std::move(records);
          x.present[i] = 1;
          x.seeds[i] = s.seed;
        }
        return x;
      },
      provenance);
}

}  // namespace xcsfarm::engine
