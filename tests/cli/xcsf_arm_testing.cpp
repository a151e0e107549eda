// xcsf-arm with the test seam of study runs (cli/app.hpp):
// XCSFARM_FAIL_AT=<experiment>/<trial>@<it> makes that trial throw once it has learnt at least that
// many iterations, so that failure isolation is tested end to end (run, resume, and the Slurm
// scripts, which run this binary again).

#include <cstdlib>
#include <iostream>
#include <stdexcept>
#include <string>

#include "cli/app.hpp"

int main(int argc, char** argv) {
  xcsfarm::cli::Hooks hooks;
  if (const char* text = std::getenv("XCSFARM_FAIL_AT"); text != nullptr && *text != '\0') {
    const std::string s = text;
    const auto slash = s.rfind('/'), at = s.rfind('@');
    if (slash == std::string::npos || at == std::string::npos || at < slash) {
      std::cerr << "XCSFARM_FAIL_AT must be <experiment>/<trial>@<iteration>\n";
      return 2;
    }
    const std::string experiment = s.substr(0, slash);
    const int trial = std::stoi(s.substr(slash + 1, at - slash - 1));
    const long long iteration = std::stoll(s.substr(at + 1));
    hooks.after_learning = [=](const std::string& e, int t, std::int64_t it) {
      if (e == experiment && t == trial && it >= iteration) {
        throw std::runtime_error("injected failure at iteration " + std::to_string(it));
      }
    };
  }
  return xcsfarm::cli::run(argc, argv, hooks);
}
