// The rule for every command's outputs (engine/outputs.hpp, docs/RELIABILITY.md "Outputs"), end
// to end: every command and every output flag is aimed at each of the command's inputs, at its
// other outputs and at every file and folder of a finished study (directly, through a symbolic
// link and through `..`); each is refused with exit 2 naming the flag, before any work (stdout
// empty), with every file of the study and every input byte-identical and nothing added. The
// outputs the rule allows (a new name in a study directory, merge's own results.h5) are written,
// whole; unwritable outputs (a parent that is a file, a directory, a device, a full filesystem)
// are refused before the work as well.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "tests/cli/cli_runner.hpp"
#include "tests/support/scratch_dir.hpp"
#include "tests/support/tmpfs.hpp"

namespace xcsfarm::testing {
namespace {

namespace fs = std::filesystem;

// One experiment of 2 tiny trials: well under a second in Release.
constexpr const char* kManifest = R"({
  "study": "outputs", "seed": 3, "trials": 2,
  "base": {"iterations": 1000, "record_interval": 500,
           "test": {"interval": 500, "tasks": 5}, "xcsf": {"max_population": 50}},
  "experiments": [{"name": "cartesian", "config": {"task_space": "cartesian"}}]})";

constexpr const char* kArm = R"({
  "name": "two", "velocity_limit": 0.01,
  "joints": [{"name": "q1", "axis": "y", "min": -1.0, "max": 2.9, "length": 0.4},
             {"name": "q4", "axis": "y", "min": 0.0, "max": 2.8, "length": 0.35}]})";

// A path quoted for the shell.
std::string sh(const std::string& path) {
  return "'" + path + "'";
}

// Every entry under `root` (folders as "", files as their bytes), by path.
std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_symlink() || entry.is_directory()) {
      out[entry.path().string()] =
          entry.is_symlink() ? "-> " + fs::read_symlink(entry).string() : "";
    } else {
      out[entry.path().string()] = read_file(entry.path().string());
    }
  }
  return out;
}

class OutputRule : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = scratch_dir("output_rule", "suite");
    study_ = dir_ + "/study";
    manifest_ = dir_ + "/manifest.in.json";
    std::ofstream(manifest_) << kManifest;
    std::ofstream(dir_ + "/arm.json") << kArm;
    std::ofstream(dir_ + "/config.json")
        << R"({"arm": "arm.json", "iterations": 200, "record_interval": 100,
               "test": {"interval": 200, "tasks": 3}})";
    std::ofstream(dir_ + "/test.json") << R"({"test": {"tasks": 3}})";
    const CliResult run = run_cli("run " + sh(manifest_) + " --out " + sh(study_) + " -q");
    ASSERT_EQ(run.exit_code, 0) << run.err;
    // A trial file outside the study, a hard link to it, and a symbolic link to results.h5.
    fs::copy_file(trial(0), dir_ + "/copy.h5");
    fs::create_hard_link(dir_ + "/copy.h5", dir_ + "/copy_link.h5");
    fs::create_symlink(study_ + "/results.h5", dir_ + "/results_link.h5");
  }

  static std::string trial(int i) {
    return study_ + "/trials/cartesian/trial-00" + std::to_string(i) + ".h5";
  }

  // Every file and folder of the study, and ways to name them that lead there.
  static std::vector<std::string> study_targets() {
    return {study_ + "/study.json",
            study_ + "/manifest.json",
            study_ + "/run.log",
            study_ + "/results.h5",
            study_ + "/study.lock",
            study_ + "/trials",
            study_ + "/trials/cartesian",
            trial(0),
            study_ + "/trials/cartesian/trial-000.status.json",
            study_ + "/trials/cartesian/trial-099.h5",  // a trial not run (yet): still the study's
            study_ + "/runs/next.lock",
            study_ + "/slurm/array.sh",
            study_ + "/trials/../results.h5",
            study_ + "/./study.json",
            dir_ + "/results_link.h5"};
  }

  // Runs `args`, which must be refused: exit 2 naming `flag` (and `other`, when given) before any
  // work, every file of the suite's directory as it was.
  static void expect_refused(const std::string& args, const std::string& flag,
                             const std::string& other = "") {
    const std::map<std::string, std::string> before = snapshot(dir_);
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_EQ(r.out, "") << args;
    EXPECT_NE(r.err.find(flag + ":"), std::string::npos) << args << "\n" << r.err;
    if (!other.empty()) {
      EXPECT_NE(r.err.find(other), std::string::npos) << args << "\n" << r.err;
    }
    const std::map<std::string, std::string> after = snapshot(dir_);
    EXPECT_TRUE(before == after) << args << ": the directory changed";
  }

  static std::string dir_, study_, manifest_;
};

