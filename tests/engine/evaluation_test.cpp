#include "engine/evaluation.hpp"

#include <gtest/gtest.h>

#include <utility>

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
