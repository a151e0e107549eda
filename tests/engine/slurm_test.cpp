#include "engine/slurm.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/study.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test.
std::string scratch(const std::string& name) {
  return testing::scratch_dir("slurm_test", name, false);
}

// 2 experiments (task_space-cartesian, task_space-egocentric) x `trials` trials of a blink each.
Manifest tiny(int trials) {
  return parse_manifest(nlohmann::json{{"study", "tiny"},
                                       {"seed", 4},
                                       {"trials", trials},
                                       {"base",
                                        {{"iterations", 1000},
                                         {"record_interval", 500},
                                         {"test", {{"interval", 1000}, {"tasks", 5}}},
                                         {"xcsf", {{"max_population", 50}}}}},
                                       {"sweep", {{"/task_space", {"cartesian", "egocentric"}}}}});
}

SlurmOptions options(const std::string& dir, int per_task = 1) {
  SlurmOptions o;
  o.out_dir = dir;
  o.manifest_path = "/somewhere/manifest.json";
  o.executable = "/opt/xcsf arm/bin/xcsf-arm";  // a space: the scripts must quote it
  o.trials_per_task = per_task;
  return o;
}

void run_trials(const Manifest& m, const std::string& dir, std::vector<int> trials,
                std::vector<std::string> experiments) {
  RunOptions o;
  o.out_dir = dir;
  o.jobs = 1;
  o.quiet = true;
  o.trials = std::move(trials);
  o.experiments = std::move(experiments);
  run_study(m, o);
}

std::vector<std::string> task_lines(const SlurmPlan& plan) {
  std::vector<std::string> out;
  for (const SlurmTask& t : plan.tasks)
    out.push_back(t.experiment + " " + format_trial_list(t.trials));
  return out;
}

TEST(SlurmTrialList, FormatsRangesAndIsTheInverseOfParsing) {
  EXPECT_EQ(format_trial_list({0}), "0");
  EXPECT_EQ(format_trial_list({0, 1, 2, 3, 5, 7, 8}), "0-3,5,7-8");
  EXPECT_EQ(format_trial_list({4, 6, 8}), "4,6,8");
  EXPECT_EQ(format_trial_list({}), "");
  const std::vector<int> many = {0, 1, 2, 9, 10, 11, 12, 40, 99, 100};
  EXPECT_EQ(parse_trial_list(format_trial_list(many), "t", 101), many);
}

TEST(SlurmShellQuote, SurvivesTheShell) {
  EXPECT_EQ(shell_quote("plain"), "'plain'");
  EXPECT_EQ(shell_quote("it's $HOME"), "'it'\\''s $HOME'");
  for (const std::string text : {"it's $HOME", "a `b` \"c\" \\d; e && f", "'", "''x'"}) {
    FILE* pipe = popen(("printf %s " + shell_quote(text)).c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string out;
    char buffer[256];
    for (std::size_t n; (n = fread(buffer, 1, sizeof buffer, pipe)) > 0;) out.append(buffer, n);
    EXPECT_EQ(pclose(pipe), 0);
    EXPECT_EQ(out, text);
  }
}

TEST(SlurmPlan, SlicesTheTrialsNotDonePerExperiment) {
  const std::string dir = scratch("slices");
  const Manifest m = tiny(5);
  run_trials(m, dir, {0, 1}, {"task_space-cartesian"});
  run_trials(m, dir, {3}, {"task_space-egocentric"});
  const SlurmPlan plan = plan_slurm(m, options(dir, 2));
  EXPECT_EQ(plan.total, 10);
  EXPECT_EQ(plan.done, 3);
  EXPECT_TRUE(plan.running.empty());
  EXPECT_EQ(task_lines(plan),
            (std::vector<std::string>{"task_space-cartesian 2-3", "task_space-cartesian 4",
                                      "task_space-egocentric 0-1", "task_space-egocentric 2,4"}));
  EXPECT_EQ(plan.study_dir, fs::absolute(dir).lexically_normal().string());
  EXPECT_FALSE(fs::exists(dir + "/slurm")) << "planning writes no scripts";
  EXPECT_TRUE(fs::exists(dir + "/study.json")) << "the study is claimed, as a run claims it";
}

TEST(SlurmPlan, LeavesRunningTrialsAloneAndRerunsDamagedOnes) {
  const std::string dir = scratch("running");
  const Manifest m = tiny(2);
  run_trials(m, dir, {0, 1}, {"task_space-cartesian"});
  // trial 1's result damaged (one byte flipped), egocentric trial 0 locked by a live run.
  const std::string damaged = trial_path(dir, "task_space-cartesian", 1, ".h5");
  {
    std::fstream f(damaged, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(damaged) / 2));
    char c = 0;
    f.read(&c, 1);
    f.seekp(static_cast<std::streamoff>(fs::file_size(damaged) / 2));
    c = static_cast<char>(c ^ 0x10);
    f.write(&c, 1);
  }
  const std::string lock_path = trial_path(dir, "task_space-egocentric", 0, ".lock");
  fs::create_directories(fs::path(lock_path).parent_path());
  // An OFD lock is per open file description: a second open by the same process conflicts with it,
  // just as another process's would.
  std::optional<FileLock> held = FileLock::try_acquire(lock_path);
  ASSERT_TRUE(held);
  const SlurmPlan plan = plan_slurm(m, options(dir, 5));
  EXPECT_EQ(plan.done, 1);
  EXPECT_EQ(plan.running, std::vector<std::string>{"task_space-egocentric/trial-000"});
  EXPECT_EQ(task_lines(plan),
            (std::vector<std::string>{"task_space-cartesian 1", "task_space-egocentric 1"}));
}

