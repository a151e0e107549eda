// `xcsf-arm retest` (engine/retest.hpp): with the trials' own configuration it gives their final
// test points and movements bit for bit, from a study's results.h5 and from a trial file, also
// one written by the previous release; whatever the number of jobs; changes apply, bad changes are
// refused by JSON pointer; the written file has the results layout and the source's provenance.

#include "engine/retest.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/errors.hpp"
#include "engine/hdf5.hpp"
#include "engine/results.hpp"
#include "engine/study.hpp"
#include "engine/trial_file.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

const std::string kFixture = std::string(XCSFARM_SOURCE_DIR) + "/tests/data/previous_release";

void expect_same_point(const TestPoint& a, const TestPoint& b) {
  EXPECT_EQ(a.iteration, b.iteration);
  EXPECT_EQ(a.result.tasks, b.result.tasks);
  EXPECT_EQ(a.result.reached, b.result.reached);
  EXPECT_EQ(a.result.reach_share, b.result.reach_share);
  EXPECT_EQ(a.result.path_efficiency, b.result.path_efficiency);
  EXPECT_EQ(a.result.path_efficiency_all, b.result.path_efficiency_all);
  EXPECT_EQ(a.result.mean_steps, b.result.mean_steps);
}

// A finished study of three experiments (XCSF in both task spaces, one with the single
// movement and condensation, and the oracle), two trials each.
struct Study {
  Manifest manifest;
  std::string dir;
};

const Study& study() {
  static const Study s = [] {
    Study out;
    out.manifest = parse_manifest(
        nlohmann::json{{"study", "retest"},
                       {"seed", 5},
                       {"trials", 2},
                       {"base",
                        {{"iterations", 2000},
                         {"record_interval", 500},
                         {"test", {{"interval", 1000}, {"tasks", 25}}},
                         {"xcsf", {{"max_population", 120}, {"condensation_start", 0.75}}}}},
                       {"experiments",
                        {{{"name", "cartesian"}},
                         {{"name", "egocentric"},
                          {"config",
                           {{"task_space", "egocentric"},
                            {"movement", {{"enabled", true}, {"steps", 80}, {"switch_at", 40}}}}}},
                         {{"name", "oracle"}, {"config", {{"learner", "oracle"}}}}}}});
    out.dir = testing::scratch_dir("retest", "study");
    RunOptions o;
    o.out_dir = out.dir;
    o.jobs = 2;
    o.quiet = true;
    if (!run_study(out.manifest, o).results_written) throw std::runtime_error("study failed");
    return out;
  }();
  return s;
}

TrialRecords stored(const Study& s, int experiment, int trial) {
  const Experiment& e = s.manifest.experiments[static_cast<std::size_t>(experiment)];
  return read_trial_file(trial_result_path(s.dir, e.name, trial), e).records;
}

