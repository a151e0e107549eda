// End-to-end runs of xcsf-arm run, resume, status, merge and export on tiny studies: resuming
// recomputes nothing, --jobs 1 and 2 agree, runs killed with SIGKILL or stopped with SIGINT or
// SIGTERM resume to bit-identical datasets, a failing trial is isolated, a second run is locked
// out, and bad input exits 2 having created nothing.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "tests/cli/cli_runner.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::testing {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test.
std::string scratch(const std::string& name) {
  return scratch_dir("study_cli", name);
}

// 2 experiments x 3 trials, well under a second in Release.
constexpr const char* kTiny = R"({
  "study": "tiny", "seed": 3, "trials": 3,
  "base": {"iterations": 3000, "record_interval": 500,
           "test": {"interval": 1000, "tasks": 10}, "xcsf": {"max_population": 100}},
  "sweep": {"/task_space": ["cartesian", "egocentric"]}})";

// 2 experiments x 2 trials of a few seconds each: long enough to be killed mid-run. Sanitizer
// builds run the learner 5 to 30 times slower, so they get a shorter study with the same
// structure (several checkpoints per trial).
#ifdef XCSFARM_SANITIZED
constexpr const char* kMedium = R"({
  "study": "medium", "seed": 5, "trials": 2,
  "base": {"iterations": 4000, "record_interval": 500,
           "test": {"interval": 500, "tasks": 10}, "xcsf": {"max_population": 150}},
  "sweep": {"/task_space": ["cartesian", "egocentric"]}})";
#else
constexpr const char* kMedium = R"({
  "study": "medium", "seed": 5, "trials": 2,
  "base": {"iterations": 16000, "record_interval": 500,
           "test": {"interval": 2000, "tasks": 30}, "xcsf": {"max_population": 300}},
  "sweep": {"/task_space": ["cartesian", "egocentric"]}})";
#endif

// The kill test's study: as kMedium, with three times the test points, so that ten kills, each
// after one more line of progress, leave it unfinished (about 5 s uninterrupted in Release).
#ifdef XCSFARM_SANITIZED
constexpr const char* kKilled = R"({
  "study": "killed", "seed": 5, "trials": 2,
  "base": {"iterations": 12000, "record_interval": 500,
           "test": {"interval": 500, "tasks": 10}, "xcsf": {"max_population": 150}},
  "sweep": {"/task_space": ["cartesian", "egocentric"]}})";
#else
constexpr const char* kKilled = R"({
  "study": "killed", "seed": 5, "trials": 2,
  "base": {"iterations": 48000, "record_interval": 500,
           "test": {"interval": 2000, "tasks": 30}, "xcsf": {"max_population": 300}},
  "sweep": {"/task_space": ["cartesian", "egocentric"]}})";
#endif

std::string manifest(const std::string& dir, const std::string& text) {
  const std::string path = dir + "/manifest.in.json";
  std::ofstream(path) << text;
  return path;
}

bool have_h5diff() {
  return std::system("command -v h5diff >/dev/null 2>&1") == 0;
}

