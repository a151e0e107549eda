// A study directory written by the previous release (tests/data/previous_release/README.md)
// resumes with this engine: what was finished is kept, what was checkpointed continues from its
// checkpoint, and the results equal a fresh run by this engine of the same manifest with the
// options whose defaults changed since set to the values that release used: a stored study keeps
// the semantics it was started with.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/json_reader.hpp"
#include "engine/files.hpp"
#include "engine/study.hpp"
#include "engine/trial_file.hpp"
#include "tests/engine/records_compare.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

const std::string kFixture = std::string(XCSFARM_SOURCE_DIR) + "/tests/data/previous_release";

RunOptions two_jobs(const std::string& dir) {
  RunOptions o;
  o.out_dir = dir;
  o.jobs = 2;
  o.quiet = true;
  return o;
}

// The stored study directory in a scratch copy.
std::string copy_of_fixture(const std::string& name) {
  const std::string dir = testing::scratch_dir("previous_release", name) + "/study";
  fs::copy(kFixture + "/study", dir, fs::copy_options::recursive);
  return dir;
}

// The fixture's manifest as the previous release read it: every option whose default has changed
// since set to the value that release used.
Manifest manifest_with_stored_defaults() {
  nlohmann::json j = read_json_file(kFixture + "/manifest.json", "manifest");
  for (const StoredDefault& d : Described<learners::XcsfOptions>::kStoredDefaults) {
    j["base"]["xcsf"][d.key] = nlohmann::json::parse(d.json);
  }
  return parse_manifest(j, kFixture);
}

void expect_same_trials(const Manifest& m, const std::string& a, const std::string& b) {
  for (const Experiment& e : m.experiments) {
    for (int t = 0; t < m.trials; ++t) {
      SCOPED_TRACE(e.name + " trial " + std::to_string(t));
      expect_identical(read_trial_file(trial_result_path(a, e.name, t), e).records,
                       read_trial_file(trial_result_path(b, e.name, t), e).records);
    }
  }
}

TEST(PreviousRelease, AStoredStudyResumesAndMatchesAFreshRun) {
  const std::string old = copy_of_fixture("resume");
  const std::string done_before = read_file(trial_result_path(old, "cartesian", 0));
  const Manifest stored = load_study(old);
  const RunSummary s = run_study(stored, two_jobs(old));
  EXPECT_EQ(s.skipped, 2);  // cartesian/0 and egocentric/0 were done
  EXPECT_EQ(s.done, 4);
  EXPECT_TRUE(s.failed.empty());
  EXPECT_TRUE(s.results_written);
  EXPECT_EQ(read_file(trial_result_path(old, "cartesian", 0)), done_before);
  const std::string log = read_file(old + "/run.log");
  EXPECT_NE(log.find("cartesian/trial-001: resumed from its checkpoint at iteration 1000"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("unusable"), std::string::npos) << log;

  const Manifest manifest = manifest_with_stored_defaults();
  const std::string fresh = testing::scratch_dir("previous_release", "fresh");
  ASSERT_TRUE(run_study(manifest, two_jobs(fresh)).results_written);
  expect_same_trials(manifest, old, fresh);

  // This engine's defaults learn something else: the resumed trials kept the stored semantics.
  const Manifest now = load_manifest(kFixture + "/manifest.json");
  const std::string current = testing::scratch_dir("previous_release", "current");
  RunOptions o = two_jobs(current);
  o.trials = {1};
  ASSERT_TRUE(run_study(now, o).done == 2);
  EXPECT_NE(read_trial_file(trial_result_path(old, "cartesian", 1), stored.experiments[0])
                .records.population,
            read_trial_file(trial_result_path(current, "cartesian", 1), now.experiments[0])
                .records.population);
}

// With the values the previous release used, the manifest is the stored study's: a key the
// stored configurations lack means that value, a retired key is ignored, so nothing counts as
// changed.
TEST(PreviousRelease, TheManifestWithTheStoredValuesIdentifiesTheStoredStudy) {
  const std::string old = copy_of_fixture("manifest");
  RunOptions o = two_jobs(old);
  o.trials = {0};
  const RunSummary s = run_study(manifest_with_stored_defaults(), o);
  EXPECT_EQ(s.skipped, 2);
  EXPECT_EQ(s.done, 0);
}

// The manifest as given now means this engine's defaults: running it on the stored study is
// refused, naming the options whose defaults changed and `resume`, never silently switched on.
TEST(PreviousRelease, TheManifestAsGivenIsRefusedNamingTheChangedDefaults) {
  const std::string old = copy_of_fixture("refused");
  const std::string study_before = read_file(old + "/study.json");
  RunOptions o = two_jobs(old);
  try {
    run_study(load_manifest(kFixture + "/manifest.json"), o);
    FAIL() << "the manifest with this engine's defaults was run on the stored study";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/xcsf/"), std::string::npos) << what;
    EXPECT_NE(what.find("error_over_outputs, rotation_order, mutation_shape, ga_trigger, "
                        "deletion_votes, containment_tolerance"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("xcsf-arm resume"), std::string::npos) << what;
  }
  EXPECT_EQ(read_file(old + "/study.json"), study_before);
}

}  // namespace
}  // namespace xcsfarm::engine
