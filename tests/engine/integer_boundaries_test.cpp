// Every integer option of the trial configuration's tables at its boundaries: the type's limits,
// -1, 0, 1, 2 and the ends of its range. Each value is either refused by validation (an
// InputError naming a field by its JSON pointer; a value outside the field's range naming the
// field itself) or runs cleanly as a one-trial study through the scheduler, the trial file and
// results.h5, with every other size tiny. The fields are found by walking the option tables
// (Described<T>::fields), so an integer option added to them is covered without a change here.

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "core/fields_json.hpp"
#include "engine/manifest.hpp"
#include "engine/study.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
#include "engine/trial_file.hpp"
#include "tests/support/input_problems.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

// One integer option: its pointer in a trial configuration, its range and its type's limits.
struct IntegerOption {
  std::string pointer;
  Range range;
  nlohmann::json lowest, highest;  // of the C++ type, exactly
};

template <DescribedStruct T>
void integer_options(const std::string& prefix, std::vector<IntegerOption>& out) {
  const T defaults = default_instance<T>();
  for_each_field(defaults, [&](const auto& member, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(member)>;
    const std::string pointer = prefix + "/" + f.key();
    if constexpr (sizeof...(codec) != 0) {
      // A codec's field (the arm) has no integer options.
    } else if constexpr (fields_detail::Integer<M>) {
      out.push_back({pointer, f.range(), nlohmann::json(std::numeric_limits<M>::lowest()),
                     nlohmann::json(std::numeric_limits<M>::max())});
    } else if constexpr (DescribedStruct<M>) {
      integer_options<M>(pointer, out);
    }
  });
}

// The values to try: the type's limits, -1, 0, 1, 2 and the finite ends of the range (as
// integers of the type), each once.
std::vector<nlohmann::json> boundary_values(const IntegerOption& o) {
  std::vector<nlohmann::json> values = {o.lowest, -1, 0, 1, 2};
  for (const double end : {o.range.min, o.range.max}) {
    if (std::isfinite(end)) values.emplace_back(static_cast<std::int64_t>(end));
  }
  values.push_back(o.highest);
  std::vector<nlohmann::json> out;
  for (const nlohmann::json& v : values) {
    const bool negative =
        v.is_number_integer() && !v.is_number_unsigned() && v.get<std::int64_t>() < 0;
    if (negative && o.lowest == 0) continue;  // an unsigned type: -1 is no value of it
    bool seen = false;
    for (const nlohmann::json& w : out) seen = seen || w.dump() == v.dump();
    if (!seen) out.push_back(v);
  }
  return out;
}

bool in_range(const IntegerOption& o, const nlohmann::json& v) {
  // Exact for the bounds the tables use (below 2^53) and for the type's limits beyond them.
  return o.range.contains(v.get<double>());
}

// A trial of every size tiny: one iteration, one test of one task of one step, one curve point,
// four receptive fields, a movement of two steps.
nlohmann::json tiny_config() {
  return {{"iterations", 1},
          {"record_interval", 1},
          {"test", {{"interval", 1}, {"tasks", 1}, {"max_steps", 1}}},
          {"xcsf", {{"max_population", 4}}},
          {"babbling", {{"max_steps", 1}}},
          {"movement", {{"enabled", true}, {"steps", 2}, {"switch_at", 1}}}};
}

std::string label(const IntegerOption& o, const nlohmann::json& v) {
  return o.pointer + " = " + v.dump();
}

TEST(IntegerBoundaries, TheTablesHaveTheExpectedIntegerOptions) {
  std::vector<IntegerOption> options;
  integer_options<TrialConfig>("", options);
  std::set<std::string> pointers;
  for (const IntegerOption& o : options) pointers.insert(o.pointer);
  // The walk finds the options (at least these; a new one is walked without being listed here).
  for (const char* p :
       {"/iterations", "/record_interval", "/seed", "/xcsf/max_population",
        "/xcsf/condensation_closest", "/babbling/max_steps", "/test/interval", "/test/tasks",
        "/test/max_steps", "/movement/steps", "/movement/switch_at"}) {
    EXPECT_EQ(pointers.count(p), 1u) << p;
  }
}

