// xcsf-arm: the command line. A thin main (STYLE.md item 10): CLI11 parses the flags, each
// subcommand calls the libraries, and exceptions map to exit codes (0 ok, 1 failure, 2 bad input).

#include <CLI/CLI.hpp>
#include <csignal>
#include <exception>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/check.hpp"
#include "core/errors.hpp"
#include "engine/version.hpp"

int main(int argc, char** argv) {
  using namespace xcsfarm;
  // A write past the file-size limit (ulimit -f, a quota) then fails with EFBIG, which the file
  // helpers report naming the file, instead of killing the process with SIGXFSZ.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{
      "xcsf-arm: learning local linear Jacobians for robot arm control with XCSF "
      "(Stalph & Butz 2012)"};
  app.set_version_flag("--version", engine::version_string());
  app.require_subcommand(1);
  std::function<int()> action;
  cli::add_arm_command(app, action);
  cli::add_reach_command(app, action);
  cli::add_fit_command(app, action);
  cli::add_trial_command(app, action);
  cli::add_validate_command(app, action);
  cli::add_study_commands(app, action);
  cli::add_slurm_command(app, action);
  cli::add_reference_commands(app, action);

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
    return cli::kExitBadInput;
  }
  try {
    return action ? action() : cli::kExitFailure;
  } catch (const InputError& e) {
    std::cerr << "xcsf-arm: invalid input:\n";
    for (const auto& p : e.problems()) std::cerr << "  " << p.where << ": " << p.rule << "\n";
    return cli::kExitBadInput;
  } catch (const InvariantError& e) {
    std::cerr << "xcsf-arm: internal error (please report): " << e.what() << "\n";
    return cli::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "xcsf-arm: error: " << e.what() << "\n";
    return cli::kExitFailure;
  }
}
