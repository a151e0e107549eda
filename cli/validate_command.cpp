// xcsf-arm validate: checks a study manifest and prints what it would run, running nothing.

#include <iostream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "engine/manifest.hpp"

namespace xcsfarm::cli {
namespace {

int run_validate(const std::string& path) {
  const engine::Manifest m = engine::load_manifest(path);
  std::int64_t iterations = 0;
  std::cout << "study " << m.study << ": " << m.experiments.size() << " experiment(s) x "
            << m.trials << " trial(s), seed " << m.seed
            << (m.shared_seeds ? " (shared by the experiments)" : "") << "\n";
  for (const engine::Experiment& e : m.experiments) {
    const engine::TrialConfig& c = e.config;
    std::cout << "  " << e.name << ": " << engine::learner_name(c.learner) << ", "
              << arm::task_space_name(c.task_space) << ", arm " << c.arm.name << ", N "
              << c.xcsf.max_population << ", " << c.iterations << " iterations, test every "
              << c.test.interval << " on " << c.test.tasks << " tasks"
              << (c.movement.enabled ? ", single movement" : "") << "  [config " << e.hash << "]\n";
    for (const engine::BodyEvent& event : c.events) {
      std::cout << "    at " << event.at << ": " << arm::to_json(event.change).dump() << "\n";
    }
    iterations += c.iterations * m.trials;
  }
  std::cout << "total: " << m.experiments.size() * static_cast<std::size_t>(m.trials) << " trials, "
            << iterations << " learning iterations\n";
  return kExitOk;
}

}  // namespace

void add_validate_command(CLI::App& app, std::function<int()>& action) {
  auto path = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "validate", "Check a study manifest and print its expanded experiments; runs nothing");
  cmd->add_option("manifest", *path, "The study manifest (JSON)")->required();
  cmd->callback([path, &action] { action = [path] { return run_validate(*path); }; });
}

}  // namespace xcsfarm::cli
