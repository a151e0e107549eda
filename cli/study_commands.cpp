// xcsf-arm run | resume | status | merge | export: studies of many trials (docs/USER_GUIDE.md
// section 3). run and resume schedule the trials on a TBB arena and checkpoint them; status reads
// the per-trial status files (safe while a run is going on); merge and export rebuild and convert
// results.h5.

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/outputs.hpp"
#include "engine/results.hpp"
#include "engine/study.hpp"
#include "engine/trial_file.hpp"

namespace xcsfarm::cli {
namespace {

namespace fs = std::filesystem;

std::string trial_number(int trial) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%03d", trial);
  return digits;
}

struct RunFlags {
  std::vector<std::string> manifests;  // run: one or more
  std::string dir;
  int jobs = 0;
  std::optional<std::string> trials;
  std::vector<std::string> experiments;
  bool restart = false;
  bool skip_running = false;
  bool quiet = false;
  int checkpoint_every = 1;
};

int report(const engine::RunSummary& s) {
  const std::string dir = s.study_dir;
  if (const int signal = engine::stop_signal(); signal != 0) {
    std::cerr << "xcsf-arm: interrupted by " << (signal == SIGINT ? "SIGINT" : "SIGTERM") << ": "
              << s.interrupted << " trial(s) checkpointed or not started, " << s.done
              << " finished in this run.\nResume with: xcsf-arm resume " << dir << "\n";
    return 128 + signal;
  }
  std::cout << "study " << dir << ": " << s.done << " trial(s) finished now, " << s.skipped
            << " already done, " << s.failed.size() << " failed";
  if (!s.left_running.empty()) {
    std::cout << ", " << s.left_running.size() << " left to the other processes running them";
  }
  std::cout << "\n";
  if (s.results_written) {
    std::cout << "results: " << (fs::path(dir) / "results.h5").string() << "\n";
  } else if (!s.missing.empty()) {
    std::cout << "results.h5 not written: " << s.missing.size()
              << " trial(s) of the study are not done (xcsf-arm status " << dir
              << "; xcsf-arm merge " << dir << " writes a partial results.h5)\n";
  }
  if (!s.failed.empty()) {
    std::cerr << "xcsf-arm: " << s.failed.size() << " trial(s) failed:\n";
    for (const auto& [name, message] : s.failed)
      std::cerr << "  " << name << ": " << message << "\n";
    std::cerr << "Rerun them with: xcsf-arm resume " << dir << " (or run with --trials)\n";
    return kExitFailure;
  }
  return kExitOk;
}

engine::RunOptions run_options(const RunFlags& f, const Hooks& hooks, int trial_count) {
  engine::RunOptions o;
  o.after_learning = hooks.after_learning;
  o.out_dir = f.dir;
  o.jobs = f.jobs;
  if (f.trials) o.trials = engine::parse_trial_list(*f.trials, "--trials", trial_count);
  o.experiments = f.experiments;
  o.restart = f.restart;
  o.skip_running = f.skip_running;
  o.quiet = f.quiet;
  o.checkpoint_every = f.checkpoint_every;
  o.progress = &std::cerr;
  o.live = !f.quiet && ::isatty(STDERR_FILENO) == 1;
  return o;
}

int run_run(const RunFlags& f, const Hooks& hooks) {
  if (f.manifests.size() > 1 && !f.dir.empty()) {
    throw InputError("--out", "names one study directory, but " +
                                  std::to_string(f.manifests.size()) +
                                  " manifests are given: each study goes to results/<study>");
  }
  // Everything is read and checked (the outputs, --trials against each study) before anything
  // runs.
  std::vector<engine::Manifest> manifests;
  for (const std::string& path : f.manifests) manifests.push_back(engine::load_manifest(path));
  std::vector<const engine::Manifest*> studies;
  std::vector<engine::RunOptions> options;
  for (const engine::Manifest& manifest : manifests) {
    engine::check_study_output("--out", f.dir.empty() ? "results/" + manifest.study : f.dir);
    options.push_back(run_options(f, hooks, manifest.trials));
    // One live progress line cannot show several studies: log lines instead.
    if (manifests.size() > 1) options.back().live = false;
    studies.push_back(&manifest);
  }
  engine::install_stop_handlers();
  int status = kExitOk;
  for (const engine::RunSummary& summary : engine::run_studies(studies, options)) {
    const int code = report(summary);
    if (code > status) status = code;
  }
  return status;
}

int run_resume(const RunFlags& f, const Hooks& hooks) {
  engine::check_study_output("dir", f.dir);
  const engine::Manifest manifest = engine::load_study(f.dir);
  const engine::RunOptions options = run_options(f, hooks, manifest.trials);
  engine::install_stop_handlers();
  return report(engine::run_study(manifest, options));
}

int run_status(const std::string& dir, bool json) {
  const engine::Manifest manifest = engine::load_study(dir);
  const std::vector<engine::TrialView> views = engine::study_status(dir, manifest);
  std::map<engine::TrialState, int> counts;
  for (const auto& v : views) ++counts[v.status.state];
  const std::string results_path = (fs::path(dir) / "results.h5").string();
  const bool results = fs::exists(results_path);
  // results.h5 appears only by rename, whole, so reading its root attribute is safe during a run.
  std::optional<bool> complete;
  std::string results_text = "not written";
  if (results) {
    try {
      complete = engine::results_complete(results_path);
      results_text = *complete ? "written" : "partial (merged before every trial was done)";
    } catch (const std::exception& e) {
      results_text = std::string("unreadable: ") + e.what();
    }
  }
  if (json) {
    nlohmann::json trials = nlohmann::json::array();
    for (const auto& v : views) {
      nlohmann::json t = engine::to_json(v.status);
      t.erase("updated");
      t["experiment"] = v.experiment;
      t["trial"] = v.trial;
      trials.push_back(t);
    }
    nlohmann::json totals = nlohmann::json::object();
    for (auto s : {engine::TrialState::kPending, engine::TrialState::kRunning,
                   engine::TrialState::kDone, engine::TrialState::kFailed,
                   engine::TrialState::kInterrupted, engine::TrialState::kDamaged}) {
      totals[engine::trial_state_name(s)] = counts[s];
    }
    std::cout << nlohmann::json{{"study", manifest.study},
                                {"dir", dir},
                                {"trials", trials},
                                {"totals", totals},
                                {"results", results},
                                {"results_complete",
                                 complete ? nlohmann::json(*complete) : nlohmann::json()}}
                     .dump(2)
              << "\n";
    return kExitOk;
  }
  std::cout << "study " << manifest.study << " in " << dir << ": " << manifest.experiments.size()
            << " experiment(s) x " << manifest.trials << " trial(s)\n";
  std::size_t width = 10;
  for (const auto& e : manifest.experiments) width = std::max(width, e.name.size());
  std::cout << "  " << std::left << std::setw(static_cast<int>(width)) << "experiment"
            << "  trial  " << std::setw(11) << "state"
            << " " << std::setw(26) << "progress"
            << " reach   attempts\n";
  for (const auto& v : views) {
    const auto& s = v.status;
    std::ostringstream progress;
    progress << s.iteration << "/" << s.iterations << " ("
             << (s.iterations > 0 ? 100 * s.iteration / s.iterations : 0) << " %)";
    std::ostringstream reach;
    if (s.reach)
      reach << std::fixed << std::setprecision(3) << *s.reach;
    else
      reach << "-";
    std::cout << "  " << std::left << std::setw(static_cast<int>(width)) << v.experiment << "  "
              << trial_number(v.trial) << "    " << std::setw(11)
              << engine::trial_state_name(s.state) << " " << std::setw(26) << progress.str() << " "
              << std::setw(7) << reach.str() << " " << s.attempts;
    if (!s.message.empty()) std::cout << "  " << s.message;
    std::cout << "\n";
  }
  std::cout << "totals: " << counts[engine::TrialState::kDone] << " done, "
            << counts[engine::TrialState::kRunning] << " running, "
            << counts[engine::TrialState::kPending] << " pending, "
            << counts[engine::TrialState::kInterrupted] << " interrupted, "
            << counts[engine::TrialState::kFailed] << " failed";
  if (counts[engine::TrialState::kDamaged] > 0) {
    std::cout << ", " << counts[engine::TrialState::kDamaged]
              << " damaged (the next run sets them aside and reruns them)";
  }
  std::cout << "; results.h5 " << results_text << "\n";
  return kExitOk;
}

int run_merge(const std::string& dir, const std::string& out) {
  const engine::Manifest manifest = engine::load_study(dir);
  const std::string own = (fs::path(dir) / "results.h5").string();
  const std::string path = out.empty() ? own : out;
  engine::OutputCheck outputs;
  outputs.output(out.empty() ? "the study's results.h5" : "--out", path);
  outputs.allow(own);
  outputs.verify();
  engine::MergeReport report;
  engine::install_stop_handlers();  // a stop ends a long merge, leaving no results.h5.tmp
  {
    engine::FileLock lock = engine::FileLock::acquire((fs::path(dir) / "study.lock").string());
    report = engine::write_results(dir, manifest, path);
  }
  std::cout << "wrote " << path << ": " << report.present << " of " << report.expected
            << " trial(s)";
  if (!report.missing.empty()) {
    std::cout << "; missing:";
    for (const auto& [experiment, trial] : report.missing) {
      std::cout << " " << experiment << "/trial-" << trial_number(trial);
    }
  }
  std::cout << "\n";
  return kExitOk;
}

int run_export(const std::string& dir, const std::string& csv_dir) {
  const std::string path = (fs::path(dir) / "results.h5").string();
  if (!fs::exists(path)) {
    throw InputError(path, "does not exist: the study is not complete; 'xcsf-arm merge " + dir +
                               "' writes results.h5 from the trials done so far");
  }
  engine::OutputCheck outputs;
  outputs.input("the study's results.h5", path);
  outputs.output("--csv", csv_dir, engine::OutputCheck::Kind::kDirectory);
  outputs.verify();
  engine::install_stop_handlers();
  engine::export_csv(path, csv_dir);
  std::cout << "wrote the CSV tables of " << path << " to " << csv_dir << "\n";
  return kExitOk;
}

void add_run_flags(CLI::App* cmd, RunFlags& f) {
  add_integer_option(cmd, "--jobs,-j", f.jobs, "Trials run in parallel (default 0: all cores)")
      ->check(integer_range(0, engine::kMaxJobs, "0: all cores"));
  cmd->add_option("--trials", f.trials,
                  "Only these trial indices of every experiment, e.g. 0,3,5-9 (default: all)");
  cmd->add_option("--experiments", f.experiments,
                  "Only these experiments, by name, e.g. cartesian,egocentric (default: all)")
      ->delimiter(',');
  add_integer_option(cmd, "--checkpoint-every", f.checkpoint_every,
                     "Offline tests between checkpoints of a trial (default 1)")
      ->check(integer_range(1, std::numeric_limits<int>::max()));
  cmd->add_flag("--skip-running", f.skip_running,
                "Leave selected trials that another live process is running to it, instead of "
                "stopping with an error (the Slurm array scripts use it)");
  cmd->add_flag("--quiet,-q", f.quiet, "No progress on stderr (run.log still gets every line)");
}

}  // namespace

