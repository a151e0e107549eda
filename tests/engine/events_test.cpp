// Body changes during a trial (config.events): the schedule of tests, the refusal of bad events by
// JSON pointer, what the trial drives after an event, the oracles, and checkpoints across events.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "arm/arm_json.hpp"
#include "arm/kinematics.hpp"
#include "core/receptive_fields.hpp"
#include "engine/trial.hpp"
#include "engine/trial_config.hpp"
#include "tests/engine/records_compare.hpp"

namespace xcsfarm::engine {
namespace {

TrialConfig config_from(const nlohmann::json& j) {
  return trial_config_from_json(j);
}

nlohmann::json small(nlohmann::json events) {
  return {{"iterations", 6000},
          {"record_interval", 500},
          {"test", {{"interval", 2000}, {"tasks", 40}}},
          {"xcsf", {{"max_population", 200}}},
          {"seed", 7},
          {"events", std::move(events)}};
}

// The first problem's pointer when `j` is refused, else "accepted".
std::string refused_at(const nlohmann::json& j) {
  try {
    config_from(j);
  } catch (const InputError& e) {
    return e.problems().front().where + ": " + e.problems().front().rule;
  }
  return "accepted";
}

TEST(Events, TestsAreScheduledDenselyAfterEachEvent) {
  nlohmann::json j = small({{{"at", 3000}, {"change", {{"tool", {0.1, 0, 0}}}}},
                            {{"at", 5500}, {"change", {{"tool", {0.2, 0, 0}}}}}});
  EXPECT_EQ(test_iterations(config_from(j)), (std::vector<std::int64_t>{2000, 4000, 6000}));
  j["test"]["after_event_interval"] = 500;
  j["test"]["after_event_span"] = 1000;
  EXPECT_EQ(test_iterations(config_from(j)),
            (std::vector<std::int64_t>{2000, 3000, 3500, 4000, 5500, 6000}));
  const TrialRecords records = Trial(config_from(j)).run();
  std::vector<std::int64_t> tested;
  for (const TestPoint& p : records.tests) tested.push_back(p.iteration);
  EXPECT_EQ(tested, test_iterations(config_from(j)));
}

TEST(Events, BadEventsAreRefusedByPointer) {
  auto with = [](nlohmann::json events) { return small(std::move(events)); };
  const nlohmann::json lock = {{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}}}};
  EXPECT_EQ(refused_at(with({{{"at", 6000}, {"change", lock}}})).substr(0, 13), "/events/0/at:");
  EXPECT_EQ(refused_at(with({{{"at", 0}, {"change", lock}}})).substr(0, 13), "/events/0/at:");
  EXPECT_EQ(refused_at(with({{{"change", lock}}})).substr(0, 13), "/events/0/at:");
  EXPECT_EQ(refused_at(with({{{"at", 1000}}})).substr(0, 17), "/events/0/change:");
  EXPECT_EQ(refused_at(with({{{"at", 3000}, {"change", lock}}, {{"at", 2000}, {"change", lock}}}))
                .substr(0, 13),
            "/events/1/at:");
  EXPECT_EQ(refused_at(with({{{"at", 1000},
                              {"change", {{"joint_lock", {{"joint", "q8"}, {"angle", 1.0}}}}}}}))
                .substr(0, 33),
            "/events/0/change/joint_lock/joint");
  EXPECT_EQ(refused_at(with({{{"at", 1000},
                              {"change", {{"joint_lock", {{"joint", "q4"}, {"angle", -1.0}}}}}}}))
                .substr(0, 33),
            "/events/0/change/joint_lock/angle");
  EXPECT_EQ(refused_at(with({{{"at", 1000}, {"change", {{"shoulder_shift", {0.05, 0, 0}}}}}}))
                .substr(0, 31),
            "/events/0/change/shoulder_shift");
  // Each event applies to the body the earlier ones left: a lock, then limits that exclude it.
  EXPECT_EQ(
      refused_at(
          with({{{"at", 1000}, {"change", lock}},
                {{"at", 2000},
                 {"change", {{"joint_limits", {{"joint", "q4"}, {"min", 1.5}, {"max", 2.5}}}}}}}))
          .substr(0, 29),
      "/events/1/change/joint_limits");
  nlohmann::json ego = with({{{"at", 1000}, {"change", {{"shoulder_shift", {0.05, 0, 0}}}}}});
  ego["task_space"] = "egocentric";
  EXPECT_EQ(refused_at(ego), "accepted");
  EXPECT_EQ(refused_at(with({{{"at", 1000}, {"change", lock}}})), "accepted");
}

