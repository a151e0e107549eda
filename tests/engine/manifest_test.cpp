#include "engine/manifest.hpp"

#include <gtest/gtest.h>

#include <set>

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
                      {"name": "a"}],
      "sweep": {"/test/tasks": [10, 0]}})");
  EXPECT_TRUE(names(p, "/base/iterations", "multiple of")) << describe(p);
  EXPECT_TRUE(names(p, "/base/xcsf/chi", "")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/0/config/xcsf/max_population", "")) << describe(p);
  EXPECT_TRUE(names(p, "/experiments/1/config/task_space", "cartesian, egocentric")) << describe(p);
  EXPECT_TRUE(names(p, "/sweep/~1test~1tasks/1", "")) << describe(p);
}

TEST(Manifest, DuplicateExpandedNamesAreRefused) {
  const auto p = problems_of(R"({"study": "s", "base": {"iterations": 10000},
      "experiments": [{"name": "a"}, {"name": "a"}]})");
  EXPECT_TRUE(names(p, "/experiments/1/name", "already defines")) << describe(p);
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