// Every dataset and attribute equal, the wall-clock times under /timing excepted.
int h5diff(const std::string& a, const std::string& b) {
  const int status = std::system(
      ("h5diff --exclude-path /timing '" + a + "' '" + b + "' >/dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.path().string().find(".tmp") != std::string::npos) out.push_back(e.path().string());
  }
  return out;
}

// The CLI started in the background (stdout and stderr to files).
class Background {
 public:
  Background(const std::string& args, const std::string& out_prefix) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string command = std::string("exec '") + XCSFARM_CLI + "' " + args + " >'" +
                                  out_prefix + ".out' 2>'" + out_prefix + ".err'";
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Background() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  void signal(int s) const { ::kill(pid_, s); }
  bool running() {
    if (reaped_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      reaped_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return !reaped_;
  }
  int wait() {
    if (!reaped_) {
      int status = 0;
      ::waitpid(pid_, &status, 0);
      reaped_ = true;
      code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return code_;
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int code_ = -1;
};

std::size_t lines_of(const std::string& path) {
  std::ifstream in(path);
  return static_cast<std::size_t>(
      std::count(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>(), '\n'));
}

// Waits until the run log has grown past `lines` lines or the process ended (at most 60 s).
void wait_for_progress(Background& run, const std::string& log, std::size_t lines) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (run.running() && lines_of(log) <= lines && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

// One uninterrupted run of the medium study, shared by the interruption tests.
const std::string& medium_reference() {
  static const std::string results = [] {
    const std::string dir = scratch("medium_reference");
    const CliResult r =
        run_cli("run '" + manifest(dir, kMedium) + "' --out '" + dir + "/study' --jobs 2 --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return dir + "/study/results.h5";
  }();
  return results;
}

TEST(RunCommand, RunsResumesAndReports) {
  const std::string dir = scratch("run");
  const std::string m = manifest(dir, kTiny), out = dir + "/study";
  const CliResult r = run_cli("run '" + m + "' --out '" + out + "' --jobs 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("6 trial(s) finished now, 0 already done, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("results: " + out + "/results.h5"), std::string::npos) << r.out;
  // Not a terminal: one log line per test point and per finished trial, also in run.log.
  EXPECT_NE(r.err.find("task_space-egocentric/trial-002 test 3000/3000: reach"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("task_space-cartesian/trial-001 done in"), std::string::npos) << r.err;
  EXPECT_NE(read_file(out + "/run.log").find("task_space-cartesian/trial-001 done in"),
            std::string::npos);
  for (const char* file : {"study.json", "manifest.json", "run.log", "results.h5",
                           "trials/task_space-cartesian/trial-000.h5",
                           "trials/task_space-egocentric/trial-002.status.json"}) {
    EXPECT_TRUE(fs::exists(out + "/" + file)) << file;
  }
  EXPECT_TRUE(temporaries(out).empty());

  const CliResult again = run_cli("run '" + m + "' --out '" + out + "' --quiet");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("0 trial(s) finished now, 6 already done"), std::string::npos);
  EXPECT_TRUE(again.err.empty()) << again.err;  // --quiet

  const CliResult status = run_cli("status '" + out + "'");
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("totals: 6 done, 0 running, 0 pending, 0 interrupted, 0 failed; "
                            "results.h5 written"),
            std::string::npos)
      << status.out;
  const CliResult json = run_cli("status '" + out + "' --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json j = nlohmann::json::parse(json.out);
  EXPECT_EQ(j["totals"]["done"], 6);
  ASSERT_EQ(j["trials"].size(), 6u);
  EXPECT_EQ(j["trials"][5]["experiment"], "task_space-egocentric");
  EXPECT_EQ(j["trials"][5]["iteration"], 3000);

  const CliResult resume = run_cli("resume '" + out + "' --quiet");
  EXPECT_EQ(resume.exit_code, 0) << resume.err;
  EXPECT_NE(resume.out.find("6 already done"), std::string::npos);

  const CliResult merged = run_cli("merge '" + out + "' --out '" + dir + "/merged.h5'");
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_NE(merged.out.find("6 of 6 trial(s)"), std::string::npos) << merged.out;
  if (have_h5diff()) {
    EXPECT_EQ(h5diff(out + "/results.h5", dir + "/merged.h5"), 0);
  }

  const CliResult csv = run_cli("export '" + out + "' --csv '" + dir + "/csv'");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  for (const char* file : {"task_space-cartesian_reach.csv", "task_space-egocentric_curve.csv",
                           "task_space-egocentric_path_efficiency.csv"}) {
    EXPECT_GT(fs::file_size(dir + "/csv/" + file), 0u) << file;
  }
}

// Body changes through every study command: two events (a tool, then a lock), with denser tests
// after each, for XCSF and the stale oracle. A trial failed after the first event resumes to the
// uninterrupted run's results.
TEST(RunCommand, AStudyWithBodyChangesRunsResumesMergesAndExports) {
  constexpr const char* kEvents = R"({
    "study": "events", "seed": 3, "trials": 2,
    "base": {"iterations": 6000, "record_interval": 500, "xcsf": {"max_population": 100},
             "test": {"interval": 2000, "tasks": 10, "after_event_interval": 500,
                      "after_event_span": 1000},
             "events": [{"at": 3000, "change": {"tool": [0.1, 0, 0]}},
                        {"at": 4500, "change": {"joint_lock": {"joint": "q4", "angle": 1.0}}}]},
    "sweep": {"/learner": ["xcsf", "stale_oracle"]}})";
  const std::string dir = scratch("events");
  const std::string m = manifest(dir, kEvents), out = dir + "/study";
  const CliResult reference = run_cli("run '" + m + "' --out '" + dir + "/reference' -q --jobs 2");
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const CliResult failed = run_cli_testing("run '" + m + "' --out '" + out + "' -q --jobs 2",
                                           "XCSFARM_FAIL_AT=learner-xcsf/1@4000");
  EXPECT_EQ(failed.exit_code, 1) << failed.err;
  const CliResult resumed = run_cli("resume '" + out + "' -q");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  if (have_h5diff()) {
    EXPECT_EQ(h5diff(dir + "/reference/results.h5", out + "/results.h5"), 0);
  }
  const CliResult merged = run_cli("merge '" + out + "' --out '" + dir + "/merged.h5'");
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_NE(merged.out.find("4 of 4 trial(s)"), std::string::npos) << merged.out;
  const CliResult csv = run_cli("export '" + out + "' --csv '" + dir + "/csv'");
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  // The tests at 2000, 3000 (the first event), 3500, 4000, 4500 (the second), 5000, 5500, 6000.
  const std::string reach = read_file(dir + "/csv/learner-xcsf_reach.csv");
  for (const char* iteration : {"\n3000,", "\n3500,", "\n4500,", "\n5500,"}) {
    EXPECT_NE(reach.find(iteration), std::string::npos) << iteration << " in\n" << reach;
  }
}

TEST(RunCommand, OneAndTwoJobsWriteIdenticalResults) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string dir = scratch("jobs");
  const std::string m = manifest(dir, kTiny);
  ASSERT_EQ(run_cli("run '" + m + "' --out '" + dir + "/one' --jobs 1 -q").exit_code, 0);
  ASSERT_EQ(run_cli("run '" + m + "' --out '" + dir + "/two' --jobs 2 -q").exit_code, 0);
  EXPECT_EQ(h5diff(dir + "/one/results.h5", dir + "/two/results.h5"), 0);
  // And h5diff has teeth: another seed differs.
  std::string other = kTiny;
  other.replace(other.find("\"seed\": 3"), 9, "\"seed\": 4");
  ASSERT_EQ(run_cli("run '" + manifest(dir, other) + "' --out '" + dir + "/other' -q").exit_code,
            0);
  EXPECT_EQ(h5diff(dir + "/one/results.h5", dir + "/other/results.h5"), 1);
}

// Several manifests run as one run: each study in its own directory (results/<study>), with the
// results of running it alone, the longest trials first across the studies (here, with one job,
// every trial of the longer study finishes before any of the shorter one starts); --out and a
// study given twice are refused before anything is created.
TEST(RunCommand, SeveralManifestsRunAsOneRunLongestTrialsFirst) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string dir = scratch("several");
  std::string shorter = kTiny;
  shorter.replace(shorter.find("\"tiny\""), 6, "\"short\"");
  shorter.replace(shorter.find("\"iterations\": 3000"), 18, "\"iterations\": 1000");
  const std::string a = dir + "/a.json", b = dir + "/b.json";
  std::ofstream(a) << kTiny;
  std::ofstream(b) << shorter;
  const std::string in_dir = "cd '" + dir + "' &&";
  // The shorter study first on the command line: the order of the run is by expected length.
  const CliResult r = run_cli("run b.json a.json --jobs 1 -q", in_dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("results/tiny/results.h5"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("results/short/results.h5"), std::string::npos) << r.out;
  fs::file_time_type last_long = fs::file_time_type::min(), first_short = fs::file_time_type::max();
  for (const auto& e : fs::recursive_directory_iterator(dir + "/results")) {
    if (e.path().extension() != ".h5" || e.path().filename() == "results.h5") continue;
    const auto t = fs::last_write_time(e.path());
    if (e.path().string().find("/tiny/") != std::string::npos) last_long = std::max(last_long, t);
    if (e.path().string().find("/short/") != std::string::npos) {
      first_short = std::min(first_short, t);
    }
  }
  EXPECT_LT(last_long, first_short) << "the longer study's trials run first";
  ASSERT_EQ(run_cli("run '" + a + "' --out '" + dir + "/alone' -q").exit_code, 0);
  EXPECT_EQ(h5diff(dir + "/results/tiny/results.h5", dir + "/alone/results.h5"), 0);

  const CliResult out = run_cli("run a.json b.json --out x -q", in_dir);
  EXPECT_EQ(out.exit_code, 2);
  EXPECT_NE(out.err.find("--out"), std::string::npos) << out.err;
  const CliResult twice = run_cli("run a.json a.json -q", in_dir);
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("same study"), std::string::npos) << twice.err;
  EXPECT_FALSE(fs::exists(dir + "/x"));
}

// One uninterrupted run of the kill tests' study.
const std::string& killed_reference() {
  static const std::string results = [] {
    const std::string dir = scratch("killed_reference");
    const CliResult r =
        run_cli("run '" + manifest(dir, kKilled) + "' --out '" + dir + "/study' --jobs 2 --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return dir + "/study/results.h5";
  }();
  return results;
}

TEST(RunCommand, RunsKilledAtRandomMomentsResumeToIdenticalResults) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string reference = killed_reference();
  const std::string dir = scratch("killed");
  const std::string m = manifest(dir, kKilled), out = dir + "/study";
  const unsigned seed = 2026;  // seeded: a failure replays
  std::mt19937 rng(seed);
  std::vector<int> delays;
  for (int kill = 0; kill < 10; ++kill) {
    // Each kill after one more line of progress (a test point or a finished trial), then a
    // random 0-149 ms: anywhere in learning, testing, checkpointing or writing a trial file.
    const std::size_t lines = fs::exists(out + "/run.log") ? lines_of(out + "/run.log") : 0;
    Background run("run '" + m + "' --out '" + out + "' --jobs 2 -q", dir + "/bg");
    wait_for_progress(run, out + "/run.log", lines + 1);
    delays.push_back(static_cast<int>(rng() % 150));
    std::this_thread::sleep_for(std::chrono::milliseconds(delays.back()));
    ASSERT_TRUE(run.running()) << "the study finished after " << kill << " kills (seed " << seed
                               << "): make kKilled longer";
    run.signal(SIGKILL);
    ASSERT_EQ(run.wait(), 128 + SIGKILL);
  }
  RecordProperty("kill_delays_ms", ::testing::PrintToString(delays));
  const CliResult status = run_cli("status '" + out + "'");
  EXPECT_NE(status.out.find("interrupted"), std::string::npos) << status.out;
  // A kill during a write leaves a temporary file; plant one of each kind so that their removal
  // is tested whatever moments the kills hit.
  const fs::path experiment = *fs::directory_iterator(out + "/trials");
  for (const fs::path& planted :
       {experiment / "trial-000.ckpt.tmp", experiment / "trial-001.h5.tmp",
        experiment / "trial-000.status.json.tmp", fs::path(out) / "results.h5.tmp"}) {
    std::ofstream(planted) << "half-written";
  }
  const CliResult resumed = run_cli("resume '" + out + "' -q");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(h5diff(reference, out + "/results.h5"), 0);
  EXPECT_TRUE(temporaries(out).empty()) << ::testing::PrintToString(temporaries(out));
  const CliResult done = run_cli("status '" + out + "'");
  EXPECT_NE(done.out.find("totals: 4 done, 0 running, 0 pending, 0 interrupted, 0 failed"),
            std::string::npos)
      << done.out;
}

TEST(RunCommand, RunsStoppedBySignalsAtRandomMomentsResumeToIdenticalResults) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string reference = killed_reference();
  const std::string dir = scratch("stopped");
  const std::string m = manifest(dir, kKilled), out = dir + "/study";
  std::mt19937 rng(2027);  // seeded: a failure replays
  for (int stop = 0; stop < 6; ++stop) {
    const int signal_number = stop % 2 == 0 ? SIGINT : SIGTERM;
    const std::size_t lines = fs::exists(out + "/run.log") ? lines_of(out + "/run.log") : 0;
    Background run("run '" + m + "' --out '" + out + "' --jobs 2 -q", dir + "/bg");
    wait_for_progress(run, out + "/run.log", lines + 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 150));
    ASSERT_TRUE(run.running()) << "the study finished after " << stop << " stops";
    run.signal(signal_number);
    ASSERT_EQ(run.wait(), 128 + signal_number) << "stop " << stop;
    EXPECT_NE(read_file(dir + "/bg.err").find("Resume with: xcsf-arm resume " + out),
              std::string::npos)
        << "stop " << stop;
    // A clean stop leaves no temporary file at all.
    EXPECT_TRUE(temporaries(out).empty()) << ::testing::PrintToString(temporaries(out));
  }
  EXPECT_NE(run_cli("status '" + out + "'").out.find("interrupted"), std::string::npos);
  const CliResult resumed = run_cli("resume '" + out + "' -q");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(h5diff(reference, out + "/results.h5"), 0);
  EXPECT_NE(run_cli("status '" + out + "'").out.find("totals: 4 done"), std::string::npos);
}

