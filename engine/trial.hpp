#pragma once
// One trial of the paper (sections 3.2 and 4): a learner paired with an arm learns by goal babbling
// for `iterations` control steps and is tested offline every `test.interval` of them; at the end
// the final population and its receptive-field extents are recorded and, when enabled, the single
// movement of section 4.4 is run.
//
// Random streams, all derived from the trial's seed and independent of each other:
//   learning  (seed, 1): babbling goals, motor noise while learning, the learner's own randomness;
//   tasks     (seed, 2): the offline test's task set, drawn once;
//   test noise (seed, 3, task index): motor noise during each test task, the same at every test;
//   movement  (seed, 4): motor noise during the single movement.
//
// One learning iteration: (1) when the goal is reached (reach_distance x arm length) or its step
// budget is spent, draw a new goal, the end effector of a posture uniform within the limits;
// (2) one control step (engine/control_step.hpp) toward it under the centre constraint; (3) learn
// from the sample (q, q_dot executed, xi_dot observed; with learn_from = command, q_dot is the
// command sent to the motors instead).
//
// Body changes (config.events): once an event's `at` iterations are done the trial drives the
// changed body (its kinematics, limits, motors and sensor; its centre constraint and controller;
// the test tasks re-aimed at it, engine/evaluation.hpp) and tells the learner (body_changed()).
// The learner keeps its view of the first body: XCSF normalises postures by the first body's
// ranges and, by default, learns from the executed joint motion, so a changed motor's gain is not
// part of what it can learn (with learn_from = command it is). Distances stay in units of the first
// body's arm length. The current babbling goal is kept and re-read through the changed sensor; a
// locked joint is moved to its lock angle.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "arm/controller.hpp"
#include "arm/motor.hpp"
#include "engine/evaluation.hpp"
#include "engine/learner.hpp"
#include "engine/records.hpp"
#include "engine/trial_config.hpp"

namespace xcsfarm::engine {

// Appends to `population` its receptive fields' normalised extents along each joint (paper Fig.
// 8), the column `extents` (K x n): twice the half-width of each field's bounding box along that
// axis, in units of the joint's range (the condition space is [0, 1] per joint), capped at 1. For
// the shape D (the column `shapes`) the half-width along axis j is sqrt((D^-1)_jj). Nothing when
// the population has no shapes.
void add_receptive_field_extents(ReceptiveFields& population);

// Throws std::runtime_error naming the first number of `records` that is not finite, by its place
// ("/population/jacobians: field 12, entry 4 is nan"): a test point's or a learning-curve point's
// real columns (none may be NaN: a test that reached no task records 0, not a mean over nothing),
// the population's real columns (the Jacobians, the fields' errors, ...) and the single
// movement's trace. Trial::records() calls it, so a trial whose numbers left the range of
// doubles fails instead of reaching a trial file or results.h5.
void require_finite_records(const TrialRecords& records);

class Trial {
 public:
  explicit Trial(TrialConfig config);
  // The trial of `config` at its end, with the final population it left (as its trial file
  // stores it; learner_from_population() names `source` in errors): test() and movement()
  // evaluate it exactly as the trial evaluated its own learner there, on the tasks that
  // `config.test` draws with the trial's seed (config.seed). For evaluation only (`xcsf-arm
  // retest`): learning from it does not continue the trial.
  static std::unique_ptr<Trial> at_end(TrialConfig config, const ReceptiveFields& population,
                                       const std::string& source);

  // Runs the trial to its end (from wherever it is, e.g. after restore()). `on_test` (may be
  // empty) is called after every test point.
  TrialRecords run(const std::function<void(const TestPoint&)>& on_test = {});

