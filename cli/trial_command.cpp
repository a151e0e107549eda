// xcsf-arm trial: one trial of the paper's experiment (learning by goal babbling, offline tests,
// optionally the single movement), printed as one JSON object. The quick look at one trial.

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"
#include "core/json_reader.hpp"
#include "engine/files.hpp"
#include "engine/outputs.hpp"
#include "engine/stop.hpp"
#include "engine/study.hpp"
#include "engine/trial.hpp"

namespace xcsfarm::cli {
namespace {

struct TrialFlags {
  std::string config;
  std::string learner;
  std::string space;
  // Absent flags leave the file's (or the default) value; present ones are validated as JSON.
  std::optional<std::int64_t> population;
  std::optional<std::int64_t> iterations;
  std::optional<std::uint64_t> seed;
  std::optional<std::int64_t> test_tasks;
  std::optional<std::int64_t> test_interval;
  bool movement = false;
  std::string records;
  bool progress = false;
  int jobs = 1;
};

nlohmann::json load_config(const std::string& path) {
  if (path.empty()) return nlohmann::json::object();
  return read_json_file(path, "trial configuration");
}

nlohmann::json rows_json(const engine::Rows& m) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    out.push_back(std::vector<double>(m.row(r).data(), m.row(r).data() + m.cols()));
  }
  return out;
}

// A record as a JSON object, one key per column (engine/records.hpp).
template <typename Record>
nlohmann::json record_json(const Record& record) {
  nlohmann::json out = nlohmann::json::object();
  engine::for_each_column(record, [&](const auto& value, const engine::RecordColumn& column) {
    out[column.name] = value;
  });
  return out;
}

template <typename Record>
nlohmann::json records_array(const std::vector<Record>& records) {
  nlohmann::json out = nlohmann::json::array();
  for (const Record& r : records) out.push_back(record_json(r));
  return out;
}

// A population column: one number per field, or one array (its entry, flattened) per field.
nlohmann::json column_json(const FieldColumn& c, std::int64_t fields) {
  const std::size_t width = c.entries_per_field();
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t f = 0; f < static_cast<std::size_t>(fields); ++f) {
    if (c.shape.empty()) {
      out.push_back(c.integer ? nlohmann::json(c.integers[f]) : nlohmann::json(c.reals[f]));
      continue;
    }
    nlohmann::json row = nlohmann::json::array();
    for (std::size_t k = 0; k < width; ++k) {
      row.push_back(c.integer ? nlohmann::json(c.integers[f * width + k])
                              : nlohmann::json(c.reals[f * width + k]));
    }
    out.push_back(std::move(row));
  }
  return out;
}

nlohmann::json records_json(const engine::TrialRecords& r, const engine::TrialConfig& config) {
  nlohmann::json population = nlohmann::json::object();
  for (const FieldColumn& c : r.population.columns) {
    population[c.name] = column_json(c, r.population.count);
  }
  const FieldColumn* extents = r.population.column("extents");
  nlohmann::json out = {{"config", engine::to_json(config)},
                        {"tests", records_array(r.tests)},
                        {"curve", records_array(r.curve)},
                        {"population", population},
                        {"extents", extents != nullptr ? column_json(*extents, r.population.count)
                                                       : nlohmann::json::array()}};
  if (r.movement.q.rows() > 0) {
    out["movement"] = {{"q", rows_json(r.movement.q)},
                       {"cartesian", rows_json(r.movement.cartesian)},
                       {"egocentric", rows_json(r.movement.egocentric)},
                       {"distance", r.movement.distance},
                       {"switch_at", r.movement.switch_at},
                       {"reached_at", r.movement.reached_at}};
  }
  return out;
}