void expect_clean_stop(int signal_number, const std::string& name) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string reference = medium_reference();
  const std::string dir = scratch(name);
  const std::string m = manifest(dir, kMedium), out = dir + "/study";
  Background run("run '" + m + "' --out '" + out + "' --jobs 2", dir + "/bg");
  wait_for_progress(run, out + "/run.log", 1);
  ASSERT_TRUE(run.running()) << "the study finished before it could be interrupted";
  run.signal(signal_number);
  EXPECT_EQ(run.wait(), 128 + signal_number);
  const std::string err = read_file(dir + "/bg.err");
  EXPECT_NE(err.find("Resume with: xcsf-arm resume " + out), std::string::npos) << err;
  EXPECT_NE(read_file(out + "/run.log").find("and stopped"), std::string::npos);
  EXPECT_NE(run_cli("status '" + out + "'").out.find("interrupted"), std::string::npos);
  const CliResult resumed = run_cli("resume '" + out + "' -q");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(h5diff(reference, out + "/results.h5"), 0);
}

TEST(RunCommand, SigintCheckpointsAndSaysHowToResume) {
  expect_clean_stop(SIGINT, "sigint");
}
TEST(RunCommand, SigtermCheckpointsAndSaysHowToResume) {
  expect_clean_stop(SIGTERM, "sigterm");
}

