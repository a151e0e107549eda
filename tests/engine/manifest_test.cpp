#include "engine/manifest.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <set>

#include "arm/arm_json.hpp"
#include "tests/support/input_problems.hpp"

namespace xcsfarm::engine {
namespace {

using testing::describe;
using testing::names;

std::vector<InputProblem> problems_of(const std::string& text) {
  return testing::problems_of(
      [&] { parse_manifest(nlohmann::json::parse(text), XCSFARM_SOURCE_DIR); });
}

TEST(Manifest, DefaultsToOneExperimentOfTwentyTrials) {
  const Manifest m = parse_manifest(nlohmann::json::parse(R"({"study": "s"})"));
  EXPECT_EQ(m.trials, 20);
  EXPECT_EQ(m.seed, 1u);
  ASSERT_EQ(m.experiments.size(), 1u);
  EXPECT_EQ(m.experiments[0].name, "base");
  EXPECT_EQ(m.experiments[0].config.iterations, 500'000);
  EXPECT_EQ(m.experiments[0].hash.size(), 16u);
}

TEST(Manifest, OverridesMergeIntoTheBase) {
  const Manifest m = parse_manifest(nlohmann::json::parse(R"({
      "study": "s", "base": {"iterations": 20000, "xcsf": {"max_population": 500, "beta": 0.2}},
      "experiments": [{"name": "big", "config": {"xcsf": {"max_population": 2000}}},
                      {"name": "ego", "config": {"task_space": "egocentric"}}]})"));
  ASSERT_EQ(m.experiments.size(), 2u);
  EXPECT_EQ(m.experiments[0].config.xcsf.max_population, 2000);
  EXPECT_DOUBLE_EQ(m.experiments[0].config.xcsf.beta, 0.2);  // kept from the base
  EXPECT_EQ(m.experiments[0].config.iterations, 20000);
  EXPECT_EQ(m.experiments[1].config.task_space, arm::TaskSpace::kEgocentric);
  EXPECT_NE(m.experiments[0].hash, m.experiments[1].hash);
}

TEST(Manifest, SweepExpandsTheGrid) {
  const Manifest m = parse_manifest(nlohmann::json::parse(R"({
      "study": "grid",
      "sweep": {"/xcsf/max_population": [500, 2000], "/task_space": ["cartesian", "egocentric"]}})"));
  std::vector<std::string> got;
  for (const auto& e : m.experiments) got.push_back(e.name);
  // Paths in sorted order, the last one varying fastest.
  EXPECT_EQ(got, (std::vector<std::string>{"task_space-cartesian_max_population-500",
                                           "task_space-cartesian_max_population-2000",
                                           "task_space-egocentric_max_population-500",
                                           "task_space-egocentric_max_population-2000"}));
  EXPECT_EQ(m.experiments[3].config.xcsf.max_population, 2000);
  EXPECT_EQ(m.experiments[3].config.task_space, arm::TaskSpace::kEgocentric);
}

TEST(Manifest, SweepCrossesEveryExperiment) {
  const Manifest m = parse_manifest(nlohmann::json::parse(R"({
      "study": "s", "experiments": [{"name": "a"}, {"name": "b", "config": {"arm": "paper2dof"}}],
      "sweep": {"/task_space": ["cartesian", "egocentric"]}})"));
  ASSERT_EQ(m.experiments.size(), 4u);
  EXPECT_EQ(m.experiments[1].name, "a_task_space-egocentric");
  EXPECT_EQ(m.experiments[2].name, "b_task_space-cartesian");
  EXPECT_EQ(m.experiments[2].config.arm.name, "paper2dof");
}

TEST(Manifest, TrialSeedsAreDistinctAndStable) {
  const Manifest m = parse_manifest(
      nlohmann::json::parse(R"({"study": "s", "experiments": [{"name": "a"}, {"name": "b"}]})"));
  std::set<std::uint64_t> seeds;
  for (const auto& e : m.experiments) {
    for (int t = 0; t < 20; ++t) seeds.insert(trial_seed(m, e, t));
  }
  EXPECT_EQ(seeds.size(), 40u);
  // Reordering experiments keeps each one's seeds.
  const Manifest r = parse_manifest(
      nlohmann::json::parse(R"({"study": "s", "experiments": [{"name": "b"}, {"name": "a"}]})"));
  EXPECT_EQ(trial_seed(m, m.experiments[0], 3), trial_seed(r, r.experiments[1], 3));
}

TEST(Manifest, SharedSeedsPairTheExperimentsTrialByTrial) {
  const Manifest m = parse_manifest(nlohmann::json::parse(
      R"({"study": "s", "shared_seeds": true, "experiments": [{"name": "a"}, {"name": "b"}]})"));
  std::set<std::uint64_t> seeds;
  for (int t = 0; t < 20; ++t) {
    EXPECT_EQ(trial_seed(m, m.experiments[0], t), trial_seed(m, m.experiments[1], t));
    seeds.insert(trial_seed(m, m.experiments[0], t));
  }
  EXPECT_EQ(seeds.size(), 20u);
  const Manifest own = parse_manifest(
      nlohmann::json::parse(R"({"study": "s", "experiments": [{"name": "a"}, {"name": "b"}]})"));
  EXPECT_NE(trial_seed(own, own.experiments[0], 0), trial_seed(own, own.experiments[1], 0));
  EXPECT_THROW(parse_manifest(nlohmann::json::parse(R"({"study": "s", "shared_seeds": 1})")),
               InputError);
}

TEST(Manifest, EveryProblemIsNamedByItsPointer) {
  const auto p = problems_of(R"({
      "study": "../evil", "trials": 0, "seed": -3, "bogus": true,
      "base": {"iterations": 12345, "xcsf": {"chi": 1.5}, "seed": 4},
      "experiments": [
        {"name": "a/b", "config": {"xcsf": {"max_population": 0}}},
        {"name": "ok", "config": {"task_space": "polar"}},
        {"name": "ok"},
        {"config": {}}
      ],
      "sweep": {"/xcsf/nope": [1], "/test/tasks": [], "xcsf": [1], "/seed": [1, 2]}})");
  EXPECT_TRUE(names(p, "/study", "safe as a directory name")) << describe(p);
  EXPECT_TRUE(names(p, "/trials", "[1, 100000]")) << describe(p);
  EXPECT_TRUE(names(p, "/seed", "range")) << describe(p);
  EXPECT_TRUE(names(p, "/bogus", "unknown key")) << describe(p);
  EXPECT_TRUE(names(p, "/base/seed", "per trial")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/0/name", "safe as a file name")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/3/name", "required")) << describe(p);
  EXPECT_TRUE(names(p, "/sweep/~1xcsf~1nope", "names no parameter")) << describe(p);
  EXPECT_TRUE(names(p, "/sweep/~1test~1tasks", "non-empty array")) << describe(p);
  EXPECT_TRUE(names(p, "/sweep/xcsf", "JSON pointer")) << describe(p);
  EXPECT_TRUE(names(p, "/sweep/~1seed", "cannot sweep the seed")) << describe(p);
}

TEST(Manifest, ConfigurationProblemsPointIntoTheManifest) {
  const auto p = problems_of(R"({
      "study": "s", "base": {"iterations": 12345, "xcsf": {"chi": 1.5}},
      "experiments": [{"name": "a", "config": {"xcsf": {"max_population": 0}}},
                      {"name": "b", "config": {"task_space": "polar"}},
                      {"name": "a"}]})");
  EXPECT_TRUE(names(p, "/base/iterations", "multiple of")) << describe(p);
  EXPECT_TRUE(names(p, "/base/xcsf/chi", "")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/0/config/xcsf/max_population", "")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/1/config/task_space", "cartesian, egocentric")) << describe(p);
  // A swept value's problems, in the experiments it varies (which are valid on their own).
  const auto q = problems_of(R"({"study": "s", "sweep": {"/test/tasks": [10, 0]}})");
  EXPECT_TRUE(names(q, "/sweep/~1test~1tasks/1", "")) << describe(q);
}