  // True once every learning iteration and test point is done.
  bool done() const { return iteration_ >= config_.iterations && !test_pending(); }
  // True when learning has reached a test point whose test has not been run: a stop request
  // (StopRequested, engine/stop.hpp) ended that test. The next advance() runs it.
  bool test_pending() const {
    return tests_.size() < test_at_.size() && test_at_[tests_.size()] <= iteration_;
  }
  // The iterations the trial is tested at (test_iterations(config)).
  const std::vector<std::int64_t>& test_schedule() const { return test_at_; }
  // Learns up to the next test point and tests there (or runs a pending test); returns that test
  // point.
  const TestPoint& advance();
  // Learns at most `max_iterations` iterations without passing the next test point, and tests
  // when it lands on one (or runs a pending test): returns that test point, or nullptr when it
  // stopped before. Splitting the learning this way changes nothing (the study scheduler uses it
  // to stop promptly).
  //
  // Learning, the offline test and the single movement (records()) throw StopRequested when they
  // find a stop request (every 1,024 iterations or steps, and at every test task). The trial is
  // then as after the last whole learning iteration, with the interrupted test pending: save()
  // and restore() continue it bit-identically.
  const TestPoint* advance(std::int64_t max_iterations);
  // The records of a done trial: its tests and learning curve, the single movement (run now,
  // when enabled), the final population and its extents. `seconds` is left 0 for the caller.
  // Throws std::runtime_error when a number of them is not finite (require_finite_records()).
  TrialRecords records();
  const std::vector<TestPoint>& tests() const { return tests_; }

  // An exact image of the trial's state (learner, posture, goal, random engines with their
  // distributions, counters, records so far), with a format version and a checksum. A trial
  // restored from it with the same configuration continues bit-identically.
  std::string save() const;
  // Throws InputError naming `source` when the image is truncated, corrupt, of another format
  // version, or was saved under a configuration with another seed, arm or learner.
  static std::unique_ptr<Trial> restore(TrialConfig config, const std::string& image,
                                        const std::string& source);

  const TrialConfig& config() const { return config_; }
  // The arm before any body change (the learner's view of it).
  const arm::ArmModel& model() const { return *model_; }
  // The arm the trial drives now: model() changed by the events whose iteration is reached.
  const arm::ArmModel& body() const { return *current().model; }
  const KinematicsLearner& learner() const { return *learner_; }
  std::int64_t iteration() const { return iteration_; }
  const arm::JointVector& posture() const { return q_; }  // goal babbling's current posture

  // The offline tests' tasks may run on up to `threads` threads (run_offline_test(): the result is
  // the same bit for bit); 1 (the default): serially.
  void set_test_threads(int threads) { test_threads_ = std::max(1, threads); }
  int test_threads() const { return test_threads_; }

  // Lower-level steps, in the order run() uses them.
  void learn(std::int64_t iterations);  // that many learning iterations (recording the curve)
  TestPoint test() const;               // an offline test at the current iteration
  // The same, storing every task's outcome in `outcomes` (task order).
  TestPoint test(std::vector<TaskOutcome>* outcomes) const;
  const std::vector<ReachingTask>& test_tasks() const { return current().tasks; }
  MovementTrace movement() const;            // the single movement on the current learner
  void finish(TrialRecords& records) const;  // the learning curve, population and extents

 private:
  Trial(TrialConfig config, const ReceptiveFields* population, const std::string& source);
  // The body before the first event (bodies_[0]) or after event k - 1 (bodies_[k]), with what
  // the trial builds on it.
  struct Body {
    std::unique_ptr<arm::ArmModel> model;
    std::unique_ptr<arm::Controller> controller;
    arm::SecondaryTask centre;
    std::vector<ReachingTask> tasks;
  };
  const Body& current() const { return bodies_[body_]; }
  void learning_step();
  void draw_goal();
  // Switches to the body of the events that iteration_ has reached. `restoring`: the posture and
  // the goal come from a checkpoint that was saved after the switch, and are left as they are.
  void sync_body(bool restoring);
  Plant plant() const { return {*current().model, config_.task_space, *current().controller}; }

  static std::vector<Body> make_bodies(const TrialConfig& config);

  TrialConfig config_;
  std::vector<Body> bodies_;
  const arm::ArmModel* model_;  // bodies_[0].model
  std::size_t body_ = 0;
  std::vector<std::int64_t> test_at_;
  std::unique_ptr<KinematicsLearner> learner_;
  std::unique_ptr<LearnerWorkspace> workspace_;  // of the learning steps
  arm::MotorNoise noise_;
  Rng rng_;
  LocalModelSet models_;
  arm::MotorStep step_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  int test_threads_ = 1;

  arm::JointVector q_;
  Eigen::Vector3d goal_cartesian_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  int goal_steps_ = 0;
  std::int64_t iteration_ = 0;
  // Learning-curve accumulators over the current record interval.
  double error_sum_ = 0.0;
  std::int64_t learned_ = 0, window_ = 0;
  std::vector<CurvePoint> curve_;
  std::vector<TestPoint> tests_;
};

}  // namespace xcsfarm::engine