TEST(RunCommand, AFailingTrialIsIsolatedAndRerunnable) {
  const std::string dir = scratch("failing");
  const std::string m = manifest(dir, kTiny), out = dir + "/study";
  const CliResult r = run_cli_testing("run '" + m + "' --out '" + out + "' -q --jobs 2",
                                      "XCSFARM_FAIL_AT=task_space-cartesian/1@2000");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1 trial(s) failed:\n  task_space-cartesian/trial-001: injected failure"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.out.find("5 trial(s) finished now, 0 already done, 1 failed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("results.h5 not written"), std::string::npos);
  const CliResult status = run_cli("status '" + out + "'");
  EXPECT_NE(status.out.find("failed      1000/3000 (33 %)           0.000   1  injected failure"),
            std::string::npos)
      << status.out;
  const CliResult rerun = run_cli("resume '" + out + "' -q");
  EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_NE(rerun.out.find("1 trial(s) finished now, 5 already done, 0 failed"), std::string::npos)
      << rerun.out;
  EXPECT_TRUE(fs::exists(out + "/results.h5"));
}

TEST(RunCommand, ASecondRunIsLockedOutWhileTheFirstLives) {
  const std::string dir = scratch("lock");
  const std::string m = manifest(dir, kMedium), out = dir + "/study";
  {
    Background first("run '" + m + "' --out '" + out + "' --jobs 1 -q", dir + "/bg");
    wait_for_progress(first, out + "/run.log", 1);
    ASSERT_TRUE(first.running());
    const CliResult second = run_cli("run '" + m + "' --out '" + out + "' -q");
    EXPECT_EQ(second.exit_code, 1);
    EXPECT_NE(second.err.find("is being run by process " + std::to_string(first.pid())),
              std::string::npos)
        << second.err;
    first.signal(SIGKILL);
    first.wait();
  }
  // The killed run's locks died with it: the next run takes over and finishes.
  const CliResult third = run_cli("run '" + m + "' --out '" + out + "' -q --trials 0");
  EXPECT_EQ(third.exit_code, 0) << third.err;
  EXPECT_NE(third.out.find("results.h5 not written: 2 trial(s) of the study are not done"),
            std::string::npos)
      << third.out;
  const CliResult merged = run_cli("merge '" + out + "'");
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  EXPECT_NE(merged.out.find("2 of 4 trial(s); missing: task_space-cartesian/trial-001 "
                            "task_space-egocentric/trial-001"),
            std::string::npos)
      << merged.out;
  EXPECT_TRUE(fs::exists(out + "/results.h5"));
}

