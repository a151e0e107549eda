// Nothing is silently lost when a write fails: every write call of a trial file, of results.h5 and
// of a whole study's run is made to fail (or to lose its data while reporting success) through the
// counting seam of engine/write_faults.hpp, and each time the file either is not there (and what
// was there before is unchanged) or reads back exactly what was meant to be written; a study run
// through such a fault resumes to the results of a run without one. And what is found damaged
// later (a flipped byte, a trial file copied over another, an edited study.json) is named, set
// aside and rebuilt, never kept.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/checksum.hpp"
#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/results.hpp"
#include "engine/study.hpp"
#include "engine/study_dir.hpp"
#include "engine/trial.hpp"
#include "engine/trial_file.hpp"
#include "engine/write_faults.hpp"
#include "tests/engine/records_compare.hpp"
#include "tests/support/scratch_dir.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;
using write_faults::Fault;

std::string scratch(const std::string& name) {
  return testing::scratch_dir("durability_test", name);
}

// Two trials with the single movement of 200 steps, whose joint angles (1,400 values) are chunked
// and deflated: HDF5 writes such a dataset's data when it closes.
Manifest manifest() {
  return parse_manifest(
      nlohmann::json{{"study", "durable"},
                     {"seed", 11},
                     {"trials", 2},
                     {"base",
                      {{"iterations", 2000},
                       {"record_interval", 500},
                       {"test", {{"interval", 1000}, {"tasks", 10}, {"max_steps", 60}}},
                       {"xcsf", {{"max_population", 100}}},
                       {"movement", {{"enabled", true}, {"steps", 200}, {"switch_at", 100}}}}},
                     {"experiments", {{{"name", "xcsf"}, {"config", nlohmann::json::object()}}}}});
}

RunOptions quiet(const std::string& dir) {
  RunOptions o;
  o.out_dir = dir;
  o.jobs = 1;  // one order of write calls
  o.quiet = true;
  return o;
}

// Disarms the seam however a test ends.
struct Disarm {
  ~Disarm() { write_faults::disarm(); }
};

std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() == ".tmp") found.push_back(entry.path().string());
  }
  return found;
}

// Runs `write` with fault `fault` at call `at`; true when it threw.
template <typename Write>
bool fails(std::int64_t at, Fault fault, Write write) {
  write_faults::arm(at, fault);
  bool threw = false;
  try {
    write();
  } catch (const std::runtime_error&) {
    threw = true;
  }
  write_faults::disarm();
  return threw;
}

TEST(Durability, LookupThreeGivesItsAuthorsKnownValues) {
  EXPECT_EQ(lookup3(""), 0xdeadbeefU);
  EXPECT_EQ(lookup3("Four score and seven years ago"), 0x17770551U);
  EXPECT_EQ(lookup3("Four score and seven years ago", 1), 0xcd628161U);
}

TEST(Durability, EveryWriteCallOfATrialFileFailsLoudlyOrLosesNothing) {
  Disarm disarm;
  const Manifest m = manifest();
  const Experiment& e = m.experiments[0];
  TrialConfig c = e.config;
  c.seed = trial_seed(m, e, 0);
  TrialRecords records = Trial(c).run();
  records.seconds = 1.5;
  ASSERT_GE(records.movement.q.size(), 1024);  // chunked
  const std::string dir = scratch("trial_file"), path = dir + "/trial-000.h5";

  write_faults::disarm();
  write_trial_file(path, m, e, 0, records);
  const std::int64_t calls = write_faults::count();
  ASSERT_GT(calls, 100);
  fs::remove(path);

  for (const Fault fault : {Fault::kError, Fault::kLost}) {
    int refused = 0;
    for (std::int64_t at = 1; at <= calls; ++at) {
      SCOPED_TRACE("fault " + std::to_string(static_cast<int>(fault)) + " at write call " +
                   std::to_string(at) + " of " + std::to_string(calls));
      const bool threw = fails(at, fault, [&] { write_trial_file(path, m, e, 0, records); });
      EXPECT_TRUE(temporaries(dir).empty());
      if (fault == Fault::kError) {
        EXPECT_TRUE(threw);
      }
      if (threw) {
        ++refused;
        EXPECT_FALSE(fs::exists(path));
        continue;
      }
      const TrialFile back = read_trial_file(path, e);
      expect_identical(back.records, records);
      EXPECT_EQ(back.records.movement.q, records.movement.q);
      EXPECT_EQ(back.records.movement.distance, records.movement.distance);
      EXPECT_EQ(back.records.seconds, records.seconds);
      fs::remove(path);
    }
    // Every data-carrying call whose loss the read-back caught: at least one per dataset.
    if (fault == Fault::kLost) {
      EXPECT_GT(refused, 40);
    }
  }
}

