// xcsf-arm retest: the offline test (and the single movement) rerun on the final populations of
// a trial file or a study's results.h5 under another test configuration, without relearning
// (engine/retest.hpp). Prints a JSON array with one object per trial; --out writes a results file.

#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"
#include "engine/outputs.hpp"
#include "engine/retest.hpp"
#include "engine/stop.hpp"
#include "engine/study.hpp"

namespace xcsfarm::cli {
namespace {

struct RetestFlags {
  std::string source;
  std::string test;
  std::string out;
  std::string tasks;
  int jobs = 0;
};

int run_retest(const RetestFlags& f) {
  engine::OutputCheck outputs;
  outputs.input("source", f.source);
  outputs.input("--test", f.test);
  outputs.output("--out", f.out);
  outputs.output("--tasks", f.tasks);
  outputs.verify();
  engine::RetestOptions options;
  if (!f.test.empty()) {
    options.changes = engine::read_retest_changes(f.test);
    options.changes_source = f.test;
  }
  options.jobs = f.jobs;
  options.tasks = !f.tasks.empty();
  const engine::RetestSource source = engine::read_retest_source(f.source);
  std::size_t present = 0;
  for (const auto& e : source.experiments) {
    for (const auto& t : e.trials) present += t.has_value() ? 1 : 0;
  }
  if (present == 0) {
    throw InputError(f.source,
                     "holds no finished trial (merged before any trial of the study was done): "
                     "nothing to retest");
  }
  engine::install_stop_handlers();
  const engine::RetestResult result = engine::retest(source, options);
  if (!f.out.empty()) engine::write_retest_results(f.out, source, options, result);
  if (!f.tasks.empty()) engine::write_retest_tasks(f.tasks, result);
  nlohmann::json out = nlohmann::json::array();
  for (const engine::RetestedTrial& t : result.trials) {
    nlohmann::json j = {{"experiment", t.experiment},
                        {"trial", t.trial},
                        {"reach", t.test.result.reach_share},
                        {"path_efficiency", t.test.result.path_efficiency},
                        {"path_efficiency_all", t.test.result.path_efficiency_all},
                        {"mean_steps", t.test.result.mean_steps},
                        {"tasks", t.test.result.tasks},
                        {"reached", t.test.result.reached},
                        {"stored_reach", t.stored_reach},
                        {"stored_path_efficiency", t.stored_path_efficiency}};
    if (t.movement.q.rows() > 0) {
      j["movement"] = {{"reached_at", t.movement.reached_at},
                       {"final_distance", t.movement.distance.back()}};
    }
    out.push_back(std::move(j));
  }
  std::cout << out.dump(2) << "\n";
  return kExitOk;
}

}  // namespace

void add_retest_command(CLI::App& app, std::function<int()>& action) {
  auto f = std::make_shared<RetestFlags>();
  CLI::App* cmd = app.add_subcommand(
      "retest",
      "Rerun the offline test (and the single movement) on the final populations of a trial "
      "file or a study's results.h5, under another test configuration, without relearning");
  cmd->add_option("source", f->source,
                  "A trial file (trials/<experiment>/trial-NNN.h5) or a "
                  "study's results.h5")
      ->required();
  cmd->add_option("--test", f->test,
                  "JSON object merged onto every trial's configuration: any of test, controller, "
                  "null_space_gain, noise, movement (default: the trials' own)");
  cmd->add_option("--out", f->out,
                  "Write the retest as a results file (the layout of results.h5, one test point "
                  "per trial) with the source's provenance");
  cmd->add_option("--tasks", f->tasks,
                  "Write every task as CSV: how it ended, its start posture (normalised) and the "
                  "learnt model's Jacobian error there");
  add_integer_option(cmd, "--jobs,-j", f->jobs, "Trials tested in parallel (default 0: all cores)")
      ->check(integer_range(0, engine::kMaxJobs, "0: all cores"));
  cmd->callback([f, &action] { action = [f] { return run_retest(*f); }; });
}

}  // namespace xcsfarm::cli