TEST(Manifest, DuplicateExpandedNamesAreRefused) {
  const auto p = problems_of(R"({"study": "s", "base": {"iterations": 10000},
      "experiments": [{"name": "a"}, {"name": "a"}]})");
  EXPECT_TRUE(names(p, "/experiments/1/name", "already defines")) << describe(p);
}

TEST(Manifest, SeedIsRangeCheckedExactly) {
  // 2^64 is parsed as a double; it used to be accepted as seed 0.
  const auto p = problems_of(R"({"study": "s", "seed": 18446744073709551616})");
  EXPECT_TRUE(names(p, "/seed", "must be in [0, 18446744073709551615]")) << describe(p);
  const Manifest m =
      parse_manifest(nlohmann::json::parse(R"({"study": "s", "seed": 18446744073709551615})"));
  EXPECT_EQ(m.seed, std::numeric_limits<std::uint64_t>::max());
  const auto overflow =
      problems_of(R"({"study": "s", "base": {"test": {"interval": 9223372036854775808}}})");
  EXPECT_TRUE(names(overflow, "/base/test/interval", "must be in")) << describe(overflow);
  EXPECT_FALSE(names(overflow, "/base/iterations", "")) << describe(overflow);
}

TEST(Manifest, AnInvalidArmFileIsReportedAtTheManifestsField) {
  const auto p =
      problems_of(R"({"study": "s", "base": {"arm": "tests/schema/examples/valid/minimal.json"},
      "experiments": [{"name": "a"},
                      {"name": "b", "config": {"arm": "tests/schema/examples/valid/minimal.json"}}]})");
  EXPECT_TRUE(names(p, "/base/arm", "valid/minimal.json: /joints: is required")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/1/config/arm", "valid/minimal.json: /joints: is required"))
      << describe(p);
  for (const InputProblem& problem : p) EXPECT_EQ(problem.where.find(".json"), std::string::npos);
}