std::string OutputRule::dir_, OutputRule::study_, OutputRule::manifest_;

TEST_F(OutputRule, RetestNeverWritesOverItsInputsItsOtherOutputOrAStudy) {
  const std::string source = study_ + "/results.h5";
  const std::string test = dir_ + "/test.json";
  const std::string base = "retest " + sh(source) + " --test " + sh(test);
  for (const std::string flag : {"--out", "--tasks"}) {
    expect_refused(base + " " + flag + " " + sh(source), flag, "source");
    expect_refused(base + " " + flag + " " + sh(test), flag, "--test");
    for (const std::string& target : study_targets()) {
      expect_refused(base + " " + flag + " " + sh(target), flag);
    }
    expect_refused(base + " " + flag + " " + sh(study_), flag);
  }
  const std::string fresh = dir_ + "/fresh.h5";
  expect_refused(base + " --out " + sh(fresh) + " --tasks " + sh(fresh), "--tasks", "--out");
  // A trial file: the file itself, and a hard link to it.
  const std::string copy = dir_ + "/copy.h5";
  expect_refused("retest " + sh(copy) + " --out " + sh(copy), "--out", "source");
  expect_refused("retest " + sh(copy) + " --out " + sh(dir_ + "/copy_link.h5"), "--out", "source");
  expect_refused("retest " + sh(copy) + " --tasks " +
                     sh(dir_ + "/../" + fs::path(dir_).filename().string() + "/copy.h5"),
                 "--tasks", "source");
}

TEST_F(OutputRule, TrialAndReachNeverWriteOverTheirInputsOrAStudy) {
  const std::string config = dir_ + "/config.json";
  const std::string arm = dir_ + "/arm.json";
  const std::string trial_base = "trial --config " + sh(config) + " --records ";
  expect_refused(trial_base + sh(config), "--records", "--config");
  expect_refused(trial_base + sh(arm), "--records", "the arm file");
  const std::string reach_base = "reach --arm " + sh(arm) + " --goal 0.3,0.3,0 --trace ";
  expect_refused(reach_base + sh(arm), "--trace", "--arm");
  for (const std::string& target : study_targets()) {
    expect_refused(trial_base + sh(target), "--records");
    expect_refused(reach_base + sh(target), "--trace");
  }
}

TEST_F(OutputRule, MergeAndExportWriteOnlyTheirOwnStudyFiles) {
  for (const std::string& target : study_targets()) {
    if (target == study_ + "/results.h5" || target == study_ + "/trials/../results.h5" ||
        target == dir_ + "/results_link.h5") {
      continue;  // merge's own file (below)
    }
    expect_refused("merge " + sh(study_) + " --out " + sh(target), "--out");
  }
  expect_refused("merge " + sh(study_) + " --out " + sh(study_), "--out");
  // Another study's results.h5 is not merge's own.
  const std::string other = dir_ + "/other";
  fs::create_directories(other);
  fs::copy_file(study_ + "/study.json", other + "/study.json");
  expect_refused("merge " + sh(study_) + " --out " + sh(other + "/results.h5"), "--out");
  fs::remove_all(other);

  for (const std::string& target : study_targets()) {
    expect_refused("export " + sh(study_) + " --csv " + sh(target), "--csv");
  }

  // What the rule allows: merge's own results.h5, given or by default, and CSVs in a new folder
  // of the study; the trial files stay as they were.
  const std::string trial_bytes = read_file(trial(0));
  EXPECT_EQ(run_cli("merge " + sh(study_)).exit_code, 0);
  EXPECT_EQ(run_cli("merge " + sh(study_) + " --out " + sh(study_ + "/results.h5")).exit_code, 0);
  const CliResult exported = run_cli("export " + sh(study_) + " --csv " + sh(study_ + "/csv"));
  EXPECT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_TRUE(fs::is_regular_file(study_ + "/csv/cartesian_curve.csv"));
  EXPECT_EQ(read_file(trial(0)), trial_bytes);
  fs::remove_all(study_ + "/csv");
}

