// xcsf-arm slurm: writes a study's trials that are not done as a Slurm job array plus a merge job
// that depends on it, and with --submit hands both to sbatch (docs/SLURM.md).

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"
#include "engine/manifest.hpp"
#include "engine/outputs.hpp"
#include "engine/results.hpp"
#include "engine/slurm.hpp"
#include "engine/study.hpp"
#include "engine/trial_file.hpp"

extern char** environ;

namespace xcsfarm::cli {
namespace {

namespace fs = std::filesystem;

struct SlurmFlags {
  std::string manifest;
  engine::SlurmOptions options;
  bool submit = false;
  bool wait = false;
};

struct ProgramResult {
  int exit_code = 0;
  std::string out;
};

// Runs `argv` (found on PATH) with its stdout captured and its stderr passed through. Throws
// std::runtime_error when it cannot be started.
ProgramResult run_program(const std::vector<std::string>& argv) {
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  if (spawned != 0) {
    ::close(pipe_fds[0]);
    throw std::runtime_error("cannot run " + argv[0] + ": " + std::strerror(spawned) +
                             (spawned == ENOENT ? " (is this a Slurm submission host? without "
                                                  "--submit the scripts are only written)"
                                                : ""));
  }
  ProgramResult result;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(pipe_fds[0], buffer, sizeof buffer);
    if (n > 0) {
      result.out.append(buffer, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  ::close(pipe_fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

// sbatch --parsable prints "jobid" or "jobid;cluster".
std::string job_id(const ProgramResult& r, const std::string& script) {
  std::string id = r.out.substr(0, r.out.find_first_of(";\n"));
  if (r.exit_code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
    throw std::runtime_error("sbatch did not submit " + script + " (exit code " +
                             std::to_string(r.exit_code) + ", output \"" + r.out + "\")");
  }
  return id;
}

bool complete_results(const std::string& study_dir) {
  const std::string path = study_dir + "/results.h5";
  try {
    return fs::exists(path) && engine::results_complete(path);
  } catch (const std::exception&) {
    return false;
  }
}

// After --wait: the study's state from its own files. Exit 0 only when every trial is done and
// results.h5 holds them all.
int report_after_wait(const engine::Manifest& manifest, const std::string& study_dir) {
  std::vector<std::string> not_done;
  for (const engine::TrialView& v : engine::study_status(study_dir, manifest)) {
    if (v.status.state == engine::TrialState::kDone) continue;
    std::string line =
        engine::trial_name(v.experiment, v.trial) + " " + engine::trial_state_name(v.status.state);
    if (!v.status.message.empty()) line += ": " + v.status.message;
    not_done.push_back(line);
  }
  if (!not_done.empty()) {
    std::cerr << "xcsf-arm: " << not_done.size()
              << " trial(s) are not done (run this command again to resubmit them):\n";
    for (const std::string& line : not_done) std::cerr << "  " << line << "\n";
    return kExitFailure;
  }
  if (!complete_results(study_dir)) {
    std::cerr << "xcsf-arm: every trial is done but results.h5 is not complete (see the merge "
                 "job's log; xcsf-arm merge "
              << engine::shell_quote(study_dir) << " writes it)\n";
    return kExitFailure;
  }
  std::cout << "every trial is done; results.h5 is complete\n";
  return kExitOk;
}

int run_slurm(SlurmFlags& f) {
  if (f.wait && !f.submit) throw InputError("--wait", "needs --submit");
  const engine::Manifest manifest = engine::load_manifest(f.manifest);
  engine::check_study_output(
      "--out", f.options.out_dir.empty() ? "results/" + manifest.study : f.options.out_dir);
  f.options.manifest_path = fs::absolute(f.manifest).string();
  std::error_code ec;
  f.options.executable = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec) throw std::runtime_error("cannot find this program's path: " + ec.message());

  engine::SlurmPlan plan = engine::plan_slurm(manifest, f.options);
  for (const std::string& w : plan.warnings) std::cerr << w << "\n";
  int to_run = 0;
  for (const auto& t : plan.tasks) to_run += static_cast<int>(t.trials.size());
  std::cout << "study " << manifest.study << " in " << plan.study_dir << ": " << plan.total
            << " trial(s), " << plan.done << " done, " << plan.running.size() << " running, "
            << to_run << " to run\n";
  if (!plan.running.empty()) {
    std::cout << "left to the live processes running them:";
    for (const std::string& name : plan.running) std::cout << " " << name;
    std::cout << "\n";
  }
  if (plan.tasks.empty()) {
    std::cout << "nothing to submit";
    if (plan.done == plan.total) {
      std::cout << ": every trial is done; "
                << (complete_results(plan.study_dir)
                        ? "results.h5 is complete"
                        : "xcsf-arm merge " + engine::shell_quote(plan.study_dir) +
                              " writes results.h5");
    }
    std::cout << "\n";
    return kExitOk;
  }
  engine::write_slurm_scripts(plan, manifest, f.options);
  std::cout << "wrote " << plan.array_script << " (" << plan.tasks.size() << " array task(s)";
  if (f.options.throttle > 0) std::cout << ", at most " << f.options.throttle << " at once";
  std::cout << ")\nwrote " << plan.merge_script << " (xcsf-arm merge, after the array)\n";
  if (plan.tasks.size() > 1000) {
    std::cout << "note: " << plan.tasks.size()
              << " array tasks: many clusters allow at most 1,000 (MaxArraySize, see 'scontrol "
                 "show config'); --trials-per-task makes fewer\n";
  }
  if (!f.submit) {
    std::cout << "submit with:\n  job=$(sbatch --parsable "
              << engine::shell_quote(plan.array_script)
              << ") && sbatch --dependency=afterany:${job%%;*} "
              << engine::shell_quote(plan.merge_script)
              << "\n(or run this command again with --submit)\n";
    return kExitOk;
  }

  const std::string array_job =
      job_id(run_program({"sbatch", "--parsable", plan.array_script}), plan.array_script);
  std::cout << "submitted array job " << array_job << " (" << plan.tasks.size() << " task(s))\n"
            << std::flush;
  std::vector<std::string> merge_args = {"sbatch", "--parsable",
                                         "--dependency=afterany:" + array_job};
  if (f.wait) merge_args.push_back("--wait");
  merge_args.push_back(plan.merge_script);
  const ProgramResult merge = run_program(merge_args);
  if (f.wait && merge.exit_code != 0 && !merge.out.empty()) {
    // sbatch --wait exits with the job's exit code, after printing the id.
    std::cout << "submitted merge job " << merge.out.substr(0, merge.out.find_first_of(";\n"))
              << " (after " << array_job << "); it ended with exit code " << merge.exit_code
              << "\n";
    return kExitFailure;
  }
  const std::string merge_job = job_id(merge, plan.merge_script);
  std::cout << "submitted merge job " << merge_job << " (after " << array_job << ")";
  if (!f.wait) {
    std::cout << "\nfollow with: xcsf-arm status " << engine::shell_quote(plan.study_dir)
              << "   (squeue -j " << array_job << "," << merge_job << ")\n";
    return kExitOk;
  }
  std::cout << "; both are over\n";
  return report_after_wait(manifest, plan.study_dir);
}

}  // namespace

void add_slurm_command(CLI::App& app, std::function<int()>& action) {
  auto f = std::make_shared<SlurmFlags>();
  CLI::App* cmd = app.add_subcommand(
      "slurm",
      "Write the study's trials that are not done as a Slurm job array and a merge job after it "
      "(in DIR/slurm/); --submit hands them to sbatch. Run again to resubmit what is left");
  cmd->add_option("manifest", f->manifest, "The study manifest (JSON)")->required();
  cmd->add_option("--out,-o", f->options.out_dir,
                  "The study directory, on a filesystem every node shares (default: "
                  "results/<study>)");
  add_integer_option(cmd, "--trials-per-task", f->options.trials_per_task,
                     "Trials (of one experiment) each array task runs (default 1)");
  add_integer_option(cmd, "--throttle", f->options.throttle,
                     "Array tasks running at once (sbatch --array=...%K; default: no limit)");
  cmd->add_option("--partition", f->options.partition, "Slurm partition (default: the cluster's)");
  cmd->add_option("--time", f->options.time,
                  "Time limit per array task, e.g. 02:00:00 (default: the partition's); at the "
                  "limit the trials checkpoint and resume on resubmission");
  add_integer_option(cmd, "--cpus-per-task", f->options.cpus_per_task,
                     "CPUs per array task, also the trials it runs in parallel (default 1)");
  cmd->add_option("--mem", f->options.mem,
                  "Memory per array task, e.g. 2G (default: the cluster's)");
  cmd->add_flag("--submit", f->submit, "Submit both jobs with sbatch and print their ids");
  cmd->add_flag("--wait", f->wait,
                "With --submit: return only when the merge job is over (sbatch --wait)");
  cmd->callback([f, &action] { action = [f] { return run_slurm(*f); }; });
}

}  // namespace xcsfarm::cli
