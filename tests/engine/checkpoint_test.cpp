#include <gtest/gtest.h>

#include <csignal>

#include "engine/stop.hpp"
#include "engine/trial.hpp"
#include "tests/engine/records_compare.hpp"

namespace xcsfarm::engine {
namespace {

TrialConfig config(LearnerKind learner = LearnerKind::kXcsf) {
  TrialConfig c;
  c.learner = learner;
  c.iterations = 8'000;
  c.test.interval = 2'000;
  c.test.tasks = 50;
  c.record_interval = 500;
  c.xcsf.max_population = 200;
  c.seed = 11;
  return c;
}

// Save at a test point and in the middle of an interval; restore; continue: the same records and
// the same learner, bit for bit, as a trial that never stopped.
TEST(Checkpoint, RestoredTrialContinuesBitIdentically) {
  Trial straight(config());
  const TrialRecords expected = straight.run();
  for (const std::int64_t stop : {std::int64_t{2'000}, std::int64_t{3'333}, std::int64_t{6'000}}) {
    Trial replay(config());
    while (replay.iteration() + 2'000 <= stop) replay.advance();
    replay.learn(stop - replay.iteration());
    const std::string image = replay.save();
    std::unique_ptr<Trial> resumed = Trial::restore(config(), image, "checkpoint");
    EXPECT_EQ(resumed->save(), image) << "stop " << stop;
    const TrialRecords records = resumed->run();
    expect_identical(records, expected);
    EXPECT_EQ(resumed->learner().save(), straight.learner().save());
  }
}

// A stop request ends an offline test or the single movement where it finds it (engine/stop.hpp):
// the trial is left as after its last learning iteration, the interrupted test pending, and its
// checkpoint continues to the records of a trial that never stopped, movement included.
TEST(Checkpoint, AStopInsideATestOrTheMovementResumesBitIdentically) {
  TrialConfig c = config();
  c.movement.enabled = true;
  c.movement.steps = 400;
  Trial straight(c);
  const TrialRecords expected = straight.run();

  Trial trial(c);
  trial.advance();     // learns to 2,000 and tests there
  trial.learn(2'000);  // reaches the next test point: its test is pending
  EXPECT_TRUE(trial.test_pending());
  EXPECT_FALSE(trial.done());
  request_stop(SIGTERM);
  EXPECT_THROW(trial.advance(500), StopRequested);  // the test finds it at its first task
  EXPECT_THROW(trial.learn(10), StopRequested);     // learning before its first iteration
  EXPECT_THROW(Trial{c}, StopRequested);            // drawing the test tasks
  clear_stop();
  EXPECT_EQ(trial.iteration(), 4'000);
  EXPECT_EQ(trial.tests().size(), 1u);
  EXPECT_TRUE(trial.test_pending());

  std::unique_ptr<Trial> resumed = Trial::restore(c, trial.save(), "checkpoint");
  EXPECT_TRUE(resumed->test_pending());
  const TestPoint* pending = resumed->advance(500);  // the pending test, no learning
  ASSERT_NE(pending, nullptr);
  EXPECT_EQ(pending->iteration, 4'000);
  EXPECT_EQ(resumed->iteration(), 4'000);
  while (!resumed->done()) resumed->advance();
  request_stop(SIGINT);
  EXPECT_THROW(resumed->records(), StopRequested);  // in the single movement
  clear_stop();

  std::unique_ptr<Trial> finished = Trial::restore(c, resumed->save(), "done checkpoint");
  EXPECT_TRUE(finished->done());
  const TrialRecords records = finished->records();
  expect_identical(records, expected);
  EXPECT_TRUE(records.movement.q == expected.movement.q);
  EXPECT_EQ(records.movement.distance, expected.movement.distance);
  EXPECT_EQ(records.movement.reached_at, expected.movement.reached_at);
}

TEST(Checkpoint, OracleTrialRoundTrips) {
  Trial straight(config(LearnerKind::kOracle));
  const TrialRecords expected = straight.run();
  Trial part(config(LearnerKind::kOracle));
  part.advance();
  std::unique_ptr<Trial> resumed =
      Trial::restore(config(LearnerKind::kOracle), part.save(), "oracle checkpoint");
  expect_identical(resumed->run(), expected);
}

std::string error_of(const std::string& image, TrialConfig c = config()) {
  try {
    Trial::restore(std::move(c), image, "trial.ckpt");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Checkpoint, DamagedImagesAreRefusedWithTheirName) {
  Trial trial(config());
  trial.advance();
  const std::string image = trial.save();
  std::string flipped = image;
  flipped[image.size() / 2] = static_cast<char>(flipped[image.size() / 2] ^ 0x40);
  EXPECT_NE(error_of(flipped).find("trial.ckpt: corrupt or incompatible image: checksum"),
            std::string::npos);
  EXPECT_NE(error_of(image.substr(0, image.size() - 9)).find("trial.ckpt"), std::string::npos);
  EXPECT_NE(error_of(image.substr(0, 5)).find("bad magic"), std::string::npos);
  std::string version = image;
  version[8] = 99;
  EXPECT_NE(error_of(version).find("format version 99"), std::string::npos);
  TrialConfig other = config();
  other.seed = 12;
  EXPECT_NE(error_of(image, other).find("another seed"), std::string::npos);
  EXPECT_NE(error_of(image, config(LearnerKind::kOracle)).find("oracle"), std::string::npos);
  EXPECT_EQ(error_of(image), "");
}

}  // namespace
}  // namespace xcsfarm::engine