int run_trial(const TrialFlags& f) {
  nlohmann::json j = load_config(f.config);
  if (!j.is_object()) throw InputError(f.config, "must hold a JSON object");
  // Flags override the file; the merged document is validated as a whole, so a bad flag value is
  // reported by its JSON pointer.
  // The flags given, by the pointer each sets, so that a problem there names the flag.
  std::vector<std::pair<std::string, std::string>> flags;
  const auto set = [&](const char* flag, const char* pointer, nlohmann::json value) {
    j[nlohmann::json::json_pointer(pointer)] = std::move(value);
    flags.emplace_back(pointer, flag);
  };
  if (!f.learner.empty()) set("--learner", "/learner", f.learner);
  if (!f.space.empty()) set("--task-space", "/task_space", f.space);
  if (f.population) set("--population", "/xcsf/max_population", *f.population);
  if (f.iterations) set("--iterations", "/iterations", *f.iterations);
  if (f.seed) set("--seed", "/seed", *f.seed);
  if (f.test_tasks) set("--test-tasks", "/test/tasks", *f.test_tasks);
  if (f.test_interval) set("--test-interval", "/test/interval", *f.test_interval);
  if (f.movement) set("--movement", "/movement/enabled", true);
  const std::string base_dir =
      f.config.empty() ? "." : std::filesystem::path(f.config).parent_path().string();
  engine::TrialConfig config;
  try {
    config = engine::trial_config_from_json(j, "", base_dir.empty() ? "." : base_dir);
  } catch (const InputError& error) {
    std::vector<InputProblem> problems;
    for (InputProblem p : error.problems()) {
      std::string source = f.config;
      for (const auto& [pointer, flag] : flags) {
        if (p.where == pointer) source = flag;
      }
      if (!source.empty()) p.where = source + ": " + p.where;
      problems.push_back(std::move(p));
    }
    throw InputError(std::move(problems));
  }
  engine::OutputCheck outputs;
  outputs.input("--config", f.config);
  if (const auto arm = j.find("arm"); arm != j.end() && arm->is_string()) {
    const std::filesystem::path file =
        std::filesystem::path(base_dir.empty() ? "." : base_dir) / arm->get<std::string>();
    std::error_code ec;
    if (std::filesystem::is_regular_file(file, ec)) outputs.input("the arm file", file.string());
  }
  outputs.output("--records", f.records);
  outputs.verify();

  // Learning, the offline tests and the movement check for SIGINT and SIGTERM (engine/stop.hpp).
  engine::install_stop_handlers();
  engine::Trial trial(config);
  const int threads = f.jobs > 0 ? f.jobs : static_cast<int>(std::thread::hardware_concurrency());
  trial.set_test_threads(threads);
  engine::TrialRecords records;
  engine::with_test_threads(threads, [&] {
    records = trial.run([&](const engine::TestPoint& t) {
      if (f.progress) {
        std::cerr << "iteration " << t.iteration << ": reach " << t.result.reach_share
                  << ", path efficiency " << t.result.path_efficiency << "\n";
      }
    });
  });
  const engine::LearnerStatistics s = trial.learner().statistics();
  nlohmann::json out = {
      {"learner", engine::learner_name(config.learner)},
      {"task_space", arm::task_space_name(config.task_space)},
      {"arm", config.arm.name},
      {"iterations", config.iterations},
      {"seed", config.seed},
      {"final_reach", records.tests.empty() ? 0.0 : records.tests.back().result.reach_share},
      {"final_path_efficiency",
       records.tests.empty() ? 0.0 : records.tests.back().result.path_efficiency},
      {"macro", s.macro},
      {"micro", s.micro},
      {"seconds", records.seconds},
      {"tests", records_array(records.tests)}};
  out.update(trial.learner().report());
  if (records.movement.q.rows() > 0) {
    const auto& m = records.movement;
    out["movement"] = {
        {"reached_at", m.reached_at},
        {"final_distance", m.distance.back()},
        {"final_q", std::vector<double>(m.q.row(m.q.rows() - 1).data(),
                                        m.q.row(m.q.rows() - 1).data() + m.q.cols())}};
  }
  if (!f.records.empty()) {
    engine::write_file_atomically(f.records, records_json(records, config).dump() + "\n");
  }
  std::cout << out.dump(2) << "\n";
  return kExitOk;
}

}  // namespace

void add_trial_command(CLI::App& app, std::function<int()>& action) {
  auto f = std::make_shared<TrialFlags>();
  CLI::App* cmd = app.add_subcommand(
      "trial", "Run one trial (goal babbling, offline tests every test.interval iterations)");
  cmd->add_option("--config", f->config, "Trial configuration (JSON); flags override it");
  cmd->add_option("--learner", f->learner, "xcsf, oracle or stale_oracle (as /learner)");
  cmd->add_option("--task-space", f->space, "cartesian or egocentric");
  add_integer_option(cmd, "--population", f->population, "XCSF's maximum population N");
  add_integer_option(cmd, "--iterations", f->iterations, "Learning iterations");
  add_integer_option(
      cmd, "--seed", f->seed,
      "The trial's seed (with a study's config and trial_seeds: rerun one of its trials)");
  add_integer_option(cmd, "--test-tasks", f->test_tasks, "Tasks per offline test");
  add_integer_option(cmd, "--test-interval", f->test_interval, "Iterations between offline tests");
  cmd->add_flag("--movement", f->movement,
                "Run the single movement (paper section 4.4) at the end");
  cmd->add_option("--records", f->records, "Write the full records (JSON) to this file");
  cmd->add_flag("--progress", f->progress, "Print each test point to stderr");
  add_integer_option(cmd, "--jobs,-j", f->jobs,
                     "Threads for the offline tests' tasks (default 1; 0: all cores); the results "
                     "are the same for any number")
      ->check(integer_range(0, engine::kMaxJobs, "0: all cores"));
  cmd->callback([f, &action] { action = [f] { return run_trial(*f); }; });
}

}  // namespace xcsfarm::cli