TEST(Durability, EveryWriteCallOfResultsFailsLoudlyAndKeepsThePreviousFile) {
  Disarm disarm;
  const Manifest m = manifest();
  const std::string dir = scratch("results");
  ASSERT_TRUE(run_study(m, quiet(dir)).results_written);
  const std::string results = dir + "/results.h5";

  write_faults::disarm();
  write_results(dir, m, results);
  const std::int64_t calls = write_faults::count();
  ASSERT_GT(calls, 100);

  const auto tables = [&](const std::string& file) {
    const std::string out = dir + "/csv";
    fs::remove_all(out);
    export_csv(file, out);
    std::map<std::string, std::string> found;
    for (const auto& entry : fs::directory_iterator(out)) {
      found[entry.path().filename().string()] = read_file(entry.path().string());
    }
    fs::remove_all(out);
    return found;
  };
  const auto expected = tables(results);
  ASSERT_GT(expected.size(), 3u);
  // The file on disk before each faulty call: the counting write's, then each call's own.
  std::string previous = read_file(results);
  for (const Fault fault : {Fault::kError, Fault::kLost}) {
    for (std::int64_t at = 1; at <= calls; ++at) {
      SCOPED_TRACE("fault " + std::to_string(static_cast<int>(fault)) + " at write call " +
                   std::to_string(at) + " of " + std::to_string(calls));
      const bool threw = fails(at, fault, [&] { write_results(dir, m, results); });
      EXPECT_TRUE(temporaries(dir).empty());
      if (fault == Fault::kError) {
        EXPECT_TRUE(threw);
      }
      // A failed write leaves the previous file; one that did not fail left a complete file.
      const std::string now = read_file(results);
      if (threw) {
        EXPECT_TRUE(now == previous);
      } else {
        EXPECT_TRUE(tables(results) == expected);
      }
      previous = now;
    }
  }
}

// A run of the whole study with a fault at one of its write calls (status files, checkpoints,
// trial files, study.json, results.h5), then a resume without one: whatever the faulty run left
// counted done is exact, and the resumed study equals one that never met a fault.
TEST(Durability, AStudyRunThroughAnyWriteFaultResumesToTheSameResults) {
  Disarm disarm;
  const Manifest m = manifest();
  const std::string clean = scratch("clean");
  write_faults::disarm();
  run_study(m, quiet(clean));
  const std::int64_t calls = write_faults::count();
  ASSERT_GT(calls, 300);
  // Every call would take minutes; a spread of them, each in its own directory, covers every kind
  // of file the run writes (the per-file tests above cover every call of the result files).
  const std::int64_t stride = std::max<std::int64_t>(1, calls / 24);
  for (const Fault fault : {Fault::kError, Fault::kLost}) {
    for (std::int64_t at = 1; at <= calls; at += stride) {
      SCOPED_TRACE("fault " + std::to_string(static_cast<int>(fault)) + " at write call " +
                   std::to_string(at) + " of " + std::to_string(calls));
      const std::string dir = scratch("faulty");
      fails(at, fault, [&] { run_study(m, quiet(dir)); });
      for (int t = 0; t < m.trials; ++t) {
        const std::string file = trial_path(dir, m.experiments[0].name, t, ".h5");
        if (!fs::exists(file)) continue;
        expect_identical(
            read_trial_file(file, m.experiments[0]).records,
            read_trial_file(trial_path(clean, m.experiments[0].name, t, ".h5"), m.experiments[0])
                .records);
      }
      const RunSummary resumed = run_study(m, quiet(dir));
      EXPECT_TRUE(resumed.failed.empty());
      ASSERT_TRUE(resumed.results_written);
      EXPECT_TRUE(results_complete(dir + "/results.h5"));
      for (int t = 0; t < m.trials; ++t) {
        expect_identical(
            read_trial_file(trial_path(dir, m.experiments[0].name, t, ".h5"), m.experiments[0])
                .records,
            read_trial_file(trial_path(clean, m.experiments[0].name, t, ".h5"), m.experiments[0])
                .records);
      }
      EXPECT_TRUE(temporaries(dir).empty());
    }
  }
}

void flip_byte(const std::string& path, std::size_t at) {
  std::string bytes = read_file(path);
  bytes[at] ^= 0x10;
  write_file_atomically(path, bytes);
}

TEST(Damage, ATrialFileHoldingAnotherTrialIsSetAsideAndTheTrialRerun) {
  const Manifest m = manifest();
  const Experiment& e = m.experiments[0];
  const std::string clean = scratch("copied_clean"), dir = scratch("copied");
  run_study(m, quiet(clean));
  run_study(m, quiet(dir));
  const std::string first = trial_path(dir, e.name, 0, ".h5"),
                    second = trial_path(dir, e.name, 1, ".h5");
  fs::copy_file(first, second, fs::copy_options::overwrite_existing);

  const std::vector<TrialView> views = study_status(dir, m);
  ASSERT_EQ(views.size(), 2u);
  EXPECT_EQ(views[0].status.state, TrialState::kDone);
  EXPECT_EQ(views[1].status.state, TrialState::kDamaged);
  EXPECT_NE(views[1].status.message.find("holds trial 0"), std::string::npos)
      << views[1].status.message;

  const RunSummary s = run_study(m, quiet(dir));
  EXPECT_EQ(s.done, 1);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_TRUE(s.results_written);
  EXPECT_TRUE(fs::exists(second + ".bad"));
  EXPECT_NE(read_file(dir + "/run.log").find("holds trial 0 with seed"), std::string::npos);
  for (int t = 0; t < m.trials; ++t) {
    expect_identical(read_trial_file(trial_path(dir, e.name, t, ".h5"), m, e, t).records,
                     read_trial_file(trial_path(clean, e.name, t, ".h5"), m, e, t).records);
  }
  EXPECT_TRUE(results_current(dir + "/results.h5", m));
}