TEST(SlurmPlan, LeavesTrialsThatALiveRunClaimsAlone) {
  const std::string dir = scratch("claimed");
  const Manifest m = tiny(2);
  // A live array task claims both trials of the egocentric experiment and runs the first: the
  // second, not started yet, is its as well.
  const RunClaim task =
      RunClaim::make(dir, {{"task_space-egocentric", 0}, {"task_space-egocentric", 1}});
  const SlurmPlan plan = plan_slurm(m, options(dir, 5));
  EXPECT_EQ(plan.running, (std::vector<std::string>{"task_space-egocentric/trial-000",
                                                    "task_space-egocentric/trial-001"}));
  EXPECT_EQ(task_lines(plan), std::vector<std::string>{"task_space-cartesian 0-1"});
}

TEST(SlurmArrayTask, SkipRunningLeavesALockedTrialToItsProcess) {
  const std::string dir = scratch("skip");
  const Manifest m = tiny(2);
  plan_slurm(m, options(dir));  // claims the study
  std::optional<FileLock> held =
      FileLock::try_acquire(trial_path(dir, "task_space-cartesian", 1, ".lock"));
  ASSERT_TRUE(held);
  RunOptions o;
  o.out_dir = dir;
  o.jobs = 1;
  o.quiet = true;
  o.experiments = {"task_space-cartesian"};
  EXPECT_THROW(run_study(m, o), std::runtime_error) << "without skip_running a locked trial stops";
  EXPECT_FALSE(fs::exists(trial_path(dir, "task_space-cartesian", 0, ".h5")));
  o.skip_running = true;
  const RunSummary s = run_study(m, o);
  EXPECT_EQ(s.done, 1);
  EXPECT_EQ(s.selected, 1);
  ASSERT_EQ(s.left_running.size(), 1u);
  EXPECT_EQ(s.left_running[0].rfind("task_space-cartesian/trial-001 (", 0), 0u)
      << s.left_running[0];
  EXPECT_TRUE(fs::exists(trial_path(dir, "task_space-cartesian", 0, ".h5")));
  EXPECT_FALSE(fs::exists(trial_path(dir, "task_space-cartesian", 1, ".h5")));
}

TEST(SlurmPlan, RefusesAStudyDirectoryOfAnotherManifest) {
  const std::string dir = scratch("other");
  plan_slurm(tiny(2), options(dir));
  try {
    plan_slurm(tiny(3), options(dir));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another manifest"), std::string::npos) << e.what();
  }
}

