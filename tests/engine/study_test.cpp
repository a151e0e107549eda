#include "engine/study.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/results.hpp"
#include "engine/trial.hpp"
#include "engine/trial_file.hpp"
#include "tests/engine/records_compare.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test.
std::string scratch(const std::string& name) {
  return testing::scratch_dir("study_test", name, false);
}

Manifest tiny_manifest(int trials = 2, std::uint64_t seed = 7) {
  return parse_manifest(nlohmann::json{{"study", "tiny"},
                                       {"seed", seed},
                                       {"trials", trials},
                                       {"base",
                                        {{"iterations", 3000},
                                         {"record_interval", 500},
                                         {"test", {{"interval", 1000}, {"tasks", 10}}},
                                         {"xcsf", {{"max_population", 100}}}}},
                                       {"sweep", {{"/task_space", {"cartesian", "egocentric"}}}}});
}

RunOptions quiet(const std::string& dir, int jobs = 1) {
  RunOptions o;
  o.out_dir = dir;
  o.jobs = jobs;
  o.quiet = true;
  o.stop_granularity = 250;
  return o;
}

TrialRecords records_of(const std::string& dir, const Manifest& m, int experiment, int trial) {
  const Experiment& e = m.experiments[static_cast<std::size_t>(experiment)];
  return read_trial_file(trial_path(dir, e.name, trial, ".h5"), e).records;
}

// Every trial of `m` in study directory `a` equals the same trial in `b` (expect_identical
// ignores the wall-clock seconds).
void expect_same_trials(const std::string& a, const std::string& b, const Manifest& m) {
  for (int e = 0; e < static_cast<int>(m.experiments.size()); ++e) {
    for (int t = 0; t < m.trials; ++t) {
      SCOPED_TRACE("experiment " + std::to_string(e) + ", trial " + std::to_string(t));
      expect_identical(records_of(a, m, e, t), records_of(b, m, e, t));
    }
  }
}

TEST(Files, AtomicWriteCreatesParentsAndLeavesNoTemporary) {
  const std::string dir = scratch("atomic");
  const std::string path = dir + "/a/b/file.txt";
  write_file_atomically(path, "first");
  write_file_atomically(path, std::string("second\0bytes", 12));
  EXPECT_EQ(read_file(path), std::string("second\0bytes", 12));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
}

TEST(Files, AtomicWriteFailureNamesThePath) {
  const std::string dir = scratch("atomic_fail");
  write_file_atomically(dir + "/plain", "x");
  try {
    write_file_atomically(dir + "/plain/below", "y");  // a file, not a directory, on the way
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/plain"), std::string::npos) << e.what();
  }
}

TEST(Files, LockExcludesAndNamesItsHolder) {
  const std::string path = scratch("lock") + "/x.lock";
  EXPECT_FALSE(FileLock::holder(path).has_value());  // no file: unlocked
  std::optional<FileLock> first = FileLock::try_acquire(path);
  ASSERT_TRUE(first.has_value());
  LockHolder holder;
  EXPECT_FALSE(FileLock::try_acquire(path, &holder).has_value());
  EXPECT_EQ(holder.pid, static_cast<long>(::getpid()));
  EXPECT_EQ(holder.host, host_name());
  ASSERT_TRUE(FileLock::holder(path).has_value());
  first.reset();
  EXPECT_FALSE(FileLock::holder(path).has_value());
  EXPECT_TRUE(FileLock::try_acquire(path).has_value());
}