TEST(Manifest, AnOverridesArmPatchIsReportedUnderTheOverride) {
  // The base's arm is the built-in default, so the patch is the whole arm and lacks joints.
  const auto p = problems_of(R"({"study": "s",
      "experiments": [{"name": "a", "config": {"arm": {"velocity_limit": 0.02}}}]})");
  EXPECT_TRUE(names(p, "/experiments/0/config/arm/joints", "is required")) << describe(p);
  for (const InputProblem& problem : p) EXPECT_NE(problem.where.rfind("/base", 0), 0u);
  // Onto a base arm given by name, too; but the base's own fields stay the base's.
  const auto q = problems_of(R"({"study": "s", "base": {"arm": "paper7", "xcsf": {"chi": 1.5}},
      "experiments": [{"name": "a", "config": {"arm": {"name": "x"}, "xcsf": {"beta": 0.2}}}]})");
  EXPECT_TRUE(names(q, "/experiments/0/config/arm/joints", "is required")) << describe(q);
  EXPECT_TRUE(names(q, "/base/xcsf/chi", "")) << describe(q);
}

TEST(Manifest, SweepReachesIntoBuiltInAndDefaultArms) {
  // A sweep value replaces a value of the resolved configuration, where the arm is inline.
  for (const char* base : {R"({"arm": "paper2dof"})", R"({"arm": "paper7"})", "{}"}) {
    const Manifest m = parse_manifest(
        nlohmann::json::parse(std::string(R"({"study": "s", "base": )") + base +
                              R"(, "sweep": {"/arm/velocity_limit": [0.01, 0.02]}})"));
    ASSERT_EQ(m.experiments.size(), 2u) << base;
    EXPECT_EQ(m.experiments[1].name, "velocity_limit-0.02");
    EXPECT_DOUBLE_EQ(m.experiments[0].config.arm.velocity_limit, 0.01);
    EXPECT_DOUBLE_EQ(m.experiments[1].config.arm.velocity_limit, 0.02);
    EXPECT_EQ(m.experiments[1].config.arm.joints.size(), 7u);
    const Manifest plain = parse_manifest(
        nlohmann::json::parse(std::string(R"({"study": "s", "base": )") + base + "}"));
    EXPECT_EQ(m.experiments[0].config.arm.name, plain.experiments[0].config.arm.name);
    EXPECT_EQ(arm::to_json(m.experiments[0].config.arm),
              arm::to_json(plain.experiments[0].config.arm))
        << base;  // 0.01 is the paper's velocity limit: the same arm
  }
  // Each experiment's own arm: the override's paper2dof keeps its inactive joints.
  const Manifest m = parse_manifest(nlohmann::json::parse(R"({"study": "s",
      "experiments": [{"name": "a"}, {"name": "b", "config": {"arm": "paper2dof"}}],
      "sweep": {"/arm/joints/0/max": [2.0]}})"));
  ASSERT_EQ(m.experiments.size(), 2u);
  EXPECT_EQ(m.experiments[1].config.arm.name, "paper2dof");
  EXPECT_FALSE(m.experiments[1].config.arm.joints[1].active);
  EXPECT_DOUBLE_EQ(m.experiments[1].config.arm.joints[0].max, 2.0);
}