TEST(SlurmPlan, BadOptionsNameTheFlagAndCreateNothing) {
  const std::string dir = scratch("bad");
  const auto rejects = [&](SlurmOptions o, const std::string& flag) {
    try {
      plan_slurm(tiny(2), o);
      ADD_FAILURE() << flag << ": accepted";
    } catch (const InputError& e) {
      ASSERT_FALSE(e.problems().empty());
      EXPECT_EQ(e.problems()[0].where, flag) << e.what();
    }
    EXPECT_FALSE(fs::exists(o.out_dir)) << flag;
  };
  SlurmOptions o = options(dir);
  o.trials_per_task = 0;
  rejects(o, "--trials-per-task");
  o = options(dir);
  o.throttle = -1;
  rejects(o, "--throttle");
  o = options(dir);
  o.cpus_per_task = 0;
  rejects(o, "--cpus-per-task");
  for (const char* time : {"soon", "1:", "-5", "1:2:3:4", "10 ", "1-", "a-1", "1::2", "1-2-3"}) {
    o = options(dir);
    o.time = time;
    rejects(o, "--time");
  }
  for (const char* mem : {"1 G", "lots", "1.5G", "-1", "G", "1GB"}) {
    o = options(dir);
    o.mem = mem;
    rejects(o, "--mem");
  }
  for (const char* partition : {"a b", "a;b", "a\nb", ",", "a,", ",a", "a,,b"}) {
    o = options(dir);
    o.partition = partition;
    rejects(o, "--partition");
  }
  for (const char* bad_dir : {"/with space", "/per%cent", "/quo\"te"}) {
    o = options(dir + bad_dir);
    rejects(o, "--out");
  }
  // Accepted forms.
  o = options(dir);
  o.time = "2-00:30:00";
  o.mem = "512M";
  o.partition = "short,long";
  EXPECT_NO_THROW(plan_slurm(tiny(2), o));
  for (const char* time : {"90", "5:30", "1-12", "1-12:30", "UNLIMITED"}) {
    o.time = time;
    EXPECT_NO_THROW(plan_slurm(tiny(2), o)) << time;
  }
}

TEST(SlurmScripts, NumberEachSubmissionAndCarryTheResources) {
  const std::string dir = scratch("scripts");
  const Manifest m = tiny(3);
  SlurmOptions o = options(dir, 2);
  o.throttle = 3;
  o.partition = "short";
  o.time = "01:00:00";
  o.cpus_per_task = 2;
  o.mem = "1G";
  SlurmPlan plan = plan_slurm(m, o);
  write_slurm_scripts(plan, m, o);
  EXPECT_EQ(plan.generation, 1);
  const std::string array = read_file(plan.array_script), merge = read_file(plan.merge_script);
  EXPECT_EQ(plan.array_script, plan.study_dir + "/slurm/array-1.sbatch");
  for (const std::string& line : std::vector<std::string>{
           "#SBATCH --array=0-3%3\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --partition=short\n",
           "#SBATCH --time=01:00:00\n", "#SBATCH --mem=1G\n",
           "#SBATCH --output=" + plan.study_dir + "/slurm/logs/array-1_%A_%a.out\n",
           "  'task_space-cartesian 0-1'\n", "  'task_space-egocentric 2'\n",
           "exec '/opt/xcsf arm/bin/xcsf-arm' run '/somewhere/manifest.json' --out '" +
               plan.study_dir +
               "' --experiments \"$experiment\" --trials \"$trials\" --jobs "
               "\"$SLURM_CPUS_PER_TASK\" --skip-running\n"}) {
    EXPECT_NE(array.find(line), std::string::npos) << line << "\nnot in:\n" << array;
  }
  for (const std::string& line : std::vector<std::string>{
           "#SBATCH --partition=short\n",
           "'/opt/xcsf arm/bin/xcsf-arm' merge '" + plan.study_dir + "'\n",
           "#SBATCH --output=" + plan.study_dir + "/slurm/logs/merge-1_%j.out\n"}) {
    EXPECT_NE(merge.find(line), std::string::npos) << line << "\nnot in:\n" << merge;
  }
  EXPECT_EQ(merge.find("--mem"), std::string::npos) << "the merge job needs no memory request";
  EXPECT_TRUE(fs::is_directory(plan.study_dir + "/slurm/logs"));
  EXPECT_NE(fs::status(plan.array_script).permissions() & fs::perms::owner_exec, fs::perms::none);

  SlurmPlan again = plan_slurm(m, o);
  write_slurm_scripts(again, m, o);
  EXPECT_EQ(again.generation, 2);
  EXPECT_EQ(again.merge_script, plan.study_dir + "/slurm/merge-2.sbatch");
  EXPECT_TRUE(fs::exists(plan.array_script)) << "earlier submissions' scripts stay";
}

TEST(SlurmScripts, NoThrottleWithoutTheFlag) {
  const std::string dir = scratch("nothrottle");
  const Manifest m = tiny(1);
  SlurmOptions o = options(dir);
  SlurmPlan plan = plan_slurm(m, o);
  write_slurm_scripts(plan, m, o);
  const std::string array = read_file(plan.array_script);
  EXPECT_NE(array.find("#SBATCH --array=0-1\n"), std::string::npos) << array;
  EXPECT_EQ(array.find("--partition"), std::string::npos);
  EXPECT_EQ(array.find("--time"), std::string::npos);
}

}  // namespace
}  // namespace xcsfarm::engine