TEST(Damage, AFlippedByteInATrialFileShowsAsDamaged) {
  const Manifest m = manifest();
  const Experiment& e = m.experiments[0];
  const std::string dir = scratch("flipped_trial");
  run_study(m, quiet(dir));
  const std::string file = trial_path(dir, e.name, 1, ".h5");
  flip_byte(file, read_file(file).size() / 2);
  const std::vector<TrialView> views = study_status(dir, m);
  EXPECT_EQ(views[1].status.state, TrialState::kDamaged);
  EXPECT_NE(views[1].status.message.find("checksum mismatch"), std::string::npos)
      << views[1].status.message;
  EXPECT_EQ(trial_state_name(TrialState::kDamaged), "damaged");
}

TEST(Damage, ADamagedResultsFileIsRebuiltByTheNextRun) {
  const Manifest m = manifest();
  const std::string dir = scratch("flipped_results"), results = dir + "/results.h5";
  run_study(m, quiet(dir));
  const std::string good = read_file(results);
  for (const std::size_t at : {std::size_t{600}, good.size() / 2, good.size() - 10}) {
    SCOPED_TRACE("byte " + std::to_string(at));
    flip_byte(results, at);
    EXPECT_THROW(results_current(results, m), InputError);
    const RunSummary s = run_study(m, quiet(dir));  // finds every trial done
    EXPECT_EQ(s.skipped, 2);
    EXPECT_TRUE(s.results_written);
    EXPECT_TRUE(results_current(results, m));
    EXPECT_NE(read_file(dir + "/run.log")
                  .find("results.h5: checksum mismatch (corrupt or truncated file); rebuilt from "
                        "the trials"),
              std::string::npos);
  }
  // A partial results.h5 (merged before the end) is rebuilt too once every trial is done.
  write_results(dir, m, results);
  ASSERT_TRUE(results_current(results, m));
  fs::rename(trial_path(dir, m.experiments[0].name, 1, ".h5"), dir + "/aside.h5");
  write_results(dir, m, results);
  EXPECT_FALSE(results_current(results, m));
  fs::rename(dir + "/aside.h5", trial_path(dir, m.experiments[0].name, 1, ".h5"));
  run_study(m, quiet(dir));
  EXPECT_TRUE(results_current(results, m));
}

TEST(Damage, AnEditedManifestCopyInStudyJsonIsRefused) {
  const Manifest m = manifest();
  const std::string dir = scratch("edited_identity");
  run_study(m, quiet(dir));
  const std::string study = dir + "/study.json";
  nlohmann::json j = nlohmann::json::parse(read_file(study));
  j["manifest"]["base"]["iterations"] = 4000;
  write_file_atomically(study, j.dump(2));
  try {
    load_study(dir);
    FAIL() << "an edited manifest copy was accepted";
  } catch (const InputError& error) {
    EXPECT_NE(std::string(error.what()).find("its copy of the manifest (/manifest) does not match"),
              std::string::npos)
        << error.what();
  }
  // Without the hash (as an earlier engine wrote study.json), the copy must still name the study.
  j.erase("manifest_hash");
  j["manifest"]["study"] = "another";
  write_file_atomically(study, j.dump(2));
  EXPECT_THROW(load_study(dir), InputError);
}

// A stored study with a value that this engine bounds more tightly than the one that made it (a
// tool of 10^200 m) is refused on resume by the file and the pointer, saying why.
TEST(Damage, AStoredStudyOutsideTheValueRangesIsRefusedByPointer) {
  const Manifest m = manifest();
  const std::string dir = scratch("out_of_range");
  claim_study(m, dir, false);
  const std::string study = dir + "/study.json";
  nlohmann::json j = nlohmann::json::parse(read_file(study));
  nlohmann::json& e = j["experiments"][0];
  e["config"]["arm"]["tool"] = {1e200, 0, 0};
  e["hash"] = config_hash(e["config"]);
  write_file_atomically(study, j.dump(2));
  try {
    load_study(dir);
    FAIL() << "a tool of 1e200 m was accepted";
  } catch (const InputError& error) {
    const std::string text = error.what();
    EXPECT_NE(text.find(study + ": /experiments/" + e["name"].get<std::string>() +
                        "/config/arm/tool/0: must be in [-100, 100]"),
              std::string::npos)
        << text;
    EXPECT_NE(text.find("this engine does not accept"), std::string::npos) << text;
  }
}

}  // namespace
}  // namespace xcsfarm::engine