// A directory for a study of thousands of trials: in /dev/shm when there is one, else under
// gtest's TempDir. Most of such a run's time on a disk goes to fsync (a few per trial); what the
// tests check -- descriptors, exit codes, every trial done -- is the same on any filesystem.
std::string many_files_scratch(const std::string& name) {
  std::error_code ec;
  if (fs::is_directory("/dev/shm", ec) && ::access("/dev/shm", W_OK) == 0) {
    const fs::path dir =
        fs::path("/dev/shm") / ("xcsfarm_study_cli_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(dir, ec);
    if (fs::create_directories(dir, ec)) return dir.string();
  }
  return scratch(name);
}

// Removes its directory at the end of the test when it is in /dev/shm (where it takes memory);
// scratch directories stay for inspection.
struct RemovedIfInMemory {
  std::string dir;
  ~RemovedIfInMemory() {
    std::error_code ec;
    if (dir.rfind("/dev/shm/", 0) == 0) fs::remove_all(dir, ec);
  }
};

// Sanitizer builds run trials several times slower: fewer trials, still more than the limit of
// descriptors the test sets.
#ifdef XCSFARM_SANITIZED
constexpr int kManyTrials = 600;
#else
constexpr int kManyTrials = 5000;
#endif

// kManyTrials trials of a few milliseconds each: 10 iterations of the 2-joint arm, one test task.
std::string many_trials_manifest() {
  return R"({"study": "many", "seed": 1, "trials": )" + std::to_string(kManyTrials) + R"(,
  "base": {"iterations": 10, "record_interval": 10, "arm": "paper2dof",
           "test": {"interval": 10, "tasks": 1, "max_steps": 10},
           "xcsf": {"max_population": 10}}})";
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Sends `signal` to `run` and returns the seconds until it ended; a process still going after
// `limit` seconds is killed (the seconds returned are then above `limit`).
double seconds_to_end(Background& run, int signal, double limit = 30.0) {
  const auto sent = std::chrono::steady_clock::now();
  run.signal(signal);
  while (run.running() && seconds_since(sent) < limit) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const double seconds = seconds_since(sent);
  if (run.running()) run.signal(SIGKILL);
  run.wait();
  return seconds;
}

// Waits until the file at `path` contains `text` or the process ended (at most 120 s).
void wait_for_text(Background& run, const std::string& path, const std::string& text) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (run.running() && read_file(path).find(text) == std::string::npos &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// A run keeps one descriptor for its claim on the trials and one lock per running trial, and the
// merge none per trial: 5,000 trials run under a limit of 256 descriptors (they used to hold one
// lock per trial for the whole run: "Too many open files" past about 250 trials).
TEST(RunCommand, FiveThousandTrialsRunUnderAnOpenFileLimitOf256) {
  const std::string dir = many_files_scratch("many");
  const RemovedIfInMemory cleanup{dir};
  const std::string m = manifest(dir, many_trials_manifest()), out = dir + "/study";
  const std::string all = std::to_string(kManyTrials);
  const auto started = std::chrono::steady_clock::now();
  const CliResult r =
      run_cli("run '" + m + "' --out '" + out + "' --jobs 2 -q", "ulimit -n 256 &&");
  const double seconds = seconds_since(started);
  RecordProperty("run_seconds", std::to_string(seconds));
  std::printf("%s trials under ulimit -n 256: %.1f s\n", all.c_str(), seconds);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(all + " trial(s) finished now, 0 already done, 0 failed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("results: " + out + "/results.h5"), std::string::npos) << r.out;
  const CliResult status = run_cli("status '" + out + "' --json");
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const nlohmann::json j = nlohmann::json::parse(status.out);
  EXPECT_EQ(j["totals"]["done"], kManyTrials);
  EXPECT_EQ(j["results_complete"], true);
  EXPECT_TRUE(fs::is_empty(out + "/runs")) << "the run's claim ended with it";

  // A stop request ends a long merge, leaving nothing behind.
  {
    Background merge("merge '" + out + "' --out '" + dir + "/stopped.h5'", dir + "/merge");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (merge.running()) {
      const double stop = seconds_to_end(merge, SIGTERM);
      RecordProperty("merge_stop_seconds", std::to_string(stop));
      EXPECT_LT(stop, 5.0);
      EXPECT_EQ(merge.wait(), 128 + SIGTERM) << read_file(dir + "/merge.err");
      EXPECT_NE(read_file(dir + "/merge.err").find("stopped by SIGTERM before finishing"),
                std::string::npos)
          << read_file(dir + "/merge.err");
      EXPECT_FALSE(fs::exists(dir + "/stopped.h5"));
      EXPECT_FALSE(fs::exists(dir + "/stopped.h5.tmp"));
    }
  }
}

// One trial whose single movement runs 2 x 10^6 control steps (about 40 s): a stop request ends it
// within milliseconds, not at its end.
constexpr const char* kLongMovement = R"({
  "study": "long_movement", "seed": 2, "trials": 1,
  "base": {"iterations": 1000, "record_interval": 500,
           "test": {"interval": 1000, "tasks": 10}, "xcsf": {"max_population": 50},
           "movement": {"enabled": true, "steps": 2000000}}})";

TEST(RunCommand, SigtermInAMovementOfTwoMillionStepsStopsWithinSeconds) {
  const std::string dir = scratch("long_movement");
  const std::string m = manifest(dir, kLongMovement), out = dir + "/study";
  const std::string log = out + "/run.log";
  Background run("run '" + m + "' --out '" + out + "' --jobs 1 -q", dir + "/bg");
  wait_for_text(run, log, "base/trial-000 test 1000/1000");  // learning done, the movement starts
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(run.running()) << read_file(dir + "/bg.err");
  const double seconds = seconds_to_end(run, SIGTERM);
  RecordProperty("stop_seconds", std::to_string(seconds));
  std::printf("SIGTERM in the movement: stopped after %.3f s\n", seconds);
  EXPECT_LT(seconds, 5.0);
  EXPECT_EQ(run.wait(), 128 + SIGTERM);
  EXPECT_NE(read_file(dir + "/bg.err").find("Resume with: xcsf-arm resume " + out),
            std::string::npos)
      << read_file(dir + "/bg.err");
  EXPECT_NE(read_file(log).find(
                "base/trial-000: checkpointed at iteration 1000 (in its single movement) and "
                "stopped"),
            std::string::npos)
      << read_file(log);
  EXPECT_TRUE(fs::exists(out + "/trials/base/trial-000.ckpt"));
  EXPECT_TRUE(temporaries(out).empty()) << ::testing::PrintToString(temporaries(out));
  EXPECT_NE(run_cli("status '" + out + "'").out.find("interrupted"), std::string::npos);

  // Resumable: the run resumes from the checkpoint into the movement, and stops as promptly.
  Background again("resume '" + out + "' --jobs 1 -q", dir + "/again");
  wait_for_text(again, log, "resumed from its checkpoint at iteration 1000");
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(again.running()) << read_file(dir + "/again.err");
  EXPECT_LT(seconds_to_end(again, SIGINT), 5.0);
  EXPECT_EQ(again.wait(), 128 + SIGINT);
  EXPECT_EQ(count_of(read_file(log), "(in its single movement) and stopped"), 2u) << read_file(log);
}