int experiment_index(const Study& s, const std::string& name) {
  for (std::size_t k = 0; k < s.manifest.experiments.size(); ++k) {
    if (s.manifest.experiments[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

TEST(Retest, ReproducesEveryFinalTestPointAndMovementOfAResultsFile) {
  const Study& s = study();
  const RetestSource source = read_retest_source(s.dir + "/results.h5");
  EXPECT_EQ(source.format, "xcsf-arm results");
  EXPECT_EQ(source.trials, 2);
  for (const int jobs : {1, 2}) {
    RetestOptions o;
    o.jobs = jobs;
    const RetestResult r = retest(source, o);
    ASSERT_EQ(r.trials.size(), 6u);
    for (const RetestedTrial& t : r.trials) {
      SCOPED_TRACE(t.experiment + " trial " + std::to_string(t.trial) + ", jobs " +
                   std::to_string(jobs));
      const TrialRecords own = stored(s, experiment_index(s, t.experiment), t.trial);
      expect_same_point(t.test, own.tests.back());
      EXPECT_EQ(t.stored_reach, own.tests.back().result.reach_share);
      EXPECT_EQ(t.movement.q, own.movement.q);
      EXPECT_EQ(t.movement.distance, own.movement.distance);
      EXPECT_EQ(t.movement.reached_at, own.movement.reached_at);
    }
  }
}

TEST(Retest, ReproducesTheFinalTestPointOfATrialFile) {
  const Study& s = study();
  const std::string path = trial_result_path(s.dir, "cartesian", 1);
  const RetestSource source = read_retest_source(path);
  EXPECT_EQ(source.format, "xcsf-arm trial");
  ASSERT_EQ(source.trials, 2);
  ASSERT_FALSE(source.experiments.at(0).trials.at(0).has_value());
  const RetestResult r = retest(source, {});
  ASSERT_EQ(r.trials.size(), 1u);
  EXPECT_EQ(r.trials[0].trial, 1);
  expect_same_point(r.trials[0].test, stored(s, 0, 1).tests.back());
}

// The previous release's trial files lack the options whose defaults changed since: they are
// tested with the semantics they were learnt with (a population read under this engine's
// rotation order would not even load: its shapes would not follow from its angles).
TEST(Retest, ReproducesATrialFileOfThePreviousRelease) {
  for (const char* experiment : {"cartesian", "egocentric"}) {
    SCOPED_TRACE(experiment);
    const std::string path =
        kFixture + "/study/trials/" + std::string(experiment) + "/trial-000.h5";
    const RetestSource source = read_retest_source(path);
    const RetestResult r = retest(source, {});
    ASSERT_EQ(r.trials.size(), 1u);
    const Manifest m = load_study(kFixture + "/study");
    const Experiment& e = m.experiments[experiment == std::string("cartesian") ? 0 : 1];
    const TrialFile f = read_trial_file(path, e);
    expect_same_point(r.trials[0].test, f.records.tests.back());
    EXPECT_EQ(r.manifest.experiments[0].config.xcsf.rotation_order,
              learners::RotationOrder::kAscending);
  }
}

TEST(Retest, AppliesTheChangesToEveryTrial) {
  const Study& s = study();
  const RetestSource source = read_retest_source(s.dir + "/results.h5");
  RetestOptions o;
  o.changes = {{"test", {{"tasks", 40}, {"goal_offset", 0.05}}},
               {"movement", {{"enabled", false}}}};
  const RetestResult r = retest(source, o);
  for (const RetestedTrial& t : r.trials) {
    EXPECT_EQ(t.test.result.tasks, 40);
    EXPECT_EQ(t.test.iteration, 2000);
    EXPECT_EQ(t.movement.q.rows(), 0);
  }
  for (const Experiment& e : r.manifest.experiments) {
    EXPECT_EQ(e.config.test.goal_offset, 0.05);
    EXPECT_EQ(e.resolved["test"]["goal_offset"], 0.05);
  }
}

TEST(Retest, RefusesChangesToWhatWasLearntOrInvalidValuesByPointer) {
  const std::string dir = testing::scratch_dir("retest", "changes");
  const std::string learnt = dir + "/learnt.json", invalid = dir + "/invalid.json";
  std::ofstream(learnt) << R"({"iterations": 10, "xcsf": {"eps0": 1}, "test": {}})";
  std::ofstream(invalid) << R"({"test": {"goal_offset": -1}})";
  try {
    read_retest_changes(learnt);
    FAIL();
  } catch (const InputError& e) {
    ASSERT_EQ(e.problems().size(), 2u);
    EXPECT_EQ(e.problems()[0].where, learnt + ": /iterations");
    EXPECT_EQ(e.problems()[1].where, learnt + ": /xcsf");
  }
  RetestOptions o;
  o.changes = read_retest_changes(invalid);
  o.changes_source = invalid;
  try {
    retest(read_retest_source(study().dir + "/results.h5"), o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.problems().at(0).where, invalid + ": /test/goal_offset");
  }
}

TEST(Retest, WritesAResultsFileWithTheSourcesProvenance) {
  const Study& s = study();
  const std::string source_path = s.dir + "/results.h5";
  const RetestSource source = read_retest_source(source_path);
  RetestOptions o;
  o.changes = {{"test", {{"success_distance", 0.07}}}};
  const RetestResult r = retest(source, o);
  const std::string out = testing::scratch_dir("retest", "out") + "/retest.h5";
  write_retest_results(out, source, o, r);
  EXPECT_TRUE(results_complete(out));
  // It reads back as a source itself: one test point per trial, the populations kept.
  const RetestSource again = read_retest_source(out);
  ASSERT_EQ(again.experiments.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    for (int t = 0; t < 2; ++t) {
      ASSERT_TRUE(again.experiments[k].trials[t].has_value());
      EXPECT_EQ(again.experiments[k].trials[t]->population,
                source.experiments[k].trials[t]->population);
    }
  }
  EXPECT_EQ(again.experiments[0].trials[1]->reach, r.trials[1].test.result.reach_share);
  h5::Context ctx{out, true};
  const h5::Handle file = h5::open_for_reading(ctx, "xcsf-arm results", kResultsSchemaVersion);
  const h5::Group root = h5::Group::root(file.get(), ctx);
  EXPECT_EQ(h5::read_string_attribute(root.object(), "retest_source"), source_path);
  EXPECT_EQ(h5::read_string_attribute(root.object(), "retest_changes"), o.changes.dump());
  EXPECT_EQ(h5::read_string_attribute(root.object(), "study"), "retest");
}

// Every task's outcome adds up to the test point; the oracle's model is the true Jacobian, so its
// error is 0 at every start posture; XCSF's is positive where it has a model.
TEST(Retest, RecordsEveryTaskAndTheModelsErrorAtItsStart) {
  const Study& s = study();
  RetestOptions o;
  o.tasks = true;
  const RetestResult r = retest(read_retest_source(s.dir + "/results.h5"), o);
  for (const RetestedTrial& t : r.trials) {
    SCOPED_TRACE(t.experiment + " trial " + std::to_string(t.trial));
    ASSERT_EQ(static_cast<int>(t.tasks.size()), t.test.result.tasks);
    int reached = 0;
    double efficiency = 0.0;
    for (const RetestTask& task : t.tasks) {
      reached += task.outcome.reached ? 1 : 0;
      efficiency += task.outcome.efficiency;
      EXPECT_EQ(task.start.size(), 7);
      EXPECT_GE(task.start.minCoeff(), 0.1 - 1e-12);  // inside the inner 80 % of each range
      EXPECT_LE(task.start.maxCoeff(), 0.9 + 1e-12);
      if (t.experiment == "oracle") {
        EXPECT_EQ(task.models, 1);
        EXPECT_EQ(task.jacobian_error, 0.0);
      } else if (task.models > 0) {
        EXPECT_GT(task.jacobian_error, 0.0);
      } else {
        EXPECT_TRUE(std::isnan(task.jacobian_error));
      }
    }
    EXPECT_EQ(reached, t.test.result.reached);
    EXPECT_EQ(efficiency / t.test.result.tasks, t.test.result.path_efficiency_all);
    // Recording the tasks changes no test point.
    expect_same_point(t.test, stored(s, experiment_index(s, t.experiment), t.trial).tests.back());
  }
  const std::string csv = testing::scratch_dir("retest", "tasks") + "/tasks.csv";
  write_retest_tasks(csv, r);
  std::ifstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header,
            "experiment,trial,task,reached,steps,path_efficiency,models,jacobian_error,x1,x2,x3,"
            "x4,x5,x6,x7");
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 6 * 25);
}

}  // namespace
}  // namespace xcsfarm::engine
