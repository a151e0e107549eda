#include "engine/offline_test.hpp"

#include <gtest/gtest.h>

#include "arm/kinematics.hpp"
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

}  // namespace
}  // namespace xcsfarm::engine