TEST(Events, TheTrialDrivesTheChangedBodyAndTheLearnerKeepsItsView) {
  const TrialConfig c = config_from(
      small({{{"at", 2000},
              {"change", {{"joint_limits", {{"joint", "q1"}, {"min", 0.0}, {"max", 1.0}}}}}},
             {{"at", 4000}, {"change", {{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}}}}}}}));
  Trial trial(c);
  const double range = trial.model().range()[0];
  trial.learn(2000);
  EXPECT_EQ(trial.body().upper()[0], 1.0);
  EXPECT_EQ(trial.model().range()[0], range);  // the learner's normalisation is the first body's
  for (int k = 0; k < 2000; ++k) {
    trial.learn(1);
    EXPECT_GE(trial.posture()[0], 0.0);
    EXPECT_LE(trial.posture()[0], 1.0);
  }
  EXPECT_EQ(trial.iteration(), 4000);
  EXPECT_EQ(trial.posture()[3], 1.0);  // moved to the lock at the event
  trial.learn(500);
  EXPECT_EQ(trial.posture()[3], 1.0);
  for (const ReachingTask& t : trial.test_tasks()) {
    EXPECT_EQ(t.start[3], 1.0);
    EXPECT_EQ(t.goal_cartesian, arm::end_effector(trial.body(), trial.body().clamp(t.goal)));
  }
}

TEST(Events, TestTasksAreReaimedAtAToolAndTheSuccessDistanceKeepsItsUnit) {
  const TrialConfig c = config_from(
      small({{{"at", 2000}, {"change", {{"tool", {0.25, 0, 0}}}}},
             {{"at", 4000}, {"change", {{"segment_length", {{"segment", 0}, {"scale", 1.5}}}}}}}));
  Trial before(c), after(c);
  after.learn(4000);
  ASSERT_EQ(before.test_tasks().size(), after.test_tasks().size());
  for (std::size_t i = 0; i < before.test_tasks().size(); ++i) {
    const ReachingTask &a = before.test_tasks()[i], &b = after.test_tasks()[i];
    EXPECT_EQ(a.start, b.start);
    EXPECT_NE(a.goal_cartesian, b.goal_cartesian);
    EXPECT_EQ(b.goal_cartesian, arm::end_effector(after.body(), a.goal));
  }
  EXPECT_NEAR(after.body().length(), 1.2, 1e-12);
  EXPECT_NEAR(after.model().length(), 1.0, 1e-12);
}

// The ceiling and the fixed model: a sensor turned by pi about the vertical reverses the reading's
// horizontal directions. The oracle of the changed body reaches as before; the stale one, whose
// Jacobian is the old body's, drives away from the goals.
TEST(Events, TheStaleOracleFailsWhereTheOracleOfTheChangedBodyReaches) {
  nlohmann::json j = small(
      {{{"at", 4000},
        {"change", {{"sensor_rotation", {{"axis", {0, 1, 0}}, {"angle", std::numbers::pi}}}}}}});
  j["test"]["tasks"] = 100;
  j["learner"] = "oracle";
  const TrialRecords fresh = Trial(config_from(j)).run();
  j["learner"] = "stale_oracle";
  const TrialRecords stale = Trial(config_from(j)).run();
  ASSERT_EQ(fresh.tests.size(), 3u);
  EXPECT_EQ(fresh.tests[0].result.reached, stale.tests[0].result.reached);  // before the event
  EXPECT_GE(fresh.tests[0].result.reach_share, 0.95);
  EXPECT_GE(fresh.tests[2].result.reach_share, 0.95);
  EXPECT_LE(stale.tests[2].result.reach_share, 0.5);
  // A lock: the oracle of the changed body knows the dead column; both still reach mostly.
  j["events"] = {{{"at", 4000}, {"change", {{"joint_lock", {{"joint", "q1"}, {"angle", 0.5}}}}}}};
  j["learner"] = "oracle";
  const TrialRecords locked = Trial(config_from(j)).run();
  EXPECT_GE(locked.tests[2].result.reach_share, 0.8);
}