TEST(Study, TrialListsParseIndicesAndRanges) {
  EXPECT_EQ(parse_trial_list("0,3,5-7", "--trials", 8), (std::vector<int>{0, 3, 5, 6, 7}));
  EXPECT_EQ(parse_trial_list("3,1,1", "--trials", 8), (std::vector<int>{1, 3}));
  EXPECT_EQ(parse_trial_list("0-2,1-3,007", "--trials", 8), (std::vector<int>{0, 1, 2, 3, 7}));
  // Each refusal says what is wrong with the part and what the study allows.
  const std::pair<const char*, const char*> bad[] = {
      {"", "\"\" selects no trial"},
      {"a", "\"a\" is not a trial index or range"},
      {"5-3", "\"5-3\" ends before it starts"},
      {"-1", "\"-1\" is negative: trial indices start at 0"},
      {"1,,2", "\"1,,2\" has an empty part between commas"},
      {"1,", "\"1,\" has an empty part between commas"},
      {"1-", "\"1-\" is not a trial index or range"},
      {"2.5", "\"2.5\" is not a trial index or range"},
      {"8", "\"8\" goes beyond the last trial"},
      {"0-8", "\"0-8\" goes beyond the last trial"},
      // A valid-looking range far beyond the study: refused, not expanded (it used to allocate
      // a billion indices before the range was checked).
      {"0-999999999", "\"0-999999999\" goes beyond the last trial"},
      {"99999999999", "\"99999999999\" goes beyond the last trial"},
  };
  for (const auto& [text, message] : bad) {
    try {
      parse_trial_list(text, "--trials", 8);
      ADD_FAILURE() << "accepted \"" << text << "\"";
    } catch (const InputError& e) {
      EXPECT_EQ(e.problems().at(0).where, "--trials");
      EXPECT_NE(e.problems().at(0).rule.find(message), std::string::npos) << e.what();
      EXPECT_NE(e.problems().at(0).rule.find("the study has 8 trials, indices 0 to 7"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(Study, TrialPathsAgreeWithTheResultFiles) {
  EXPECT_EQ(trial_path("d", "e", 7, ".h5"), trial_result_path("d", "e", 7));
  EXPECT_EQ(trial_path("d", "e", 1234, ".ckpt"), "d/trials/e/trial-1234.ckpt");
}

TEST(Study, DifferencesNameWhatChanged) {
  const Manifest a = tiny_manifest();
  EXPECT_TRUE(study_differences(study_identity(a), study_identity(a)).empty());
  const std::vector<std::string> seed =
      study_differences(study_identity(a), study_identity(tiny_manifest(2, 8)));
  ASSERT_EQ(seed.size(), 1u);
  EXPECT_NE(seed[0].find("seed"), std::string::npos);

  nlohmann::json source = a.source;
  source["base"]["xcsf"]["max_population"] = 300;
  const std::vector<std::string> changed =
      study_differences(study_identity(a), study_identity(parse_manifest(source)));
  ASSERT_EQ(changed.size(), 2u);  // both experiments
  EXPECT_NE(changed[0].find("/xcsf/max_population (100 -> 300)"), std::string::npos) << changed[0];

  source = a.source;
  source["sweep"]["/task_space"] = {"cartesian"};
  const std::vector<std::string> removed =
      study_differences(study_identity(a), study_identity(parse_manifest(source)));
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_NE(removed[0].find("\"task_space-egocentric\": in the study, not in the manifest"),
            std::string::npos)
      << removed[0];
}

TEST(Study, ChunkedAdvanceEqualsWholeIntervals) {
  TrialConfig c = tiny_manifest().experiments[0].config;
  Trial whole(c), chunked(c);
  const TrialRecords expected = whole.run();
  int tests = 0;
  while (!chunked.done()) tests += chunked.advance(137) != nullptr ? 1 : 0;
  EXPECT_EQ(tests, 3);
  expect_identical(chunked.records(), expected);
  EXPECT_EQ(chunked.save(), whole.save());
}

TEST(Study, RunWritesEveryTrialAndStoresItsIdentity) {
  const std::string dir = scratch("run");
  const Manifest m = tiny_manifest();
  const RunSummary s = run_study(m, quiet(dir));
  EXPECT_EQ(s.selected, 4);
  EXPECT_EQ(s.done, 4);
  EXPECT_TRUE(s.failed.empty());
  EXPECT_TRUE(s.results_written);
  EXPECT_TRUE(fs::exists(dir + "/results.h5"));
  EXPECT_TRUE(fs::exists(dir + "/run.log"));
  for (const TrialView& v : study_status(dir, m)) {
    EXPECT_EQ(v.status.state, TrialState::kDone) << v.experiment << " " << v.trial;
    EXPECT_EQ(v.status.attempts, 1);
    EXPECT_FALSE(fs::exists(trial_path(dir, v.experiment, v.trial, ".ckpt")));
  }
  // The stored study is the manifest: same experiments, hashes, seeds.
  const Manifest stored = load_study(dir);
  ASSERT_EQ(stored.experiments.size(), m.experiments.size());
  for (std::size_t i = 0; i < m.experiments.size(); ++i) {
    EXPECT_EQ(stored.experiments[i].hash, m.experiments[i].hash);
    EXPECT_EQ(trial_seed(stored, stored.experiments[i], 1), trial_seed(m, m.experiments[i], 1));
  }
  // A trial of the study equals the same trial run alone.
  TrialConfig alone = m.experiments[1].config;
  alone.seed = trial_seed(m, m.experiments[1], 1);
  expect_identical(records_of(dir, m, 1, 1), Trial(alone).run());

  // Running again recomputes nothing.
  const auto written = fs::last_write_time(trial_path(dir, m.experiments[0].name, 0, ".h5"));
  const RunSummary again = run_study(m, quiet(dir));
  EXPECT_EQ(again.done, 0);
  EXPECT_EQ(again.skipped, 4);
  EXPECT_EQ(fs::last_write_time(trial_path(dir, m.experiments[0].name, 0, ".h5")), written);
}

TEST(Study, OneAndTwoJobsGiveIdenticalTrials) {
  const Manifest m = tiny_manifest(3);
  const std::string one = scratch("jobs1"), two = scratch("jobs2");
  run_study(m, quiet(one, 1));
  run_study(m, quiet(two, 2));
  expect_same_trials(one, two, m);
}

TEST(Study, AStoppedStudyResumesToTheSameResults) {
  const Manifest m = tiny_manifest();
  const std::string straight = scratch("straight"), stopped = scratch("stopped");
  run_study(m, quiet(straight));
  request_stop(SIGINT);
  const RunSummary s = run_study(m, quiet(stopped, 2));
  clear_stop();
  EXPECT_EQ(s.done, 0);
  EXPECT_EQ(s.interrupted, 4);
  EXPECT_FALSE(s.results_written);
  EXPECT_FALSE(fs::exists(stopped + "/results.h5"));
  const RunSummary resumed = run_study(load_study(stopped), quiet(stopped, 2));
  EXPECT_EQ(resumed.done, 4);
  expect_same_trials(straight, stopped, m);
}

TEST(Study, AResumedCheckpointContinuesBitIdentically) {
  // Leave a mid-trial checkpoint, as a killed run would, and resume from it.
  const Manifest m = tiny_manifest(1);
  const std::string straight = scratch("ckpt_straight"), dir = scratch("ckpt");
  run_study(m, quiet(straight));
  const Experiment& e = m.experiments[0];
  TrialConfig c = e.config;
  c.seed = trial_seed(m, e, 0);
  Trial partial(c);
  partial.advance();
  partial.learn(321);
  RunOptions o = quiet(dir);
  o.trials = {0};
  request_stop(SIGTERM);
  run_study(m, o);  // creates the study, starts nothing
  clear_stop();
  write_file_atomically(trial_path(dir, e.name, 0, ".ckpt"), partial.save());
  run_study(m, o);
  expect_identical(records_of(straight, m, 0, 0), records_of(dir, m, 0, 0));
  EXPECT_NE(read_file(dir + "/run.log").find("resumed from its checkpoint at iteration 1321"),
            std::string::npos);
}

TEST(Study, ACorruptCheckpointRestartsTheTrialWithAWarning) {
  const Manifest m = tiny_manifest(1);
  const std::string straight = scratch("bad_straight"), dir = scratch("bad_ckpt");
  run_study(m, quiet(straight));
  const Experiment& e = m.experiments[0];
  write_file_atomically(trial_path(dir, e.name, 0, ".ckpt"), "not a checkpoint");
  RunOptions o = quiet(dir);
  o.trials = {0};
  const RunSummary s = run_study(m, o);
  EXPECT_TRUE(s.failed.empty());
  const std::string log = read_file(dir + "/run.log");
  EXPECT_NE(log.find("is unusable, the trial restarts from iteration 0"), std::string::npos) << log;
  expect_identical(records_of(straight, m, 0, 0), records_of(dir, m, 0, 0));
}

// A checkpoint taken at `iteration` (learning only, as a killed run leaves it).
std::string checkpoint_at(const Manifest& m, std::int64_t iteration) {
  const Experiment& e = m.experiments[0];
  TrialConfig c = e.config;
  c.seed = trial_seed(m, e, 0);
  Trial partial(c);
  while (partial.iteration() + 1000 <= iteration) partial.advance();
  if (partial.iteration() < iteration) partial.learn(iteration - partial.iteration());
  return partial.save();
}

// The study created with nothing started (a stop request before the first trial).
RunOptions created(const Manifest& m, const std::string& dir) {
  RunOptions o = quiet(dir);
  o.trials = {0};
  request_stop(SIGTERM);
  run_study(m, o);
  clear_stop();
  return o;
}

TEST(Study, ACorruptCheckpointFallsBackToThePreviousOne) {
  const Manifest m = tiny_manifest(1);
  const std::string straight = scratch("prev_straight"), dir = scratch("prev");
  run_study(m, quiet(straight));
  const RunOptions o = created(m, dir);
  const std::string ckpt = trial_path(dir, m.experiments[0].name, 0, ".ckpt");
  std::string newest = checkpoint_at(m, 2100);
  newest[newest.size() / 2] ^= 0x01;  // one flipped bit
  write_file_atomically(ckpt, newest);
  write_file_atomically(ckpt + ".prev", checkpoint_at(m, 1200));
  const RunSummary s = run_study(m, o);
  EXPECT_EQ(s.done, 2);  // trial 0 of both experiments
  const std::string log = read_file(dir + "/run.log");
  EXPECT_NE(log.find("checkpoint " + ckpt +
                     " is unusable, falling back to the previous "
                     "checkpoint " +
                     ckpt + ".prev"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("checksum"), std::string::npos) << log;
  EXPECT_NE(log.find("resumed from its previous checkpoint " + ckpt + ".prev at iteration 1200"),
            std::string::npos)
      << log;
  expect_identical(records_of(straight, m, 0, 0), records_of(dir, m, 0, 0));
  EXPECT_TRUE(fs::exists(ckpt + ".bad"));  // kept for inspection
  EXPECT_FALSE(fs::exists(ckpt));
  EXPECT_FALSE(fs::exists(ckpt + ".prev"));
}

TEST(Study, TwoCorruptCheckpointsRestartTheTrial) {
  const Manifest m = tiny_manifest(1);
  const std::string straight = scratch("two_straight"), dir = scratch("two_bad");
  run_study(m, quiet(straight));
  const RunOptions o = created(m, dir);
  const std::string ckpt = trial_path(dir, m.experiments[0].name, 0, ".ckpt");
  const std::string good = checkpoint_at(m, 2100);
  write_file_atomically(ckpt, good.substr(0, good.size() - 1));  // truncated
  const std::string older = checkpoint_at(m, 1200);
  write_file_atomically(ckpt + ".prev", "XCSF" + older.substr(4));  // bad magic
  run_study(m, o);
  const std::string log = read_file(dir + "/run.log");
  EXPECT_NE(log.find(ckpt + " is unusable, falling back"), std::string::npos) << log;
  EXPECT_NE(log.find(ckpt + ".prev is unusable, the trial restarts from iteration 0"),
            std::string::npos)
      << log;
  expect_identical(records_of(straight, m, 0, 0), records_of(dir, m, 0, 0));
}

TEST(Study, ADamagedTrialFileIsSetAsideAndTheTrialRerun) {
  const Manifest m = tiny_manifest(2);
  const std::string straight = scratch("h5_straight"), dir = scratch("h5_bad");
  run_study(m, quiet(straight));
  run_study(m, quiet(dir));
  const std::string file = trial_path(dir, m.experiments[1].name, 1, ".h5");
  std::string bytes = read_file(file);
  bytes[bytes.size() / 3] ^= 0x04;
  write_file_atomically(file, bytes);
  const RunSummary s = run_study(m, quiet(dir));
  EXPECT_EQ(s.done, 1);
  EXPECT_EQ(s.skipped, 3);
  EXPECT_TRUE(s.results_written);
  const std::string log = read_file(dir + "/run.log");
  EXPECT_NE(
      log.find("warning: " + m.experiments[1].name + "/trial-001: " + file + ": checksum mismatch"),
      std::string::npos)
      << log;
  EXPECT_NE(log.find("set aside as " + file + ".bad, the trial runs again"), std::string::npos)
      << log;
  EXPECT_EQ(read_file(file + ".bad"), bytes);  // nothing finished is lost
  expect_same_trials(straight, dir, m);
}

TEST(Study, AFailingTrialIsIsolated) {
  const Manifest m = tiny_manifest();
  const std::string dir = scratch("failing");
  RunOptions failing = quiet(dir, 2);
  failing.after_learning = [](const std::string& experiment, int trial, std::int64_t iteration) {
    if (experiment == "task_space-egocentric" && trial == 1 && iteration >= 2000) {
      throw std::runtime_error("injected failure at iteration " + std::to_string(iteration));
    }
  };
  const RunSummary s = run_study(m, failing);
  EXPECT_EQ(s.done, 3);
  ASSERT_EQ(s.failed.size(), 1u);
  EXPECT_EQ(s.failed[0].first, "task_space-egocentric/trial-001");
  EXPECT_NE(s.failed[0].second.find("injected failure"), std::string::npos);
  EXPECT_FALSE(s.results_written);
  const TrialView failed = study_status(dir, m)[3];
  EXPECT_EQ(failed.status.state, TrialState::kFailed);
  EXPECT_NE(failed.status.message.find("injected failure"), std::string::npos);
  // Rerunning finishes it (from its last checkpoint) and completes the study.
  const RunSummary again = run_study(m, quiet(dir, 2));
  EXPECT_EQ(again.done, 1);
  EXPECT_EQ(again.skipped, 3);
  EXPECT_TRUE(again.results_written);
}

TEST(Study, AChangedManifestIsRefusedUnlessRestarted) {
  const std::string dir = scratch("changed");
  run_study(tiny_manifest(1), quiet(dir));
  const Manifest other = tiny_manifest(1, 99);
  try {
    run_study(other, quiet(dir));
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seed: the study has 7, the manifest 99"),
              std::string::npos)
        << e.what();
  }
  RunOptions o = quiet(dir);
  o.restart = true;
  const RunSummary s = run_study(other, o);
  EXPECT_EQ(s.done, 2);
  EXPECT_EQ(load_study(dir).seed, 99u);
}

TEST(Study, BadSelectionsCreateNothing) {
  const std::string dir = scratch("selection");
  RunOptions o = quiet(dir);
  o.trials = {0, 2};
  EXPECT_THROW(run_study(tiny_manifest(2), o), InputError);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(Study, ALockedTrialRefusesASecondRun) {
  const std::string dir = scratch("locked");
  const Manifest m = tiny_manifest(1);
  const std::string lock_path = trial_path(dir, m.experiments[1].name, 0, ".lock");
  std::optional<FileLock> other = FileLock::try_acquire(lock_path);
  ASSERT_TRUE(other.has_value());
  try {
    run_study(m, quiet(dir));
    FAIL() << "ran";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is being run by process " + std::to_string(::getpid())),
              std::string::npos)
        << e.what();
  }
  other.reset();
  EXPECT_EQ(run_study(m, quiet(dir)).done, 2);
}

// The descriptors this process has open.
int open_descriptors() {
  int n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

// `trials` trials of a few milliseconds each (10 iterations of the 2-joint arm, one test task).
Manifest blink_manifest(int trials) {
  return parse_manifest(
      nlohmann::json{{"study", "blink"},
                     {"trials", trials},
                     {"base",
                      {{"iterations", 10},
                       {"record_interval", 10},
                       {"arm", "paper2dof"},
                       {"test", {{"interval", 10}, {"tasks", 1}, {"max_steps", 10}}},
                       {"xcsf", {{"max_population", 10}}}}}});
}

TEST(Study, ARunHoldsALockPerRunningTrialNotPerTrial) {
  const std::string dir = scratch("descriptors");
  const Manifest m = blink_manifest(120);
  const int before = open_descriptors();
  std::atomic<int> most{0};
  RunOptions o = quiet(dir, 2);
  o.after_learning = [&](const std::string&, int, std::int64_t) {
    const int n = open_descriptors();
    int seen = most.load();
    while (n > seen && !most.compare_exchange_weak(seen, n)) {
    }
  };
  const RunSummary s = run_study(m, o);
  EXPECT_EQ(s.done, 120);
  EXPECT_TRUE(s.results_written);
  // The run's claim, run.log, a lock per running trial (2) and what the other worker has open
  // for a moment (a file being written, its directory): never one per trial.
  EXPECT_GT(most.load(), before);
  EXPECT_LE(most.load() - before, 8) << "descriptors open while trials ran";
  EXPECT_EQ(open_descriptors(), before) << "descriptors left open by the run";
}

TEST(Study, ATrialClaimedByALiveRunRefusesASecondRunOrIsLeftToIt) {
  const std::string dir = scratch("claimed");
  const Manifest m = tiny_manifest(2);
  const std::string& first = m.experiments[0].name;
  // Another live run claims trial 1 of the first experiment, and runs none yet (an OFD lock
  // taken by this process through another descriptor conflicts as another process's would).
  RunClaim other = RunClaim::make(dir, {{first, 1}});
  try {
    run_study(m, quiet(dir));
    FAIL() << "ran";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("is being run by process " + std::to_string(::getpid()) +
                                         " on " + host_name() + " (trial " + first +
                                         "/trial-001 is locked)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(trial_path(dir, first, 0, ".h5"))) << "refused before anything ran";
  RunOptions o = quiet(dir);
  o.skip_running = true;
  const RunSummary s = run_study(m, o);
  EXPECT_EQ(s.done, 3);
  ASSERT_EQ(s.left_running.size(), 1u);
  EXPECT_EQ(s.left_running[0].rfind(first + "/trial-001 (process ", 0), 0u) << s.left_running[0];
  EXPECT_FALSE(fs::exists(trial_path(dir, first, 1, ".h5")));
  EXPECT_EQ(live_claims(dir, false).size(), 1u) << "the run's own claim ended with it";
  EXPECT_THROW(claim_study(m, dir, true), std::runtime_error) << "no restart under a live claim";
  other.release();
  EXPECT_TRUE(live_claims(dir, false).empty());
  EXPECT_EQ(run_study(m, quiet(dir)).done, 1);
}

TEST(Study, TheClaimOfARunThatDiedIsIgnoredAndRemoved) {
  const std::string dir = scratch("dead_claim");
  const Manifest m = tiny_manifest(1);
  // What a killed run leaves: its claim file, which no process holds any more.
  const std::string dead = dir + "/runs/elsewhere-1-1.lock";
  fs::create_directories(dir + "/runs");
  std::ofstream(dead) << "1 elsewhere\n{\"claims\": {\"" << m.experiments[0].name
                      << "\": [[0, 0]]}}\n";
  EXPECT_TRUE(live_claims(dir, false).empty());
  EXPECT_EQ(run_study(m, quiet(dir)).done, 2);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::is_empty(dir + "/runs"));
}

TEST(Study, PartialSelectionsLeaveResultsToTheLastRun) {
  const std::string dir = scratch("partial");
  const Manifest m = tiny_manifest(2);
  RunOptions o = quiet(dir);
  o.trials = {1};
  const RunSummary first = run_study(m, o);
  EXPECT_EQ(first.done, 2);
  EXPECT_FALSE(first.results_written);
  EXPECT_EQ(first.missing.size(), 2u);
  o.trials = {0};
  const RunSummary second = run_study(m, o);
  EXPECT_TRUE(second.results_written);
}

}  // namespace
}  // namespace xcsfarm::engine
