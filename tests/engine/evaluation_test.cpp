#include "engine/evaluation.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "arm/arm_json.hpp"
#include "arm/kinematics.hpp"
#include "core/errors.hpp"
#include "engine/trial.hpp"

namespace xcsfarm::engine {
namespace {

TEST(TestTasks, StartInTheInnerRangeAndNeedAMovement) {
  const arm::ArmModel model(arm::paper7_spec());
  TestOptions options;
  options.tasks = 500;
  Rng rng(3);
  const auto tasks = make_test_tasks(model, options, rng);
  ASSERT_EQ(tasks.size(), 500u);
  for (const auto& t : tasks) {
    const arm::JointVector x = model.normalise(t.start);
    EXPECT_TRUE((x.array() >= 0.1).all() && (x.array() <= 0.9).all());
    EXPECT_GE((arm::end_effector(model, t.start) - t.goal_cartesian).norm(), 0.05);
  }
  Rng again(3);
  const auto same = make_test_tasks(model, options, again);
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    EXPECT_EQ(tasks[i].start, same[i].start);
    EXPECT_EQ(tasks[i].goal_cartesian, same[i].goal_cartesian);
  }
}

// The oracle (the arm's own Jacobian) reaches at least 99 % of 200 tasks in both spaces: the
// ceiling of the controller and the protocol.
TEST(OfflineTest, OracleReachesNearlyEveryTask) {
  for (const arm::TaskSpace space : {arm::TaskSpace::kCartesian, arm::TaskSpace::kEgocentric}) {
    TrialConfig config;
    config.learner = LearnerKind::kOracle;
    config.task_space = space;
    config.test.tasks = 200;
    Trial trial(config);
    const TestPoint point = trial.test();
    EXPECT_GE(point.result.reach_share, 0.99) << arm::task_space_name(space);
    EXPECT_GT(point.result.path_efficiency, 0.9) << arm::task_space_name(space);
    EXPECT_LE(point.result.path_efficiency, 1.0);
  }
}

// A learner that looks at every posture afresh: a new workspace of the inner learner per look,
// so that nothing carries over from the previous posture (for XCSF, a full matching pass).
class LookingAfresh : public KinematicsLearner {
 public:
  explicit LookingAfresh(const KinematicsLearner& inner) : inner_(inner) {}

  struct Workspace : LearnerWorkspace {
    static constexpr char kTag = 0;
    static constexpr const void* kKind = &kTag;
    Workspace() : LearnerWorkspace(kKind) {}
    std::unique_ptr<LearnerWorkspace> inner;
  };
  std::unique_ptr<LearnerWorkspace> make_workspace() const override {
    return std::make_unique<Workspace>();
  }
  void look_at(const arm::JointVector& q, LearnerWorkspace& ws) const override {
    Workspace& w = workspace_as<Workspace>(ws);
    w.inner = inner_.make_workspace();
    inner_.look_at(q, *w.inner);
  }
  void models(const LearnerWorkspace& ws, LocalModelSet& out) const override {
    inner_.models(*workspace_as<Workspace>(ws).inner, out);
  }
  Eigen::Vector3d predict(const LearnerWorkspace& ws,
                          const arm::JointVector& q_dot) const override {
    return inner_.predict(*workspace_as<Workspace>(ws).inner, q_dot);
  }
  bool learn(LearnerWorkspace&, const arm::JointVector&, const Eigen::Vector3d&, Rng&) override {
    return false;
  }
  LearnerStatistics statistics() const override { return inner_.statistics(); }
  std::string save() const override { return inner_.save(); }