// One trial with one offline test of 6,000 tasks (about a second in Release on an idle machine,
// after a few milliseconds of learning): a stop request 300 ms into the run lands in the test.
// Sanitizer builds: a fifth of the tasks, each several times slower, and a later request.
#ifdef XCSFARM_SANITIZED
constexpr const char* kLongTest = R"({
  "study": "long_test", "seed": 4, "trials": 1,
  "base": {"iterations": 1000, "record_interval": 500,
           "test": {"interval": 1000, "tasks": 2000}, "xcsf": {"max_population": 100}}})";
constexpr int kInTestMs = 1000;
#else
constexpr const char* kLongTest = R"({
  "study": "long_test", "seed": 4, "trials": 1,
  "base": {"iterations": 1000, "record_interval": 500,
           "test": {"interval": 1000, "tasks": 6000}, "xcsf": {"max_population": 100}}})";
constexpr int kInTestMs = 300;
#endif

TEST(RunCommand, SigtermInAnOfflineTestStopsWithinSecondsAndResumesIdentically) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string dir = scratch("long_test");
  const std::string m = manifest(dir, kLongTest), out = dir + "/study";
  const std::string log = out + "/run.log";
  const CliResult reference = run_cli("run '" + m + "' --out '" + dir + "/reference' --jobs 1 -q");
  ASSERT_EQ(reference.exit_code, 0) << reference.err;

  Background run("run '" + m + "' --out '" + out + "' --jobs 1 -q", dir + "/bg");
  wait_for_text(run, log, "1 trial(s) to run");  // the run's first line, as it starts the trial
  std::this_thread::sleep_for(std::chrono::milliseconds(kInTestMs));
  ASSERT_TRUE(run.running()) << read_file(dir + "/bg.err");
  const double seconds = seconds_to_end(run, SIGTERM);
  RecordProperty("stop_seconds", std::to_string(seconds));
  std::printf("SIGTERM in the offline test: stopped after %.3f s\n", seconds);
  EXPECT_LT(seconds, 5.0);
  EXPECT_EQ(run.wait(), 128 + SIGTERM);
  EXPECT_NE(read_file(log).find(
                "base/trial-000: checkpointed at iteration 1000 (in its offline test) and stopped"),
            std::string::npos)
      << read_file(log);
  EXPECT_TRUE(temporaries(out).empty()) << ::testing::PrintToString(temporaries(out));

  // The resumed run runs the interrupted test from its start, and nothing else twice.
  const CliResult resumed = run_cli("resume '" + out + "' -q");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(read_file(log).find("resumed from its checkpoint at iteration 1000"),
            std::string::npos);
  EXPECT_EQ(count_of(read_file(log), "base/trial-000 test 1000/1000"), 1u) << read_file(log);
  EXPECT_EQ(h5diff(dir + "/reference/results.h5", out + "/results.h5"), 0);
}

// The single-trial, fit and reach commands check for stop requests in their loops too, and exit
// 128 + the signal.
TEST(Commands, SigtermEndsLongTrialFitAndReachCommandsWithinSeconds) {
  const std::string dir = scratch("commands");
  const std::string config = dir + "/trial.json";
  std::ofstream(config) << R"({"iterations": 1000, "test": {"interval": 1000, "tasks": 10},
      "xcsf": {"max_population": 50}, "movement": {"enabled": true, "steps": 2000000}})";
  const std::string csv = dir + "/linear.csv";
  {
    std::ofstream f(csv);
    f << "x1,y1\n";
    for (int i = 0; i <= 50; ++i) f << i / 50.0 << "," << 0.5 * i / 50.0 + 0.1 << "\n";
  }
  for (const std::string& args :
       {"trial --config '" + config + "'",
        "fit --train '" + csv + "' --test '" + csv + "' --iterations 1000000000",
        std::string("reach --steps 10000000")}) {
    Background command(args, dir + "/command");
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    ASSERT_TRUE(command.running()) << args << ": " << read_file(dir + "/command.err");
    EXPECT_LT(seconds_to_end(command, SIGTERM), 5.0) << args;
    EXPECT_EQ(command.wait(), 128 + SIGTERM) << args;
    EXPECT_NE(read_file(dir + "/command.err").find("stopped by SIGTERM before finishing"),
              std::string::npos)
        << args << ": " << read_file(dir + "/command.err");
  }
}

struct BadManifest {
  std::string text;
  std::vector<std::string> messages;
};