TEST(Manifest, SweepPointersMustFitEveryExperiment) {
  // Each experiment must be valid on its own: a sweep replaces values of a resolved configuration.
  const auto p = problems_of(R"({"study": "s", "base": {"iterations": 15000},
      "sweep": {"/iterations": [20000]}})");
  EXPECT_TRUE(names(p, "/base/iterations", "multiple of")) << describe(p);
  const auto q = problems_of(R"({"study": "s",
      "experiments": [{"name": "a"}, {"name": "short", "config": {"arm": {"joints": [
          {"name": "j", "axis": "y", "min": -1, "max": 1, "length": 1}]}}}],
      "sweep": {"/arm/joints/3/max": [0.5]}})");
  EXPECT_TRUE(names(q, "/sweep/~1arm~1joints~13~1max", "experiment \"short\"")) << describe(q);
  const auto r = problems_of(R"({"study": "s",
      "sweep": {"/arm": ["paper2dof", "paper7"], "/arm/velocity_limit": [0.02]}})");
  EXPECT_TRUE(names(r, "/sweep/~1arm~1velocity_limit", "inside the swept path /arm"))
      << describe(r);
}

TEST(Manifest, DuplicateSweepValuesAreRefused) {
  // 500 and 500.0 are one number: two experiments with one configuration.
  auto p = problems_of(R"({"study": "s", "sweep": {"/xcsf/max_population": [500, 2000, 500.0]}})");
  EXPECT_TRUE(names(p, "/sweep/~1xcsf~1max_population/2", "repeats value 0")) << describe(p);
  p = problems_of(R"({"study": "s", "sweep": {"/xcsf": [{"beta": 0.1}, {"beta": 0.10}]}})");
  EXPECT_TRUE(names(p, "/sweep/~1xcsf/1", "repeats value 0")) << describe(p);
  // Exactly: 2^53 + 1 is not 2^53, although their doubles are equal.
  p = problems_of(
      R"({"study": "s", "sweep": {"/iterations": [9007199254740993, 9007199254740992.0]}})");
  EXPECT_FALSE(names(p, "/sweep/~1iterations/1", "repeats")) << describe(p);
  const Manifest m = parse_manifest(
      nlohmann::json::parse(R"({"study": "s", "sweep": {"/xcsf/max_population": [500, 501]}})"));
  EXPECT_EQ(m.experiments.size(), 2u);
}

// A sweep of values 1..n on `path`, as manifest text.
std::string sweep_of(const std::string& path, int n) {
  nlohmann::json values = nlohmann::json::array();
  for (int v = 1; v <= n; ++v) values.push_back(v);
  return "\"" + path + "\": " + values.dump();
}