// Every boundary value of every integer option: refused by its pointer, or run to the end as a
// study of one trial.
TEST(IntegerBoundaries, EveryIntegerOptionIsRefusedOrRunsCleanlyAtItsBoundaries) {
  std::vector<IntegerOption> options;
  integer_options<TrialConfig>("", options);
  int runs = 0, refusals = 0;
  for (const IntegerOption& o : options) {
    for (const nlohmann::json& value : boundary_values(o)) {
      SCOPED_TRACE(label(o, value));
      nlohmann::json config = tiny_config();
      config[nlohmann::json::json_pointer(o.pointer)] = value;
      // The seed is set per trial in a study: its values go through a trial of its own.
      const bool in_manifest = o.pointer != "/seed";
      const std::string place = in_manifest ? "/base" + o.pointer : o.pointer;
      std::vector<InputProblem> problems;
      Manifest manifest;
      TrialConfig trial_config;
      try {
        if (in_manifest) {
          manifest = parse_manifest({{"study", "bounds"}, {"trials", 1}, {"base", config}});
        } else {
          trial_config = trial_config_from_json(config);
        }
      } catch (const InputError& e) {
        problems = e.problems();
      }
      if (!in_range(o, value)) {
        EXPECT_TRUE(testing::names(problems, place, "")) << "accepted out of range\n"
                                                         << testing::describe(problems);
      }
      if (!problems.empty()) {
        ++refusals;
        for (const InputProblem& p : problems) {
          EXPECT_EQ(p.where.rfind(in_manifest ? "/base/" : "/", 0), 0u)
              << "a refusal names no field: " << testing::describe(problems);
        }
        continue;
      }
      ++runs;
      if (!in_manifest) {
        Trial trial(trial_config);
        const TrialRecords records = trial.run();
        EXPECT_EQ(records.tests.size(),
                  static_cast<std::size_t>(trial_config.iterations / trial_config.test.interval));
        continue;
      }
      RunOptions run;
      run.out_dir = testing::scratch_dir("integer_boundaries", "study", false);
      run.jobs = 1;
      run.quiet = true;
      const RunSummary summary = run_study(manifest, run);
      EXPECT_EQ(summary.done, 1);
      EXPECT_TRUE(summary.failed.empty()) << summary.failed.front().second;
      EXPECT_TRUE(summary.results_written);
      const TrialConfig& c = manifest.experiments.front().config;
      const TrialRecords records =
          read_trial_file(trial_path(run.out_dir, manifest.experiments.front().name, 0, ".h5"),
                          manifest.experiments.front())
              .records;
      // Every test point and every curve point is there, the last at the last iteration.
      ASSERT_EQ(records.tests.size(), static_cast<std::size_t>(c.iterations / c.test.interval));
      ASSERT_EQ(records.curve.size(), static_cast<std::size_t>(c.iterations / c.record_interval));
      EXPECT_EQ(records.tests.back().iteration, c.iterations);
      EXPECT_EQ(records.curve.back().iteration, c.iterations);
    }
  }
  // Both outcomes occur: the walk is not vacuous.
  EXPECT_GT(runs, 10);
  EXPECT_GT(refusals, 20);
}

// The manifest's own integers, which no table describes: /trials and /seed.
TEST(IntegerBoundaries, TheManifestsIntegersAreRefusedOrAccepted) {
  const auto problems = [](const nlohmann::json& manifest) {
    return testing::problems_of([&] { parse_manifest(manifest); });
  };
  const nlohmann::json base = tiny_config();
  for (const nlohmann::json& trials :
       {nlohmann::json(-1), nlohmann::json(0), nlohmann::json(kMaxTrials + 1),
        nlohmann::json(std::numeric_limits<std::int64_t>::max())}) {
    EXPECT_TRUE(testing::names(problems({{"study", "s"}, {"trials", trials}, {"base", base}}),
                               "/trials", ""))
        << trials;
  }
  for (const nlohmann::json& trials : {nlohmann::json(1), nlohmann::json(kMaxTrials)}) {
    EXPECT_TRUE(problems({{"study", "s"}, {"trials", trials}, {"base", base}}).empty()) << trials;
  }
  for (const nlohmann::json& seed : {nlohmann::json(0), nlohmann::json(1),
                                     nlohmann::json(std::numeric_limits<std::uint64_t>::max())}) {
    EXPECT_TRUE(problems({{"study", "s"}, {"seed", seed}, {"base", base}}).empty()) << seed;
  }
  EXPECT_TRUE(
      testing::names(problems({{"study", "s"}, {"seed", -1}, {"base", base}}), "/seed", ""));
}

}  // namespace
}  // namespace xcsfarm::engine