// The oracle predicts the executed motion with the body's kinematic Jacobian and commands with the
// effective one: under a reversed motor its learning-curve error stays at the linearisation's.
TEST(Events, TheOraclePredictsTheExecutedMotionUnderAChangedMotor) {
  nlohmann::json j =
      small({{{"at", 3000}, {"change", {{"joint_gain", {{"joint", "q1"}, {"gain", -1.0}}}}}}});
  j["learner"] = "oracle";
  const TrialRecords records = Trial(config_from(j)).run();
  double before = 0.0, after = 0.0;
  for (const CurvePoint& c : records.curve) (c.iteration <= 3000 ? before : after) += c.mean_error;
  before /= 6;
  after /= 6;
  EXPECT_LT(after, 2 * before) << before << " before, " << after << " after";
  EXPECT_GT(records.tests.back().result.reach_share, 0.9);
}

// With learn_from = command the oracle predicts the command with the command Jacobian, so its
// error stays at the linearisation's under a reversed motor too; the kinematic Jacobian would
// predict the reversed joint's share of every motion with the wrong sign.
TEST(Events, TheOraclePredictsTheCommandWhenLearningFromIt) {
  nlohmann::json j =
      small({{{"at", 3000}, {"change", {{"joint_gain", {{"joint", "q1"}, {"gain", -1.0}}}}}}});
  j["learner"] = "oracle";
  j["noise"] = {{"fraction", 0.0}};  // the command is then what the motors execute, times the gains
  j["learn_from"] = "command";
  const TrialRecords records = Trial(config_from(j)).run();
  double before = 0.0, after = 0.0;
  for (const CurvePoint& c : records.curve) (c.iteration <= 3000 ? before : after) += c.mean_error;
  EXPECT_LT(after, 2 * before) << before << " before, " << after << " after";
}

// The numerosity-weighted mean norm of joint `j`'s column of the learnt local Jacobians over
// that of joint `k`'s (XCSF's population, weights in its scaled units).
double column_ratio(const ReceptiveFields& population, std::size_t j, std::size_t k) {
  const FieldColumn& jacobians = *population.column("jacobians");
  const FieldColumn& numerosity = *population.column("numerosity");
  const std::size_t rows = jacobians.shape[0], cols = jacobians.shape[1];
  double norm_j = 0.0, norm_k = 0.0;
  for (std::size_t f = 0; f < static_cast<std::size_t>(population.count); ++f) {
    const double* w = jacobians.reals.data() + f * rows * cols;
    double sj = 0.0, sk = 0.0;
    for (std::size_t r = 0; r < rows; ++r) {
      sj += w[r * cols + j] * w[r * cols + j];
      sk += w[r * cols + k] * w[r * cols + k];
    }
    const double n = static_cast<double>(numerosity.integers[f]);
    norm_j += n * std::sqrt(sj);
    norm_k += n * std::sqrt(sk);
  }
  return norm_j / norm_k;
}

