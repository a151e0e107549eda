// xcsf-arm slurm end to end without a cluster: the generated array and merge scripts are run by
// bash as Slurm would run them (SLURM_ARRAY_TASK_ID set), and --submit talks to a stand-in sbatch
// on PATH that records its arguments. tests/slurm/slurm_test.sh does the same against a real Slurm.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/cli/cli_runner.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::testing {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test.
std::string scratch(const std::string& name) {
  return scratch_dir("slurm_cli", name);
}

constexpr const char* kSlurmManifest = R"({
  "study": "arrayed", "seed": 9, "trials": 3,
  "base": {"iterations": 2000, "record_interval": 500,
           "test": {"interval": 1000, "tasks": 10}, "xcsf": {"max_population": 80}},
  "experiments": [{"name": "cart"}, {"name": "ego", "config": {"task_space": "egocentric"}}]})";

// `s` single-quoted for /bin/sh.
std::string q(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

CliResult shell(const std::string& command, const std::string& dir) {
  const std::string err = dir + "/shell_stderr.txt";
  return run_shell(command + " 2>" + q(err), err);
}

TEST(SlurmCommand, ItsScriptsRunAsArrayTasksGiveTheResultsOfOneRun) {
  const std::string dir = scratch("scripts");
  // The scripts quote the manifest's path (the study directory's may not hold such characters).
  fs::create_directories(dir + "/my 'configs'");
  const std::string m = dir + "/my 'configs'/m $HOME.json";
  std::ofstream(m) << kSlurmManifest;
  ASSERT_EQ(run_cli("run " + q(m) + " --out " + q(dir + "/local") + " --jobs 2 --quiet").exit_code,
            0);
  // Some trials done beforehand: the array covers only the rest.
  CliResult r = run_cli("run " + q(m) + " --out " + q(dir + "/study") +
                        " --experiments ego --trials 1 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_cli("slurm " + q(m) + " --out " + q(dir + "/study") + " --trials-per-task 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("6 trial(s), 1 done, 0 running, 5 to run"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(3 array task(s))"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sbatch --dependency=afterany:"), std::string::npos) << r.out;
  const std::string slurm = dir + "/study/slurm";
  const std::string array = read_file(slurm + "/array-1.sbatch");
  EXPECT_NE(array.find("  'cart 0-1'\n  'cart 2'\n  'ego 0,2'\n"), std::string::npos) << array;
  for (int task = 0; task < 3; ++task) {
    const CliResult t = shell("cd " + q(dir) + " && SLURM_ARRAY_TASK_ID=" + std::to_string(task) +
                                  " SLURM_CPUS_PER_TASK=1 bash " + q(slurm + "/array-1.sbatch"),
                              dir);
    ASSERT_EQ(t.exit_code, 0) << "array task " << task << ": " << t.err;
  }
  const CliResult merged = shell("bash " + q(slurm + "/merge-1.sbatch"), dir);
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_NE(merged.out.find("6 of 6 trial(s)"), std::string::npos) << merged.out;
  EXPECT_NE(merged.out.find("totals: 6 done"), std::string::npos) << merged.out;
  const CliResult diff = shell("h5diff --exclude-path /timing " + q(dir + "/local/results.h5") +
                                   " " + q(dir + "/study/results.h5"),
                               dir);
  EXPECT_EQ(diff.exit_code, 0) << diff.out << diff.err;

  r = run_cli("slurm " + q(m) + " --out " + q(dir + "/study"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("nothing to submit: every trial is done; results.h5 is complete"),
            std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(slurm + "/array-2.sbatch"));

  // A lost trial file: the next submission is that one trial.
  fs::remove(dir + "/study/trials/cart/trial-002.h5");
  r = run_cli("slurm " + q(m) + " --out " + q(dir + "/study"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("5 done, 0 running, 1 to run"), std::string::npos) << r.out;
  EXPECT_NE(read_file(slurm + "/array-2.sbatch").find("tasks=(\n  'cart 2'\n)"), std::string::npos);
}

// A stand-in for sbatch: appends its arguments to a log, then runs `body` (sh; "$last" is the
// script), which prints the job id as --parsable does.
std::string fake_sbatch(const std::string& dir, const std::string& body) {
  const std::string bin = dir + "/bin";
  fs::create_directories(bin);
  std::ofstream(bin + "/sbatch") << "#!/bin/sh\necho \"$@\" >>" << q(dir + "/sbatch.log")
                                 << "\nfor last; do :; done\n"
                                 << body;
  ::chmod((bin + "/sbatch").c_str(), 0755);
  return "PATH=" + q(bin) + ":\"$PATH\"";
}

// A sbatch that runs the job at once: every array task in turn (as Slurm would, with
// SLURM_ARRAY_TASK_ID), or the merge script.
constexpr const char* kRunningSbatch =
    "case \"$*\" in\n"
    "  *afterany*) bash \"$last\" >/dev/null 2>&1; echo '42;cluster';;\n"
    "  *) n=$(sed -n 's/^#SBATCH --array=0-\\([0-9]*\\).*/\\1/p' \"$last\"); i=0\n"
    "     while [ $i -le $n ]; do\n"
    "       SLURM_ARRAY_TASK_ID=$i SLURM_CPUS_PER_TASK=1 bash \"$last\" >/dev/null 2>&1\n"
    "       i=$((i+1))\n"
    "     done; echo 41;;\n"
    "esac\n";

TEST(SlurmCommand, SubmitChainsTheMergeJobAfterTheArray) {
  const std::string dir = scratch("submit");
  const std::string m = dir + "/m.json";
  std::ofstream(m) << kSlurmManifest;
  const std::string env = fake_sbatch(dir, kRunningSbatch);
  CliResult r = run_cli("slurm " + q(m) + " --out " + q(dir + "/study") + " --submit --wait", env);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("submitted array job 41 (6 task(s))"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("submitted merge job 42 (after 41); both are over"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("every trial is done; results.h5 is complete"), std::string::npos) << r.out;
  const std::string log = read_file(dir + "/sbatch.log");
  const std::string study = fs::absolute(dir + "/study").lexically_normal().string();
  EXPECT_EQ(log, "--parsable " + study +
                     "/slurm/array-1.sbatch\n--parsable --dependency=afterany:41 "
                     "--wait " +
                     study + "/slurm/merge-1.sbatch\n");
}

TEST(SlurmCommand, WaitExitsOneNamingTheTrialsThatAreNotDone) {
  const std::string dir = scratch("notdone");
  const std::string m = dir + "/m.json";
  std::ofstream(m) << kSlurmManifest;
  // The array runs, but trial cart/1 throws part-way (the failure seam of xcsf-arm-testing, whose
  // scripts run it again); the merge runs.
  const std::string env = fake_sbatch(dir, kRunningSbatch) + " XCSFARM_FAIL_AT=cart/1@1000";
  const CliResult r =
      run_cli_testing("slurm " + q(m) + " --out " + q(dir + "/study") + " --submit --wait", env);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.err.find("1 trial(s) are not done (run this command again to resubmit them)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("  cart/trial-001 failed: "), std::string::npos) << r.err;
  const CliResult status = run_cli("status " + q(dir + "/study"));
  EXPECT_NE(status.out.find("results.h5 partial"), std::string::npos) << status.out;
  // Resubmitted without the failure: only that trial, and then everything is complete.
  const CliResult again =
      run_cli("slurm " + q(m) + " --out " + q(dir + "/study") + " --submit --wait",
              fake_sbatch(dir, kRunningSbatch));
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("6 trial(s), 5 done, 0 running, 1 to run"), std::string::npos)
      << again.out;
  EXPECT_NE(again.out.find("every trial is done; results.h5 is complete"), std::string::npos)
      << again.out;
}

TEST(SlurmCommand, AFailedSubmissionNamesTheScript) {
  const std::string dir = scratch("refused");
  const std::string m = dir + "/m.json";
  std::ofstream(m) << kSlurmManifest;
  const std::string env = fake_sbatch(dir, "echo 'sbatch: error: invalid partition' >&2\nexit 1\n");
  const CliResult r = run_cli("slurm " + q(m) + " --out " + q(dir + "/study") + " --submit", env);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("sbatch: error: invalid partition"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sbatch did not submit"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("array-1.sbatch (exit code 1"), std::string::npos) << r.err;
}

TEST(SlurmCommand, NoSbatchOnPathIsNamed) {
  const std::string dir = scratch("nosbatch");
  const std::string m = dir + "/m.json";
  std::ofstream(m) << kSlurmManifest;
  const CliResult r =
      run_cli("slurm " + q(m) + " --out " + q(dir + "/study") + " --submit", "PATH=/nonexistent");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot run sbatch"), std::string::npos) << r.err;
}

TEST(SlurmCommand, BadFlagsExitTwoNamingTheFlagAndCreateNothing) {
  const std::string dir = scratch("flags");
  const std::string m = dir + "/m.json";
  std::ofstream(m) << kSlurmManifest;
  const std::string out = " --out " + q(dir + "/study");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--trials-per-task 0", "--trials-per-task: must be at least 1"},
      {"--throttle -2", "--throttle"},
      {"--cpus-per-task 0", "--cpus-per-task: must be in [1, 1024] (each task's --jobs; got 0)"},
      {"--cpus-per-task 1025", "--cpus-per-task: must be in [1, 1024]"},
      {"--time tomorrow", "--time: \"tomorrow\" is not a Slurm time limit"},
      {"--mem '2 GB'", "--mem: \"2 GB\" is not a Slurm memory size"},
      {"--partition 'a;b'", "--partition"},
      {"--wait", "--wait: needs --submit"},
      {"--trials-per-task x", "--trials-per-task"},
  };
  for (const auto& [flags, expected] : cases) {
    const CliResult r = run_cli("slurm " + q(m) + out + " " + flags);
    EXPECT_EQ(r.exit_code, 2) << flags << ": " << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << flags << ": " << r.err;
    EXPECT_EQ(r.out, "") << flags;
    EXPECT_FALSE(fs::exists(dir + "/study")) << flags;
  }
  for (const auto& [name, what] : std::vector<std::pair<std::string, std::string>>{
           {"my study", "contains a space"}, {"h#sh", "contains '#'"}, {"50%", "contains '%'"}}) {
    const CliResult bad = run_cli("slurm " + q(m) + " --out " + q(dir + "/" + name));
    EXPECT_EQ(bad.exit_code, 2) << name;
    EXPECT_NE(bad.err.find("--out: the study directory"), std::string::npos) << bad.err;
    EXPECT_NE(bad.err.find(what), std::string::npos) << bad.err;
    EXPECT_FALSE(fs::exists(dir + "/" + name)) << name;
  }
}

TEST(RunCommand, ExperimentsSelectsByNameAndNamesAnUnknownOne) {
  const std::string dir = scratch("experiments");
  const std::string m = dir + "/m.json";
  std::ofstream(m) << kSlurmManifest;
  CliResult r =
      run_cli("run " + q(m) + " --out " + q(dir + "/study") + " --experiments ego,nope --quiet");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--experiments: study arrayed has no experiment \"nope\" (its "
                       "experiments: cart, ego)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(fs::exists(dir + "/study"));
  r = run_cli("run " + q(m) + " --out " + q(dir + "/study") + " --experiments ego --quiet");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 trial(s) finished now"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir + "/study/trials/ego/trial-002.h5"));
  EXPECT_FALSE(fs::exists(dir + "/study/trials/cart"));
}

}  // namespace
}  // namespace xcsfarm::testing