void add_study_commands(CLI::App& app, std::function<int()>& action, const Hooks& hooks) {
  auto f = std::make_shared<RunFlags>();
  CLI::App* run = app.add_subcommand(
      "run",
      "Run (or resume) every trial of one or more study manifests in parallel; results in DIR");
  run->add_option("manifest", f->manifests,
                  "The study manifest (JSON); several run as one run, each study in its own "
                  "directory, the longest trials first")
      ->required();
  run->add_option("--out,-o", f->dir, "The study directory (default: results/<study>)");
  run->add_flag("--restart", f->restart,
                "Discard what the study directory holds and start over (also when the manifest "
                "changed)");
  add_run_flags(run, *f);
  run->callback([f, &action, &hooks] { action = [f, &hooks] { return run_run(*f, hooks); }; });

  CLI::App* resume =
      app.add_subcommand("resume", "Resume a study from the manifest stored in its directory");
  resume->add_option("dir", f->dir, "The study directory")->required();
  add_run_flags(resume, *f);
  resume->callback(
      [f, &action, &hooks] { action = [f, &hooks] { return run_resume(*f, hooks); }; });

  auto json = std::make_shared<bool>(false);
  CLI::App* status = app.add_subcommand(
      "status", "Show every trial of a study: pending, running, done, failed or interrupted");
  status->add_option("dir", f->dir, "The study directory")->required();
  status->add_flag("--json", *json, "Print JSON instead of a table");
  status->callback(
      [f, json, &action] { action = [f, json] { return run_status(f->dir, *json); }; });

  auto out = std::make_shared<std::string>();
  CLI::App* merge = app.add_subcommand(
      "merge", "Rebuild results.h5 from the finished trial files (also of a partial study)");
  merge->add_option("dir", f->dir, "The study directory")->required();
  merge->add_option("--out,-o", *out, "Where to write (default: DIR/results.h5)");
  merge->callback([f, out, &action] { action = [f, out] { return run_merge(f->dir, *out); }; });

  auto csv = std::make_shared<std::string>();
  CLI::App* exp = app.add_subcommand(
      "export", "Write results.h5's quartile tables and learning curves as CSV files");
  exp->add_option("dir", f->dir, "The study directory")->required();
  exp->add_option("--csv", *csv, "The directory for the CSV files")->required();
  exp->callback([f, csv, &action] { action = [f, csv] { return run_export(f->dir, *csv); }; });
}

}  // namespace xcsfarm::cli