TEST(RunCommand, BadManifestsExitTwoNamingTheFieldAndCreateNothing) {
  const std::vector<BadManifest> cases = {
      {R"({"study": "s", "trials": 0})", {"/trials: must be in [1, 100000] (got 0)"}},
      {R"({"study": "s",)", {"invalid JSON: parse error at line 1, column 15"}},
      {"", {"invalid JSON"}},
      {R"([])", {"/: must be an object"}},
      {R"({"study": "s", "trails": 3})", {"/trails: unknown key"}},
      {R"({"study": "s", "seed": "1"})", {"/seed: must be an integer, not a string"}},
      {R"({"study": "s", "base": {"xcsf": {"max_population": 0}}})",
       {"/base/xcsf/max_population: must be at least 1"}},
      {R"({"study": "s", "base": {"iterations": 1500, "test": {"interval": 1000}}})",
       {"/base/iterations: must be a multiple of /test/interval"}},
      {R"({"study": "s", "base": {"xcsf": {"chi": 1.5}}})", {"/base/xcsf/chi: must be in [0, 1]"}},
      {R"({"study": "s", "base": {"xcsf": {"cover_stretch_min": 0.5, "cover_stretch_max": 0.1}}})",
       {"/base/xcsf/cover_stretch_max: must be at least cover_stretch_min"}},
      {R"({"study": "s", "experiments": [{"name": "a"}, {"name": "a"}]})",
       {"/experiments/1/name: expands to the experiment name \"a\""}},
      {R"({"study": "s", "sweep": {"/xcsf/nope": [1]}})",
       {"/sweep/~1xcsf~1nope: names no parameter"}},
      {R"({"study": "s", "sweep": {"/task_space": []}})",
       {"/sweep/~1task_space: must be a non-empty array"}},
      {R"({"study": "../x"})", {"/study: must be safe as a directory name"}},
      {R"({"study": "/tmp/abs"})", {"/study: must be safe as a directory name"}},
      {R"({"study": "s", "experiments": [{"name": "a/b"}]})",
       {"/experiments/0/name: must be safe as a file name"}},
      {R"({"study": "s", "trials": -1, "seed": -2})",
       {"/seed: is out of the representable range", "/trials: must be in [1, 100000]"}},
      // 200,000 levels: refused before parsing (a recursive copy would overflow the stack).
      {"{\"study\": " + std::string(200000, '[') + std::string(200000, ']') + "}",
       {"invalid JSON: nested deeper than 64 levels at line 1, column 74"}},
      {"{\"study\": \"s\xff\xfe\"}", {"invalid JSON", "ill-formed UTF-8"}},
  };
  const std::string dir = scratch("bad");
  for (const BadManifest& c : cases) {
    const std::string shown = c.text.substr(0, 200);
    const std::string path = manifest(dir, c.text), out = dir + "/never";
    const CliResult r = run_cli("run '" + path + "' --out '" + out + "'");
    EXPECT_EQ(r.exit_code, 2) << shown << "\n" << r.err;
    for (const std::string& m : c.messages) {
      EXPECT_NE(r.err.find(m), std::string::npos) << shown << "\nstderr: " << r.err;
    }
    EXPECT_TRUE(r.out.empty()) << shown;
    EXPECT_FALSE(fs::exists(out)) << shown;
    EXPECT_FALSE(fs::exists("results/s")) << shown;
  }
}

// The documented caps (docs/USER_GUIDE.md): 10,000 experiments however given, 100,000 trials in
// all; a manifest beyond them is refused by its JSON pointer before anything is created.
TEST(RunCommand, StudiesAboveTheCapsExitTwoNamingTheFieldAndCreateNothing) {
  const std::string dir = scratch("caps");
  nlohmann::json listed = nlohmann::json::array();
  for (int i = 0; i < 20'000; ++i)
    listed.push_back({{"name", std::string("e").append(std::to_string(i))}});
  const std::vector<BadManifest> cases = {
      {nlohmann::json{{"study", "s"}, {"trials", 1}, {"experiments", listed}}.dump(),
       {"/experiments: has 20000 experiments: a manifest expands to at most 10000 experiments"}},
      {R"({"study": "s", "trials": 60000, "experiments": [{"name": "a"}, {"name": "b"}]})",
       {"/trials: gives 120000 trials (2 experiment(s) x 60000): a study has at most 100000 "
        "trials in all"}},
  };
  for (const BadManifest& c : cases) {
    const std::string path = manifest(dir, c.text), out = dir + "/never";
    for (const std::string& command :
         {"validate '" + path + "'", "run '" + path + "' --out '" + out + "'"}) {
      const CliResult r = run_cli(command);
      EXPECT_EQ(r.exit_code, 2) << command << "\n" << r.err;
      for (const std::string& message : c.messages) {
        EXPECT_NE(r.err.find(message), std::string::npos) << command << "\n" << r.err;
      }
      EXPECT_TRUE(r.out.empty()) << command;
      EXPECT_FALSE(fs::exists(out)) << command;
    }
  }
}

TEST(RunCommand, BadFlagsAndDirectoriesExitTwo) {
  const std::string dir = scratch("flags");
  const std::string m = manifest(dir, kTiny), out = dir + "/never";
  for (const std::string& flags :
       {std::string("--trials 3"), std::string("--trials 1-x"), std::string("--trials ''"),
        std::string("--jobs -1"), std::string("--checkpoint-every 0")}) {
    const CliResult r = run_cli("run '" + m + "' --out '" + out + "' " + flags);
    EXPECT_EQ(r.exit_code, 2) << flags << "\n" << r.err;
    EXPECT_FALSE(fs::exists(out)) << flags;
  }
  EXPECT_NE(run_cli("run '" + m + "' --out '" + out + "' --trials 3")
                .err.find("--trials: \"3\" goes beyond the last trial (use indices and ranges "
                          "such as 0,3,5-9; the study has 3 trials, indices 0 to 2)"),
            std::string::npos);
  for (const char* command : {"status", "resume", "merge"}) {
    const CliResult r = run_cli(std::string(command) + " '" + dir + "'");
    EXPECT_EQ(r.exit_code, 2) << command;
    EXPECT_NE(r.err.find("study.json: is missing"), std::string::npos) << command << r.err;
  }
  const CliResult r = run_cli("export '" + dir + "' --csv '" + dir + "/csv'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("results.h5: does not exist"), std::string::npos) << r.err;
}

// Every file under `dir` with its bytes.
std::map<std::string, std::string> files_under(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) out[e.path().string()] = read_file(e.path().string());
  }
  return out;
}

