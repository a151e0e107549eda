// A study run on a real, small filesystem (a tmpfs of a few hundred KiB to a few MiB, which fills
// at some write of a checkpoint, a status file, a trial file or results.h5): xcsf-arm exits 0 or 1
// with a message, never on a signal; every trial file it leaves reads back exactly; and once there
// is room again, resume completes the study to the trials of a run that never met a full disk.
// Mounting needs root (CAP_SYS_ADMIN); elsewhere the test is skipped with a message (the injected
// failures of tests/engine/durability_test.cpp hold the same promises everywhere).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "engine/manifest.hpp"
#include "engine/study_dir.hpp"
#include "engine/trial_file.hpp"
#include "tests/cli/cli_runner.hpp"
#include "tests/engine/records_compare.hpp"
#include "tests/support/scratch_dir.hpp"
#include "tests/support/tmpfs.hpp"

namespace xcsfarm::testing {
namespace {

namespace fs = std::filesystem;

// One experiment of 3 trials, each with a single movement: about 2 MiB of study directory.
constexpr char kManifest[] = R"({
  "study": "full", "seed": 3, "trials": 3,
  "base": {"iterations": 4000, "record_interval": 500, "xcsf": {"max_population": 2000},
           "test": {"interval": 2000, "tasks": 20}, "movement": {"enabled": true}},
  "experiments": [{"name": "cartesian", "config": {"task_space": "cartesian"}}]})";

TEST(FullDisk, ARealSmallFilesystemLosesNothingAndTheStudyResumes) {
  const std::string dir = scratch_dir("full_disk_test", "study");
  const std::string manifest = dir + "/manifest.json";
  std::ofstream(manifest) << kManifest;
  const std::string reference = dir + "/reference";
  ASSERT_EQ(run_cli("run '" + manifest + "' --out '" + reference + "' -q --jobs 1").exit_code, 0);
  const engine::Manifest m = engine::load_study(reference);
  const engine::Experiment& e = m.experiments[0];

  Tmpfs disk(dir + "/mnt");
  std::string error;
  if (!disk.mount("64k", &error)) {
    GTEST_SKIP() << "cannot mount a tmpfs here (" << error << "; needs root): skipped";
  }
  disk.unmount();
  int filled = 0;
  for (const char* size : {"150k", "300k", "450k", "600k", "750k", "900k", "1050k", "1200k"}) {
    SCOPED_TRACE(std::string("tmpfs of ") + size);
    ASSERT_TRUE(disk.mount(size, &error)) << error;
    const std::string out = dir + "/mnt/study";
    const CliResult full = run_cli("run '" + manifest + "' --out '" + out + "' -q --jobs 1");
    ASSERT_TRUE(full.exit_code == 0 || full.exit_code == 1) << full.exit_code << "\n" << full.err;
    if (full.exit_code == 1) {
      ++filled;
      EXPECT_NE(full.err.find("No space left on device"), std::string::npos) << full.err;
    }
    // Whatever is left as finished is exact.
    for (int t = 0; t < m.trials; ++t) {
      const std::string file = engine::trial_path(out, e.name, t, ".h5");
      if (!fs::exists(file)) continue;
      engine::expect_identical(
          engine::read_trial_file(file, e).records,
          engine::read_trial_file(engine::trial_path(reference, e.name, t, ".h5"), e).records);
    }
    ASSERT_TRUE(disk.mount("64m", &error)) << error;
    const CliResult resumed = run_cli("resume '" + out + "' -q");
    ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
    for (int t = 0; t < m.trials; ++t) {
      engine::expect_identical(
          engine::read_trial_file(engine::trial_path(out, e.name, t, ".h5"), e).records,
          engine::read_trial_file(engine::trial_path(reference, e.name, t, ".h5"), e).records);
    }
    EXPECT_TRUE(fs::exists(out + "/results.h5"));
    disk.unmount();
  }
  EXPECT_GE(filled, 6);  // most sizes filled up somewhere during the run
}

}  // namespace
}  // namespace xcsfarm::testing