// A locked joint does not move, so its column is never corrected from the executed motion; from
// the command, which still moves it, the learner learns that it does nothing. The 2-DoF arm
// (q1, q4) learns for 20,000 iterations, then q1 locks for 20,000 more.
TEST(Events, LearningFromTheCommandUnlearnsALockedJointsColumn) {
  nlohmann::json j = {{"arm", "paper2dof"},
                      {"iterations", 40000},
                      {"test", {{"interval", 40000}, {"tasks", 20}}},
                      {"seed", 5}};
  const double unlocked = column_ratio(Trial(config_from(j)).run().population, 0, 1);
  j["events"] = {{{"at", 20000}, {"change", {{"joint_lock", {{"joint", "q1"}, {"angle", 1.0}}}}}}};
  const double executed = column_ratio(Trial(config_from(j)).run().population, 0, 1);
  j["learn_from"] = "command";
  const double command = column_ratio(Trial(config_from(j)).run().population, 0, 1);
  EXPECT_GT(executed, 0.6 * unlocked) << unlocked << " unlocked, " << executed << " executed";
  EXPECT_LT(command, 0.5 * executed) << executed << " executed, " << command << " command";
}

TEST(Events, AnArmThatStartsLockedHoldsTheLockFromTheFirstPosture) {
  nlohmann::json j = small(nlohmann::json::array());
  j["arm"] = arm::to_json(arm::paper7_spec());
  j["arm"]["joints"][3]["locked_at"] = 1.0;
  const Trial trial(config_from(j));
  EXPECT_EQ(trial.posture()[3], 1.0);
  EXPECT_EQ(arm::SecondaryTask::centre(trial.body()).target[3], 1.0);  // no drive on it
  EXPECT_EQ(arm::SecondaryTask::centre(arm::ArmModel(arm::paper7_spec())).target[3], 1.4);
}

TEST(Events, CheckpointsBeforeAndAfterAnEventResumeBitIdentically) {
  const TrialConfig c = config_from(
      small({{{"at", 3000}, {"change", {{"tool", {0.1, 0, 0}}}}},
             {{"at", 4000}, {"change", {{"joint_gain", {{"joint", "q2"}, {"gain", -1.0}}}}}},
             {{"at", 4000}, {"change", {{"sensor_offset", {0.05, 0, 0}}}}}}));
  const TrialRecords reference = Trial(c).run();
  Trial first(c);
  first.advance(2500);  // before the first event
  auto second = Trial::restore(c, first.save(), "before");
  while (second->iteration() < 3500) second->advance(3500 - second->iteration());
  EXPECT_EQ(second->body().spec().tool, Eigen::Vector3d(0.1, 0, 0));
  auto third = Trial::restore(c, second->save(), "between");  // after the first, before the rest
  EXPECT_EQ(third->body().spec().tool, Eigen::Vector3d(0.1, 0, 0));
  while (third->iteration() < 4500) third->advance(4500 - third->iteration());
  auto last = Trial::restore(c, third->save(), "after");
  EXPECT_TRUE(last->body().has_motor_change());
  EXPECT_TRUE(last->body().has_sensor_change());
  expect_identical(reference, last->run());
}

TEST(Events, NoEventLeavesTheTrialAsWithoutTheKey) {
  nlohmann::json j = small(nlohmann::json::array());
  const TrialRecords with_key = Trial(config_from(j)).run();
  j.erase("events");
  expect_identical(with_key, Trial(config_from(j)).run());
  j["learn_from"] = "executed";  // the default, spelt out
  expect_identical(with_key, Trial(config_from(j)).run());
  j["learn_from"] = "command";  // noise and limits make the command differ from the motion
  EXPECT_NE(Trial(config_from(j)).run().curve.back().mean_error, with_key.curve.back().mean_error);
  j.erase("learn_from");
  // And an event changes the records (the comparison has teeth).
  j["events"] = {{{"at", 2000}, {"change", {{"tool", {0.1, 0, 0}}}}}};
  const TrialRecords changed = Trial(config_from(j)).run();
  EXPECT_NE(changed.tests.back().result.path_efficiency,
            with_key.tests.back().result.path_efficiency);
}

}  // namespace
}  // namespace xcsfarm::engine