TEST(RunCommand, AFullDiskFailsTheTrialNamingTheFileAndLosesNothing) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff (hdf5-tools) is not installed";
  const std::string dir = scratch("full");
  const std::string m = manifest(dir, kTiny), out = dir + "/study";
  ASSERT_EQ(run_cli("run '" + m + "' --out '" + dir + "/reference' -q").exit_code, 0);
  ASSERT_EQ(run_cli("run '" + m + "' --out '" + out + "' --trials 0 -q").exit_code, 0);
  std::map<std::string, std::string> finished;
  for (const auto& [path, bytes] : files_under(out)) {
    if (path.size() > 3 && path.compare(path.size() - 3, 3, ".h5") == 0) finished[path] = bytes;
  }
  ASSERT_EQ(finished.size(), 2u);  // trial 0 of both experiments
  // A file-size limit of 32 KiB (sh counts 512-byte blocks): the trials' checkpoints and files
  // cannot be written, as on a full disk.
  const CliResult full = run_cli("run '" + m + "' --out '" + out + "' -q", "ulimit -f 64;");
  EXPECT_EQ(full.exit_code, 1) << full.err;
  EXPECT_NE(full.err.find("cannot write " + out + "/trials/"), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("File too large"), std::string::npos) << full.err;
  EXPECT_NE(full.err.find("Rerun them with: xcsf-arm resume " + out), std::string::npos);
  for (const auto& [path, bytes] : finished) EXPECT_EQ(read_file(path), bytes) << path;
  EXPECT_TRUE(temporaries(out).empty()) << ::testing::PrintToString(temporaries(out));
  EXPECT_FALSE(fs::exists(out + "/results.h5"));
  // With room again, resume finishes the study as if nothing had happened.
  const CliResult resumed = run_cli("resume '" + out + "' -q");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(h5diff(dir + "/reference/results.h5", out + "/results.h5"), 0);
}

TEST(RunCommand, AnUnwritableDirectoryIsNamedAndNothingIsCreated) {
  const std::string dir = scratch("unwritable");
  const std::string m = manifest(dir, kTiny);
  std::ofstream(dir + "/a_file") << "not a directory\n";
  const CliResult r = run_cli("run '" + m + "' --out '" + dir + "/a_file/study' -q");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot create the study directory " + dir + "/a_file/study"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(read_file(dir + "/a_file"), "not a directory\n");
  if (::geteuid() == 0) {
    std::printf("running as root: permission bits do not stop writes, read-only case skipped\n");
    return;
  }
  // A finished trial in a directory that became read-only: refused, naming a path, and the
  // finished trial is untouched.
  const std::string out = dir + "/study";
  ASSERT_EQ(run_cli("run '" + m + "' --out '" + out + "' --trials 0 -q").exit_code, 0);
  const std::map<std::string, std::string> before = files_under(out);
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (e.is_directory())
      fs::permissions(e.path(), fs::perms::owner_write, fs::perm_options::remove);
  }
  fs::permissions(out, fs::perms::owner_write, fs::perm_options::remove);
  const CliResult refused = run_cli("run '" + m + "' --out '" + out + "' -q");
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.err.find(out), std::string::npos) << refused.err;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (e.is_directory()) fs::permissions(e.path(), fs::perms::owner_write, fs::perm_options::add);
  }
  fs::permissions(out, fs::perms::owner_write, fs::perm_options::add);
  for (const auto& [path, bytes] : before) {
    if (path.find(".h5") != std::string::npos) {
      EXPECT_EQ(read_file(path), bytes) << path;
    }
  }
}

TEST(RunCommand, AChangedManifestIsRefusedNamingTheChange) {
  const std::string dir = scratch("changed");
  const std::string out = dir + "/study";
  ASSERT_EQ(run_cli("run '" + manifest(dir, kTiny) + "' --out '" + out + "' -q").exit_code, 0);
  std::string other = kTiny;
  other.replace(other.find("\"max_population\": 100"), 21, "\"max_population\": 120");
  const std::string m = manifest(dir, other);
  const CliResult refused = run_cli("run '" + m + "' --out '" + out + "' -q");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("experiment \"task_space-cartesian\": configuration changed at "
                             "/xcsf/max_population (100 -> 120)"),
            std::string::npos)
      << refused.err;
  EXPECT_NE(refused.err.find("use --restart"), std::string::npos);
  const CliResult restarted = run_cli("run '" + m + "' --out '" + out + "' -q --restart");
  EXPECT_EQ(restarted.exit_code, 0) << restarted.err;
  EXPECT_NE(restarted.out.find("6 trial(s) finished now, 0 already done"), std::string::npos);
}

}  // namespace
}  // namespace xcsfarm::testing