TEST(Manifest, AtMostTenThousandExperiments) {
  // 2 x 100 x 60 = 12,000 experiments: refused before any is expanded.
  auto p = problems_of(R"({"study": "s", "experiments": [{"name": "a"}, {"name": "b"}],
      "sweep": {)" + sweep_of("/xcsf/max_population", 100) +
                       ", " + sweep_of("/babbling/max_steps", 60) + "}}");
  EXPECT_TRUE(names(p, "/sweep",
                    "expands to more than 10000 experiments (2 experiment(s) x 60 x 100 values)"))
      << describe(p);
  // One sweep too long on its own is refused before its values are compared pairwise.
  p = problems_of(R"({"study": "s", "sweep": {)" + sweep_of("/xcsf/max_population", 10'001) + "}}");
  EXPECT_TRUE(names(p, "/sweep/~1xcsf~1max_population", "has 10001 values")) << describe(p);
  // 10,000 is allowed (a bad base keeps the sweep from being expanded: only /base is reported),
  // with at most 10 trials each (100,000 trials in all).
  p = problems_of(R"({"study": "s", "trials": 10, "base": {"iterations": -1}, "sweep": {)" +
                  sweep_of("/xcsf/max_population", 100) + ", " +
                  sweep_of("/babbling/max_steps", 100) + "}}");
  EXPECT_TRUE(names(p, "/base/iterations", "must be in")) << describe(p);
  EXPECT_FALSE(names(p, "/sweep", "")) << describe(p);
}

TEST(Manifest, AtMostTenThousandListedExperimentsAndAHundredThousandTrials) {
  // Listed experiments count as swept ones do: 10,001 are refused before any is read.
  nlohmann::json listed = nlohmann::json::array();
  for (int i = 0; i <= 10'000; ++i)
    listed.push_back({{"name", std::string("e").append(std::to_string(i))}});
  auto p = problems_of(nlohmann::json{{"study", "s"}, {"experiments", listed}}.dump());
  EXPECT_TRUE(names(p, "/experiments",
                    "has 10001 experiments: a manifest expands to at most 10000 experiments"))
      << describe(p);
  EXPECT_EQ(p.size(), 1u) << describe(p);
  // Experiments x trials: at most 100,000, listed or swept.
  p = problems_of(R"({"study": "s", "trials": 50001,
      "experiments": [{"name": "a"}, {"name": "b"}]})");
  EXPECT_TRUE(names(p, "/trials",
                    "gives 100002 trials (2 experiment(s) x 50001): a study has at most 100000 "
                    "trials in all"))
      << describe(p);
  p = problems_of(R"({"study": "s", "trials": 1001, "sweep": {)" +
                  sweep_of("/xcsf/max_population", 100) + "}}");
  EXPECT_TRUE(names(p, "/trials", "gives 100100 trials (100 experiment(s) x 1001)")) << describe(p);
  // Small trials: the records of 50,000 paper-sized trials would exceed the merge's memory cap.
  EXPECT_EQ(parse_manifest(nlohmann::json::parse(R"({"study": "s", "trials": 50000,
      "base": {"iterations": 1000, "record_interval": 500, "test": {"interval": 1000, "tasks": 5},
               "xcsf": {"max_population": 10}},
      "experiments": [{"name": "a"}, {"name": "b"}]})"))
                .experiments.size(),
            2u);
  EXPECT_EQ(parse_manifest(nlohmann::json::parse(R"({"study": "s", "trials": 100000,
      "base": {"iterations": 1000, "record_interval": 500, "test": {"interval": 1000, "tasks": 5},
               "xcsf": {"max_population": 10}}})"))
                .trials,
            100'000);
}

TEST(SafeName, Rules) {
  EXPECT_TRUE(safe_name("fig5b_N-2000.v1"));
  for (const std::string bad : {"", "..", ".hidden", "-x", "a/b", "a\\b", "/abs", "a b", "é"}) {
    EXPECT_FALSE(safe_name(bad)) << bad;
  }
  EXPECT_FALSE(safe_name(std::string(101, 'a')));
}

}  // namespace
}  // namespace xcsfarm::engine
