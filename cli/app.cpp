#include "cli/app.hpp"

#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/check.hpp"
#include "core/errors.hpp"
#include "engine/stop.hpp"
#include "engine/version.hpp"

namespace xcsfarm::cli {

int run(int argc, char** argv, const Hooks& hooks) {
  // A write past the file-size limit (ulimit -f, a quota) then fails with EFBIG, which the file
  // helpers report naming the file, instead of killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{
      "xcsf-arm: learning local linear Jacobians for robot arm control with XCSF "
      "(Stalph & Butz 2012)"};
  app.set_version_flag("--version", engine::version_string());
  app.require_subcommand(1);
  std::function<int()> action;
  add_arm_command(app, action);
  add_reach_command(app, action);
  add_fit_command(app, action);
  add_trial_command(app, action);
  add_retest_command(app, action);
  add_validate_command(app, action);
  add_study_commands(app, action, hooks);
  add_slurm_command(app, action);
  add_reference_commands(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "xcsf-arm: " << e.what() << "\n(run 'xcsf-arm --help' for usage)\n";
    return kExitBadInput;
  }
  try {
    return action ? action() : kExitFailure;
  } catch (const engine::StopRequested& stop) {
    // A command that found a stop request in a long loop (merge, export, trial, retest, fit, reach;
    // run and resume checkpoint and report theirs themselves): it left no partial file.
    std::cerr << "xcsf-arm: stopped by " << (stop.signal == SIGINT ? "SIGINT" : "SIGTERM")
              << " before finishing; nothing partial was left behind\n";
    return 128 + stop.signal;
  } catch (const InputError& e) {
    std::cerr << "xcsf-arm: invalid input:\n";
    for (const auto& p : e.problems()) std::cerr << "  " << p.where << ": " << p.rule << "\n";
    return kExitBadInput;
  } catch (const InvariantError& e) {
    std::cerr << "xcsf-arm: internal error (please report): " << e.what() << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "xcsf-arm: error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace xcsfarm::cli