TEST_F(OutputRule, RunAndSlurmNeverMakeAStudyInsideAnotherStudysFiles) {
  for (const std::string command : {"run", "slurm"}) {
    for (const std::string& target : study_targets()) {
      expect_refused(std::string(command) + " " + sh(manifest_) + " --out " + sh(target), "--out");
    }
    expect_refused(std::string(command) + " " + sh(manifest_) + " --out " + sh(manifest_), "--out");
  }
  expect_refused("resume " + sh(study_ + "/trials/cartesian"), "dir");
}

TEST_F(OutputRule, NewNamesInAStudyDirectoryAreWrittenWholeAndTheStudyStaysUsable) {
  const std::string out = study_ + "/retests/retest.h5";
  const std::string tasks = study_ + "/retest_tasks.csv";
  const CliResult r =
      run_cli("retest " + sh(study_ + "/results.h5") + " --test " + sh(dir_ + "/test.json") +
              " --out " + sh(out) + " --tasks " + sh(tasks));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(out));
  EXPECT_TRUE(fs::is_regular_file(tasks));
  EXPECT_FALSE(fs::exists(out + ".tmp"));
  const CliResult status = run_cli("status " + sh(study_) + " --json");
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_EQ(nlohmann::json::parse(status.out)["totals"]["done"], 2);
  fs::remove_all(study_ + "/retests");
  fs::remove(tasks);
}

TEST_F(OutputRule, AnOutputThroughASymbolicLinkReplacesTheFileItNames) {
  const std::string real = dir_ + "/records_real.json";
  const std::string link = dir_ + "/records_link.json";
  std::ofstream(real) << "old\n";
  fs::create_symlink(real, link);
  const CliResult r =
      run_cli("trial --config " + sh(dir_ + "/config.json") + " --records " + sh(link));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_NO_THROW(nlohmann::json::parse(read_file(real)));
  EXPECT_FALSE(fs::exists(real + ".tmp"));
  fs::remove(link);
  fs::remove(real);
}

TEST_F(OutputRule, UnwritableOutputsAreRefusedBeforeTheWork) {
  const std::string source = study_ + "/results.h5";
  const std::string plain = dir_ + "/plain.txt";
  std::ofstream(plain) << "a file\n";
  fs::create_directories(dir_ + "/a_directory");
  expect_refused("retest " + sh(source) + " --out " + sh(plain + "/x.h5"), "--out",
                 "is a file, not a directory");
  expect_refused("retest " + sh(source) + " --tasks " + sh(dir_ + "/a_directory"), "--tasks",
                 "is a directory");
  expect_refused("retest " + sh(source) + " --out /dev/null", "--out", "not a regular file");
  expect_refused("export " + sh(study_) + " --csv " + sh(plain), "--csv",
                 "is a file, not a directory");
  expect_refused("trial --config " + sh(dir_ + "/config.json") + " --records " +
                     sh(plain + "/sub/records.json"),
                 "--records", "is a file, not a directory");
  fs::remove(plain);
  fs::remove(dir_ + "/a_directory");
}

TEST_F(OutputRule, AFullFilesystemIsFoundBeforeTheRetestRuns) {
  const std::string mount = scratch_dir("output_rule", "full");
  Tmpfs tmpfs(mount);
  std::string error;
  if (!tmpfs.mount("64k", &error)) GTEST_SKIP() << "cannot mount a tmpfs here: " << error;
  {
    std::ofstream fill(mount + "/fill", std::ios::binary);
    const std::string block(4096, 'x');
    for (int i = 0; i < 64 && fill; ++i) fill << block;
  }
  const CliResult r =
      run_cli("retest " + sh(study_ + "/results.h5") + " --out " + sh(mount + "/x.h5"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_NE(r.err.find("--out:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(mount + "/x.h5"));
  EXPECT_FALSE(fs::exists(mount + "/x.h5.tmp"));
}

}  // namespace
}  // namespace xcsfarm::testing
