#pragma once
// Runs the xcsf-arm binary with arguments and captures its exit code, stdout and stderr.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace xcsfarm::testing {

struct CliResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs the shell command `command`, which must send its stderr to `err_path`: its exit code (128
// + the signal when one ended it), its stdout, and the content of `err_path`.
inline CliResult run_shell(const std::string& command, const std::string& err_path) {
  CliResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) result.out.append(buffer, n);
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  result.err = read_file(err_path);
  return result;
}

// `args` is passed to /bin/sh after the binary's path, so quote as in a shell; `env` (e.g.
// "NAME=value") precedes the binary, which is `binary` (default xcsf-arm itself).
inline CliResult run_cli(const std::string& args, const std::string& env = "",
                         const std::string& binary = XCSFARM_CLI) {
  static int counter = 0;
  const std::string err_path = ::testing::TempDir() + "/cli_stderr_" + std::to_string(getpid()) +
                               "_" + std::to_string(++counter) + ".txt";
  const std::string command =
      env + (env.empty() ? "" : " ") + "'" + binary + "' " + args + " 2>'" + err_path + "'";
  CliResult result = run_shell(command, err_path);
  std::remove(err_path.c_str());
  return result;
}

#ifdef XCSFARM_CLI_TESTING
// xcsf-arm with the failure seam: XCSFARM_FAIL_AT=<experiment>/<trial>@<iteration> in `env` makes
// that trial fail (tests/cli/xcsf_arm_testing.cpp).
inline CliResult run_cli_testing(const std::string& args, const std::string& env) {
  return run_cli(args, env, XCSFARM_CLI_TESTING);
}
#endif

// Test processes run in parallel: every temporary name carries the process id.
inline std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + std::to_string(getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace xcsfarm::testing
