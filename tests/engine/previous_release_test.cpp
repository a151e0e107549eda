// A study directory written by the previous release (tests/data/previous_release/README.md)
// resumes with this engine: what was finished is kept, what was checkpointed continues from its
// checkpoint, and the results equal a fresh run of the same manifest by this engine.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "engine/files.hpp"
#include "engine/study.hpp"
#include "engine/trial_file.hpp"
#include "tests/engine/records_compare.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

const std::string kFixture = std::string(XCSFARM_SOURCE_DIR) + "/tests/data/previous_release";

RunOptions quiet(const std::string& dir) {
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
  const RunSummary s = run_study(stored, quiet(old));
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

  const Manifest manifest = load_manifest(kFixture + "/manifest.json");
  const std::string fresh = testing::scratch_dir("previous_release", "fresh");
  ASSERT_TRUE(run_study(manifest, quiet(fresh)).results_written);
  expect_same_trials(manifest, old, fresh);
}

// The manifest as given is the stored study's too: a key the stored configurations lack means
// its default, a retired key is ignored, so nothing counts as changed.
TEST(PreviousRelease, TheManifestStillIdentifiesTheStoredStudy) {
  const std::string old = copy_of_fixture("manifest");
  const Manifest manifest = load_manifest(kFixture + "/manifest.json");
  RunOptions o = quiet(old);
  o.trials = {0};
  const RunSummary s = run_study(manifest, o);
  EXPECT_EQ(s.skipped, 2);
  EXPECT_EQ(s.done, 0);
}

}  // namespace
}  // namespace xcsfarm::engine
