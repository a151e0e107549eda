#pragma once
// The xcsf-arm command line as a function, so that a test build can add its seams
// (tests/cli/xcsf_arm_testing.cpp): CLI11 parses the flags, each subcommand calls the libraries,
// and exceptions map to exit codes (0 ok, 1 failure, 2 bad input).

#include <cstdint>
#include <functional>
#include <string>

namespace xcsfarm::cli {

// Seams for tests; empty in the product.
struct Hooks {
  // Passed to every study run (engine::RunOptions::after_learning): may throw to fail a trial.
  std::function<void(const std::string& experiment, int trial, std::int64_t iteration)>
      after_learning;
};

int run(int argc, char** argv, const Hooks& hooks = {});

}  // namespace xcsfarm::cli
