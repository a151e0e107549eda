#include "engine/trial_config.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "engine/trial_memory.hpp"
#include "tests/support/input_problems.hpp"

namespace xcsfarm::engine {
namespace {

using testing::describe;
using testing::names;

std::vector<InputProblem> config_problems(const std::string& text) {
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
  const auto p = config_problems(R"({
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
  EXPECT_TRUE(names(config_problems(R"({"iterations": 12345})"), "/iterations", "multiple of"));
  // A learning curve whose last record_interval would not end at the last iteration.
  EXPECT_TRUE(names(config_problems(R"({"iterations": 30000, "record_interval": 20000})"),
                    "/record_interval", "must divide /iterations (30000)"));
  EXPECT_TRUE(names(config_problems(R"({"arm": "paper2dof", "movement": {"enabled": true}})"),
                    "/movement/joint", "must name an active joint"));
  EXPECT_TRUE(names(config_problems(R"({"movement": {"enabled": true, "start": [0, 0]}})"),
                    "/movement/start", "one angle per active joint"));
}

TEST(TrialConfig, IntegersAreRangeCheckedExactly) {
  // 2^63 is an unsigned JSON integer whose double equals INT64_MAX's: it used to pass and wrap.
  auto p = config_problems(R"({"test": {"interval": 9223372036854775808}})");
  EXPECT_TRUE(names(p, "/test/interval", "must be in [-9223372036854775808, 9223372036854775807]"))
      << describe(p);
  p = config_problems(R"({"record_interval": 9223372036854775808})");
  EXPECT_TRUE(
      names(p, "/record_interval", "must be in [-9223372036854775808, 9223372036854775807]"))
      << describe(p);
  // Beyond the int64 range the parser keeps a double, which rounds to -2^63.
  p = config_problems(R"({"record_interval": -9223372036854775809})");
  EXPECT_TRUE(names(p, "/record_interval", "representable range")) << describe(p);
  // 2^64 is parsed as a double; it used to be cast (undefined) to seed 0.
  for (const char* seed : {"18446744073709551616", "1.8446744073709552e19", "-1", "-1.0"}) {
    p = config_problems(std::string(R"({"seed": )") + seed + "}");
    EXPECT_TRUE(names(p, "/seed", "must be in [0, 18446744073709551615]")) << seed << describe(p);
  }
  EXPECT_TRUE(names(config_problems(R"({"seed": 2.5})"), "/seed", "must be an integer"));
  // The type's limits are read exactly: INT64_MAX is no int64 that wrapped, and is refused by the
  // range alone; UINT64_MAX is a seed.
  p = config_problems(R"({"test": {"interval": 9223372036854775807}})");
  EXPECT_TRUE(names(p, "/test/interval", "must be in [1, 1000000000000] (got 9223372036854775807)"))
      << describe(p);
  const TrialConfig c = trial_config_from_json(nlohmann::json::parse(
      R"({"iterations": 1000000000000, "test": {"interval": 1000000000000},
          "record_interval": 1000000000000, "seed": 18446744073709551615})"));
  EXPECT_EQ(c.test.interval, 1'000'000'000'000);
  EXPECT_EQ(c.record_interval, 1'000'000'000'000);
  EXPECT_EQ(c.seed, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(trial_config_from_json(nlohmann::json::parse(R"({"seed": 1.8e19})")).seed,
            18'000'000'000'000'000'000u);
}

TEST(TrialConfig, AnAbsurdMemoryNeedIsRefusedAtItsLargestPart) {
  // Each part of the estimate alone beyond 1 GiB, reported at the field that makes it.
  auto p = config_problems(R"({"iterations": 1000000000000, "record_interval": 1,
                           "test": {"interval": 1000000000000}})");
  EXPECT_TRUE(names(p, "/iterations", "must keep a trial within 1 GiB of memory")) << describe(p);
  EXPECT_TRUE(names(p, "/iterations", "1000000000000 curve points")) << describe(p);
  p = config_problems(R"({"iterations": 1000000000000, "record_interval": 1000000000000,
                      "test": {"interval": 1}})");
  EXPECT_TRUE(names(p, "/iterations", "1000000000000 test points")) << describe(p);
  p = config_problems(R"({"xcsf": {"max_population": 2147483647}})");
  EXPECT_TRUE(names(p, "/xcsf/max_population", "2147483647 receptive fields")) << describe(p);
  // The oracle's trial reserves room for max_population local models too.
  p = config_problems(R"({"learner": "oracle", "xcsf": {"max_population": 2147483647}})");
  EXPECT_TRUE(names(p, "/xcsf/max_population", "must keep a trial within 1 GiB")) << describe(p);
  // The paper's trial is far within the limit; so is the largest of each range alone.
  const TrialConfig paper = trial_config_from_json(nlohmann::json::object());
  EXPECT_LT(estimate_trial_memory(paper).total(), 64.0 * (1 << 20));
  EXPECT_TRUE(config_problems(R"({"test": {"tasks": 100000},
                              "movement": {"enabled": true, "steps": 100000}})")
                  .empty());
}

TEST(TrialConfig, AnInvalidArmFileIsReportedAtTheField) {
  // A file that exists but is no arm (a manifest): the field, then the file, then the pointer in
  // it.
  const auto p = config_problems(R"({"arm": "tests/schema/examples/valid/minimal.json"})");
  const std::string file =
      std::string(XCSFARM_SOURCE_DIR) + "/tests/schema/examples/valid/minimal.json";
  EXPECT_TRUE(names(p, "/arm", "arm file " + file + ": /joints: is required")) << describe(p);
  EXPECT_TRUE(names(p, "/arm", "arm file " + file + ": /study: unknown key")) << describe(p);
  for (const InputProblem& problem : p) EXPECT_EQ(problem.where, "/arm") << describe(p);
}

}  // namespace
}  // namespace xcsfarm::engine
