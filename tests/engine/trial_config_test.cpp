#include "engine/trial_config.hpp"

#include <gtest/gtest.h>

#include "tests/support/input_problems.hpp"

namespace xcsfarm::engine {
namespace {

using testing::describe;
using testing::names;

std::vector<InputProblem> problems_of(const std::string& text) {
  return testing::problems_of(
      [&] { trial_config_from_json(nlohmann::json::parse(text), "", XCSFARM_SOURCE_DIR); });
}

TEST(TrialConfig, DefaultsAreThePapers) {
  const TrialConfig c = trial_config_from_json(nlohmann::json::object());
  EXPECT_EQ(c.iterations, 500'000);
  EXPECT_EQ(c.test.interval, 10'000);
  EXPECT_EQ(c.test.tasks, 1'000);
  EXPECT_DOUBLE_EQ(c.test.start_margin, 0.1);
  EXPECT_DOUBLE_EQ(c.test.success_distance, 0.05);
  EXPECT_EQ(c.arm.name, "paper7");
  EXPECT_EQ(c.task_space, arm::TaskSpace::kCartesian);
  EXPECT_EQ(c.learner, LearnerKind::kXcsf);
  EXPECT_DOUBLE_EQ(c.xcsf.condensation_start, 0.9);
  EXPECT_DOUBLE_EQ(c.noise.fraction, 0.05);
  EXPECT_DOUBLE_EQ(c.movement.angle, -1.4);
  EXPECT_EQ(c.movement.switch_at, 500);
}

TEST(TrialConfig, RoundTripsThroughItsResolvedForm) {
  const TrialConfig c = trial_config_from_json(nlohmann::json::parse(
      R"({"arm": "paper3dof", "task_space": "egocentric", "xcsf": {"max_population": 500},
          "iterations": 20000, "seed": 7, "movement": {"enabled": true, "joint": "q2"}})"));
  const nlohmann::json resolved = to_json(c);
  EXPECT_EQ(to_json(trial_config_from_json(resolved)), resolved);
  EXPECT_EQ(resolved["arm"]["name"], "paper3dof");
  EXPECT_EQ(resolved["xcsf"]["max_population"], 500);
}

TEST(TrialConfig, ArmFromAFileRelativeToTheBaseDirectory) {
  const TrialConfig c = trial_config_from_json(
      nlohmann::json::parse(R"({"arm": "configs/arms/paper2dof.json"})"), "", XCSFARM_SOURCE_DIR);
  EXPECT_EQ(c.arm.name, "paper2dof");
}

TEST(TrialConfig, BadFieldsAreNamedAllAtOnce) {
  const auto p = problems_of(R"({
      "task_space": "polar", "learner": "lwpr", "iterations": 12345, "seed": -1,
      "xcsf": {"beta": 2, "max_populaton": 10}, "noise": {"basis": "both"},
      "test": {"tasks": 0, "start_margin": 0.5}, "babbling": {"max_steps": 0},
      "arm": "nosuch.json", "bogus": 1})");
  EXPECT_TRUE(names(p, "/task_space", "one of cartesian, egocentric")) << describe(p);
  EXPECT_TRUE(names(p, "/learner", "one of xcsf, oracle")) << describe(p);
  EXPECT_TRUE(names(p, "/seed", "range")) << describe(p);
  EXPECT_TRUE(names(p, "/xcsf/beta", "")) << describe(p);
  EXPECT_TRUE(names(p, "/xcsf/max_populaton", "unknown key")) << describe(p);
  EXPECT_TRUE(names(p, "/noise/basis", "command_range, joint_range")) << describe(p);
  EXPECT_TRUE(names(p, "/test/tasks", "")) << describe(p);
  EXPECT_TRUE(names(p, "/test/start_margin", "[0, 0.5)")) << describe(p);
  EXPECT_TRUE(names(p, "/babbling/max_steps", "at least 1")) << describe(p);
  EXPECT_TRUE(names(p, "/arm", "nosuch.json")) << describe(p);
  EXPECT_TRUE(names(p, "/bogus", "unknown key")) << describe(p);
}

TEST(TrialConfig, CrossFieldRules) {
  EXPECT_TRUE(names(problems_of(R"({"iterations": 12345})"), "/iterations", "multiple of"));
  EXPECT_TRUE(names(problems_of(R"({"arm": "paper2dof", "movement": {"enabled": true}})"),
                    "/movement/joint", "no active joint"));
  EXPECT_TRUE(names(problems_of(R"({"movement": {"enabled": true, "start": [0, 0]}})"),
                    "/movement/start", "one angle per active joint"));
}

}  // namespace
}  // namespace xcsfarm::engine
