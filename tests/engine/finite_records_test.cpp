// Non-finite numbers never reach a trial file, results.h5 or a retest: a trial whose records hold
// one (a test point's or curve point's real column, the population's real columns, the
// movement's trace) fails naming it (require_finite_records(), Trial::records()), and a retest
// refuses a stored population that holds one, naming the file and the column.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "core/errors.hpp"
#include "engine/manifest.hpp"
#include "engine/results.hpp"
#include "engine/retest.hpp"
#include "engine/study.hpp"
#include "engine/trial.hpp"
#include "engine/trial_file.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

nlohmann::json small_config() {
  return {{"iterations", 400},
          {"record_interval", 100},
          {"test", {{"interval", 200}, {"tasks", 5}, {"max_steps", 20}}},
          {"xcsf", {{"max_population", 40}}},
          {"movement", {{"enabled", true}, {"steps", 10}, {"switch_at", 5}}}};
}

TrialRecords small_records() {
  Trial trial(trial_config_from_json(small_config()));
  return trial.run();
}

std::string failure_of(const TrialRecords& records) {
  try {
    require_finite_records(records);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

FieldColumn& column(TrialRecords& records, const std::string& name) {
  for (FieldColumn& c : records.population.columns) {
    if (c.name == name) return c;
  }
  throw std::logic_error("no column " + name);
}

TEST(FiniteRecords, ATrialsRecordsAreFiniteAndEachNonFiniteNumberIsNamed) {
  const TrialRecords good = small_records();
  ASSERT_GT(good.population.count, 1);
  EXPECT_EQ(failure_of(good), "");
  {
    TrialRecords r = good;
    // The Jacobians are 3 x 7 per field: entry 9 of field 1.
    column(r, "jacobians").reals[21 + 9] = kNaN;
    EXPECT_NE(failure_of(r).find("/population/jacobians: field 1, entry 9 is nan"),
              std::string::npos)
        << failure_of(r);
  }
  {
    TrialRecords r = good;
    column(r, "error").reals[0] = kInf;
    EXPECT_NE(failure_of(r).find("/population/error: field 0 is inf"), std::string::npos)
        << failure_of(r);
  }
  {
    TrialRecords r = good;
    r.tests[1].result.reach_share = kNaN;
    EXPECT_NE(failure_of(r).find("/tests/reach: point 1 (iteration 400) is nan"), std::string::npos)
        << failure_of(r);
  }
  {
    TrialRecords r = good;
    r.tests[0].result.path_efficiency = -kInf;
    EXPECT_NE(failure_of(r).find("/tests/path_efficiency: point 0 (iteration 200) is -inf"),
              std::string::npos)
        << failure_of(r);
  }
  {
    TrialRecords r = good;
    r.curve[3].mean_error = kNaN;
    EXPECT_NE(failure_of(r).find("/curve/mean_error: point 3 (iteration 400) is nan"),
              std::string::npos)
        << failure_of(r);
  }
  {
    TrialRecords r = good;
    r.movement.cartesian(4, 2) = kInf;
    EXPECT_NE(failure_of(r).find("/movement/cartesian: step 4, column 2 is inf"), std::string::npos)
        << failure_of(r);
  }
  {
    TrialRecords r = good;
    r.movement.distance[9] = kNaN;
    EXPECT_NE(failure_of(r).find("/movement/distance: step 9 is nan"), std::string::npos)
        << failure_of(r);
  }
}

// A test that reaches no task records a path efficiency and mean steps of 0, not NaN: the check
// refuses nothing a trial records legitimately.
TEST(FiniteRecords, ATestThatReachesNothingIsFinite) {
  nlohmann::json config = small_config();
  config["test"]["max_steps"] = 1;
  Trial trial(trial_config_from_json(config));
  const TrialRecords records = trial.run();
  bool none_reached = false;
  for (const TestPoint& p : records.tests) {
    if (p.result.reached > 0) continue;
    none_reached = true;
    EXPECT_EQ(p.result.path_efficiency, 0.0);
    EXPECT_EQ(p.result.mean_steps, 0.0);
  }
  EXPECT_TRUE(none_reached);
  EXPECT_EQ(failure_of(records), "");
}

// A learner whose numbers leave the doubles (an RLS gain of 1e300 overflows at its first update)
// fails its trial, naming the number, and leaves no trial file: results.h5 is not written.
TEST(FiniteRecords, ATrialWhoseNumbersAreNotFiniteFailsAndIsNotRecorded) {
  nlohmann::json config = small_config();
  config["xcsf"]["rls_init"] = 1e300;
  const Manifest manifest =
      parse_manifest({{"study", "not_finite"}, {"trials", 1}, {"base", config}});
  RunOptions run;
  run.out_dir = testing::scratch_dir("finite_records", "study", false);
  run.jobs = 1;
  run.quiet = true;
  const RunSummary summary = run_study(manifest, run);
  EXPECT_EQ(summary.done, 0);
  ASSERT_EQ(summary.failed.size(), 1u);
  EXPECT_NE(summary.failed.front().second.find("the trial's records are not finite: /"),
            std::string::npos)
      << summary.failed.front().second;
  EXPECT_FALSE(fs::exists(trial_path(run.out_dir, manifest.experiments.front().name, 0, ".h5")));
  EXPECT_FALSE(summary.results_written);
  EXPECT_FALSE(fs::exists(run.out_dir + "/results.h5"));
}

// A trial file whose population was changed to hold NaN Jacobians, written whole again (its seal
// and checksums are those of a genuine file), and the results.h5 merged from it: a retest
// refuses both, naming the file and the column, before it tests anything.
TEST(FiniteRecords, ARetestRefusesAPopulationThatIsNotFinite) {
  const Manifest manifest =
      parse_manifest({{"study", "tampered"}, {"trials", 1}, {"base", small_config()}});
  RunOptions run;
  run.out_dir = testing::scratch_dir("finite_records", "tampered", false);
  run.jobs = 1;
  run.quiet = true;
  ASSERT_TRUE(run_study(manifest, run).results_written);
  const Experiment& e = manifest.experiments.front();
  const std::string path = trial_path(run.out_dir, e.name, 0, ".h5");
  // The genuine files are retested.
  EXPECT_NO_THROW(read_retest_source(path));
  EXPECT_NO_THROW(read_retest_source(run.out_dir + "/results.h5"));
  TrialRecords records = read_trial_file(path, e).records;
  column(records, "jacobians").reals[5] = kNaN;
  fs::remove(path);
  write_trial_file(path, manifest, e, 0, records);
  try {
    read_retest_source(path);
    ADD_FAILURE() << "a population with NaN Jacobians was read for a retest";
  } catch (const InputError& error) {
    ASSERT_EQ(error.problems().size(), 1u);
    EXPECT_EQ(error.problems()[0].where, path + ": /population/jacobians");
    EXPECT_NE(error.problems()[0].rule.find("non-finite value (nan, field 0, entry 5)"),
              std::string::npos)
        << error.problems()[0].rule;
  }
  const std::string results = run.out_dir + "/results.h5";
  write_results(run.out_dir, manifest, results);
  try {
    read_retest_source(results);
    ADD_FAILURE() << "a results file with NaN Jacobians was read for a retest";
  } catch (const InputError& error) {
    ASSERT_EQ(error.problems().size(), 1u);
    EXPECT_EQ(error.problems()[0].where,
              results + ": /experiments/" + e.name + "/populations/trial-000/jacobians");
  }
}

}  // namespace
}  // namespace xcsfarm::engine