 private:
  const KinematicsLearner& inner_;
};

// XCSF matches incrementally along the test's movements: the test gives the same
// result as with a full matching pass at every step, in both spaces, before and during
// condensation (where the controller may fall back to the closest set).
TEST(OfflineTest, IncrementalMatchingChangesNothing) {
  for (const arm::TaskSpace space : {arm::TaskSpace::kCartesian, arm::TaskSpace::kEgocentric}) {
    TrialConfig config;
    config.task_space = space;
    config.xcsf.max_population = 500;
    config.iterations = 12'000;
    config.xcsf.condensation_start = 0.5;
    config.test.interval = 6'000;
    config.test.tasks = 60;
    Trial trial(config);
    for (int phase = 0; phase < 2; ++phase) {
      trial.learn(6'000);
      ASSERT_EQ(trial.learner().report()["condensing"], phase == 1);
      const arm::Controller controller(trial.model(), config.controller);
      const arm::SecondaryTask centre =
          arm::SecondaryTask::centre(trial.model(), config.null_space_gain);
      const EvaluationContext context{{trial.model(), space, controller},
                                      centre,
                                      config.noise,
                                      config.test,
                                      trial.model().length()};
      Rng task_rng(4);
      const std::vector<ReachingTask> tasks = make_test_tasks(trial.model(), config.test, task_rng);
      const TestResult a = run_offline_test(context, trial.learner(), tasks, config.seed);
      const TestResult b =
          run_offline_test(context, LookingAfresh(trial.learner()), tasks, config.seed);
      EXPECT_EQ(a.reached, b.reached);
      EXPECT_EQ(a.path_efficiency, b.path_efficiency);
      EXPECT_EQ(a.path_efficiency_all, b.path_efficiency_all);
      EXPECT_EQ(a.mean_steps, b.mean_steps);
      EXPECT_GT(a.reached, 0);
      EXPECT_LT(a.reached, a.tasks) << "a learner that fails some tasks tests more steps";
    }
  }
}

// Everything a test may do faster must leave its result as the plain serial test's: the constant
// models and the controller's analysis of them (TestConstants), the tracker's compact copy, and the
// tasks spread over threads. Compared with a learner that copies its models and matches afresh at
// every step, serially, task by task, on populations of several ages (one condensing, one noisy),
// three arms, both spaces, and 0 to 60 tasks on 1 to 8 threads.
TEST(OfflineTest, ConstantsAndThreadsGiveTheSerialTestBitForBit) {
  struct Case {
    const char* arm;
    arm::TaskSpace space;
    std::int64_t learnt;
    bool condensing;
    bool noise;
  };
  const Case cases[] = {
      {"paper7", arm::TaskSpace::kCartesian, 3'000, false, false},
      {"paper7", arm::TaskSpace::kEgocentric, 12'000, false, true},
      {"paper7", arm::TaskSpace::kCartesian, 12'000, true, false},
      {"paper3dof", arm::TaskSpace::kCartesian, 8'000, false, true},
      {"paper2dof", arm::TaskSpace::kEgocentric, 8'000, false, false},
  };
  int compared = 0;
  for (const Case& c : cases) {
    TrialConfig config;
    config.arm = arm::builtin_arm(c.arm);
    config.task_space = c.space;
    config.xcsf.max_population = 400;
    config.iterations = c.learnt;
    if (c.condensing) config.xcsf.condensation_start = 0.5;
    config.test.interval = c.learnt;
    config.test.tasks = 60;
    config.test.noise = c.noise;
    Trial trial(config);
    trial.learn(c.learnt);
    const arm::Controller controller(trial.model(), config.controller);
    const arm::SecondaryTask centre =
        arm::SecondaryTask::centre(trial.model(), config.null_space_gain);
    const EvaluationContext context{{trial.model(), c.space, controller},
                                    centre,
                                    config.noise,
                                    config.test,
                                    trial.model().length()};
    Rng task_rng(5);
    const std::vector<ReachingTask> all = make_test_tasks(trial.model(), config.test, task_rng);
    for (const std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{7}, all.size()}) {
      const std::vector<ReachingTask> tasks(all.begin(), all.begin() + count);
      std::vector<TaskOutcome> expected_outcomes;
      const TestResult expected = run_offline_test(context, LookingAfresh(trial.learner()), tasks,
                                                   config.seed, &expected_outcomes);
      for (const int threads : {1, 2, 3, 8}) {
        std::vector<TaskOutcome> outcomes;
        TestResult got;
        with_test_threads(threads, [&] {
          got = run_offline_test(context, trial.learner(), tasks, config.seed, &outcomes, threads);
        });
        const std::string what = std::string(c.arm) + " tasks " + std::to_string(count) +
                                 " threads " + std::to_string(threads);
        EXPECT_EQ(got.reached, expected.reached) << what;
        EXPECT_EQ(got.reach_share, expected.reach_share) << what;
        EXPECT_EQ(got.path_efficiency, expected.path_efficiency) << what;
        EXPECT_EQ(got.path_efficiency_all, expected.path_efficiency_all) << what;
        EXPECT_EQ(got.mean_steps, expected.mean_steps) << what;
        ASSERT_EQ(outcomes.size(), expected_outcomes.size()) << what;
        for (std::size_t i = 0; i < outcomes.size(); ++i) {
          EXPECT_EQ(outcomes[i].reached, expected_outcomes[i].reached) << what << " task " << i;
          EXPECT_EQ(outcomes[i].steps, expected_outcomes[i].steps) << what << " task " << i;
          EXPECT_EQ(outcomes[i].efficiency, expected_outcomes[i].efficiency) << what;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 5 * 4 * 4);
}

// A learner's constant models are its models while it does not change: models() refers to them
// (keys) with the activities of its copies, and ignores them once the learner has learnt again.
TEST(OfflineTest, ConstantModelsAreTheModelsUntilTheLearnerChanges) {
  TrialConfig config;
  config.xcsf.max_population = 400;
  config.iterations = 100'000;
  config.test.interval = 100'000;
  Trial trial(config);
  trial.learn(5'000);
  const KinematicsLearner& learner = trial.learner();
  std::shared_ptr<const ModelTable> table = learner.constant_models();
  ASSERT_NE(table, nullptr);
  EXPECT_EQ(table->size(), learner.statistics().macro);
  const arm::ArmModel& model = trial.model();
  Rng rng(8);
  const std::vector<ReachingTask> tasks = make_test_tasks(model, config.test, rng);
  const auto compare = [&](bool keyed) {
    int models_seen = 0;
    for (std::size_t t = 0; t < 40; ++t) {
      const std::unique_ptr<LearnerWorkspace> ws = learner.make_workspace();
      learner.look_at(tasks[t].start, *ws);
      LocalModelSet by_key(3, model.dof()), copied(3, model.dof());
      by_key.use_table(table.get());
      learner.models(*ws, by_key);
      learner.models(*ws, copied);
      EXPECT_EQ(by_key.size(), copied.size());
      for (int i = 0; i < copied.size() && i < by_key.size(); ++i) {
        EXPECT_EQ(by_key.key(i) >= 0, keyed);
        EXPECT_EQ(copied.key(i), -1);
        EXPECT_EQ(by_key.activity(i), copied.activity(i));
        for (int e = 0; e < 3 * model.dof(); ++e) {
          EXPECT_EQ(by_key.jacobian_data(i)[e], copied.jacobian_data(i)[e]);
        }
        ++models_seen;
      }
    }
    EXPECT_GT(models_seen, 40);
  };
  compare(true);
  trial.learn(1);  // the table now holds the models of a learner that was
  compare(false);
  table = learner.constant_models();
  compare(true);
  // The oracle's model moves with the posture: nothing is constant.
  TrialConfig oracle = config;
  oracle.learner = LearnerKind::kOracle;
  EXPECT_EQ(Trial(oracle).learner().constant_models(), nullptr);
}

TEST(TestTasks, OptionsThatAllowNoTaskAreRefusedInsteadOfDrawnForever) {
  // Every goal within the success distance of its start: no task can be drawn (this used to loop
  // for ever, in the trial's constructor, where no stop request reaches).
  const arm::ArmModel model(arm::paper7_spec());
  for (const auto& [goal_offset, success_distance] : {std::pair{0.0, 0.05}, std::pair{0.1, 1.0}}) {
    TestOptions options;
    options.goal_offset = goal_offset;
    options.success_distance = success_distance;
    Rng rng(3);
    try {
      make_test_tasks(model, options, rng);
      ADD_FAILURE() << "drew tasks with goal_offset " << goal_offset;
    } catch (const InputError& e) {
      EXPECT_EQ(e.problems().at(0).where, "/test/goal_offset");
      EXPECT_NE(e.problems().at(0).rule.find("gives no reaching task in 100000 draws"),
                std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace xcsfarm::engine
