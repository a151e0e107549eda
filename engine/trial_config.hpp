#pragma once
// The configuration of one trial (paper sections 3.2 and 4; docs/DESIGN.md section 5), with the
// paper's settings as defaults. Every field is described once, in the Described<> specialisations
// below (JSON name, group, doc, unit, range); the JSON reader and writer, the validator, the
// manifest schema and the options reference (docs/OPTIONS.md) are derived from them
// (core/fields.hpp). Unknown keys and out-of-range values are rejected with the field's JSON
// pointer.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "arm/arm_model.hpp"
#include "arm/body_change.hpp"
#include "arm/controller.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "core/fields.hpp"
#include "learners/xcsf_options.hpp"

namespace xcsfarm::engine {

enum class LearnerKind {
  kXcsf,    // the paper's learner
  kOracle,  // the arm's analytic Jacobian as one local model of weight 1: the ceiling
  // The oracle of the body before the first event: what a fixed, non-learning model does when the
  // body changes.
  kStaleOracle,
};

std::string learner_name(LearnerKind kind);

// The length unit in which XCSF sees task-space positions (the Cartesian coordinates, the
// egocentric distance d; angles stay in radians). The paper states every length in cm, and its
// target error eps0 = 0.001 only lets learning start in those units: in metres the motion that
// motor noise alone causes at the start (about 0.5 mm per step) is already within eps0 of the
// untrained prediction 0, so learning from failures never begins (docs/REPRODUCTION.md). The arm,
// the controller and every reported distance stay in metres; only the learner's outputs are scaled.
enum class LengthUnit { kCentimetre, kMetre };

std::string length_unit_name(LengthUnit unit);
// 100 for cm, 1 for m.
double length_unit_per_metre(LengthUnit unit);

// The joint motion a learning sample pairs with the observed task-space motion (docs/DESIGN.md
// section 3): the motion that happened (the posture's change, what the joints' sensors report;
// the paper's sample) or the command sent to the motors (an efference copy: after the velocity
// limit, before the motor noise, a changed motor's gain and the joint limits). They differ only
// where the command is not what happens: noise, a limit, or a changed motor, which only the
// command's map to the hand shows.
enum class MotionSource { kExecuted, kCommand };

// Goal babbling during learning (paper section 4): goals are end effectors of postures drawn
// uniformly within the joint limits, so every goal is reachable; the controller asks for
// xi_dot = goal - xi. A new goal is drawn when the end effector is within reach_distance of the
// goal, or when max_steps steps were spent on it (the greedy controller can stall at joint limits).
struct BabblingOptions {
  double reach_distance = 0.05;  // fraction of the arm length (Cartesian distance)
  int max_steps = 200;           // control steps per goal
  double goal_margin = 0.0;      // goal postures in the inner (1 - 2 margin) of each range
};

// The offline reaching test (paper section 4.1), run on a const learner: no learner state changes.
struct TestOptions {
  std::int64_t interval = 10'000;  // K: tests at K, 2K, ...
  int tasks = 1'000;               // T: reaching tasks per test
  double start_margin = 0.1;       // start postures in the inner (1 - 2 margin) of each range
  double goal_offset = 0.1;        // goal: start moved by up to +-goal_offset x range per joint
  double success_distance = 0.05;  // reached: closer than this fraction of the arm length
  int max_steps = 300;             // control steps before an unreached task is given up
  bool noise = true;               // motor noise, from the test's own random stream
  // Denser tests after each body change: from its iteration on, every after_event_interval
  // iterations for after_event_span of them (0: none), besides the tests every `interval`.
  std::int64_t after_event_interval = 0;
  std::int64_t after_event_span = 20'000;
};

// A body change (arm/body_change.hpp) applied from iteration `at` on (after `at` learning
// iterations): to learning, to the offline tests from the one at `at`, and to the single movement.
struct BodyEvent {
  std::int64_t at = 0;
  arm::BodyChange change;
};

// The single movement of paper section 4.4 (Figs. 9 and 10), run after learning when enabled.
struct MovementOptions {
  bool enabled = false;
  std::vector<double> start;               // rad per active joint; empty: q = 0 clamped
  Eigen::Vector3d goal{0.25, 0.0, -0.70};  // Cartesian m, shoulder frame
  int steps = 1'000;                       // control steps recorded
  int switch_at = 500;                     // step at which the preference starts
  std::string joint = "q6";                // the joint preferred after the switch
  double angle = -1.4;                     // rad (Fig. 9's caption; the text says 1.4)
  bool noise = true;                       // motor noise during the movement
};

// The most memory a trial may need by its configuration's estimate (engine/trial_memory.hpp):
// 1 GiB, as the rule on /iterations below states. The paper's trial needs about 6 MiB.
inline constexpr double kMaxTrialBytes = 1024.0 * 1024.0 * 1024.0;

// The most memory the records of one experiment's trials may need together (trials x a trial's
// records): merging results.h5 reads them all at once.
inline constexpr double kMaxExperimentRecordBytes = 4 * kMaxTrialBytes;

struct TrialConfig {
  arm::ArmSpec arm = arm::paper7_spec();  // a built-in name, a file, or an object
  arm::TaskSpace task_space = arm::TaskSpace::kCartesian;
  LearnerKind learner = LearnerKind::kXcsf;
  learners::XcsfOptions xcsf;
  LengthUnit learner_length_unit = LengthUnit::kCentimetre;
  MotionSource learn_from = MotionSource::kExecuted;
  std::int64_t iterations = 500'000;  // learning iterations (control steps)
  arm::MotorNoiseOptions noise;
  double null_space_gain = 0.1;  // s of the centre constraint (paper eq. 4)
  arm::ControllerOptions controller;
  BabblingOptions babbling;
  TestOptions test;
  std::int64_t record_interval = 1'000;  // iterations per learning-curve point
  std::uint64_t seed = 1;                // the trial's seed (all its random streams)
  MovementOptions movement;
  std::vector<BodyEvent> events;  // in order of `at`
};

// The iterations at which a trial of `config` is tested, in increasing order: every
// test.interval, and the denser tests after each event (TestOptions::after_event_interval).
std::vector<std::int64_t> test_iterations(const TrialConfig& config);

// The arm of `config` after each of its events: element k is the body from events[k].at on
// (element 0 of the result is the arm before any event, so there are events.size() + 1). Throws
// InputError for an event that does not apply (engine: checked when the configuration is read).
std::vector<arm::ArmSpec> bodies(const TrialConfig& config);
// The same, with every problem of an event added to `problems` (named below `pointer`; an event
// that does not apply leaves the body as it was).
std::vector<arm::ArmSpec> apply_events(const TrialConfig& config, const std::string& pointer,
                                       std::vector<InputProblem>& problems);

// Reads a trial configuration over the defaults; `base_dir` resolves relative arm file paths.
// Throws InputError listing every problem, each named by its JSON pointer below `pointer`.
TrialConfig trial_config_from_json(const nlohmann::json& j, const std::string& pointer = "",
                                   const std::string& base_dir = ".");

// The fully resolved configuration (every default filled in, the arm inline).
nlohmann::json to_json(const TrialConfig& config);

// `stored`, a resolved configuration that this or an earlier engine wrote (study.json, a trial
// file, results.h5), with the keys it lacks whose default has changed since set to the value that
// engine used (learners::with_stored_defaults): a stored study keeps its semantics. Read it with
// trial_config_from_json().
nlohmann::json with_stored_defaults(nlohmann::json stored);

// The `arm` field's JSON: a built-in name (paper7, paper2dof, paper3dof), an arm file path
// (relative to the configuration's directory) or an arm object (arm/arm_json.hpp); written back
// as the object.
struct ArmFieldCodec {
  static void read(const nlohmann::json& j, const std::string& pointer, const ReadContext& ctx,
                   arm::ArmSpec& out, std::vector<InputProblem>& problems);
  static nlohmann::json write(const arm::ArmSpec& spec);
  static nlohmann::json schema(SchemaBuilder& b);
  static nlohmann::json patch_schema(SchemaBuilder& b);
  static nlohmann::json default_json() { return "paper7"; }
  static std::string type_text() { return "string or object"; }
};

}  // namespace xcsfarm::engine

namespace xcsfarm {

template <>
struct EnumNames<engine::LearnerKind> {
  static constexpr std::array<std::pair<std::string_view, engine::LearnerKind>, 3> kNames = {
      {{"xcsf", engine::LearnerKind::kXcsf},
       {"oracle", engine::LearnerKind::kOracle},
       {"stale_oracle", engine::LearnerKind::kStaleOracle}}};
};

template <>
struct EnumNames<engine::LengthUnit> {
  static constexpr std::array<std::pair<std::string_view, engine::LengthUnit>, 2> kNames = {
      {{"cm", engine::LengthUnit::kCentimetre}, {"m", engine::LengthUnit::kMetre}}};
};

template <>
struct EnumNames<engine::MotionSource> {
  static constexpr std::array<std::pair<std::string_view, engine::MotionSource>, 2> kNames = {
      {{"executed", engine::MotionSource::kExecuted}, {"command", engine::MotionSource::kCommand}}};
};

template <>
struct Described<engine::BabblingOptions> {
  static constexpr const char* kName = "babbling";
  static constexpr const char* kDoc =
      "Goal babbling during learning (paper section 4): goals are end effectors of postures "
      "uniform within the limits (goal_margin keeps them off the limits), and a new goal is drawn "
      "when the old one is reached or its step budget is spent.";
  template <typename Self, typename Visit>
  static void fields(Self& b, Visit&& visit) {
    visit(b.reach_distance,
          Field("reach_distance", FieldGroup::kProtocol,
                "a new goal is drawn once the end effector is this close to the goal")
              .unit("fraction of the arm length")
              .in_left_open(0, 1));
    visit(b.max_steps, Field("max_steps", FieldGroup::kProtocol,
                             "... or after this many control steps on one goal (the greedy "
                             "controller can stall at joint limits)")
                           .unit("steps")
                           .at_least(1));
    visit(b.goal_margin,
          Field("goal_margin", FieldGroup::kExperimental,
                "goal postures are uniform in the inner (1 - 2 goal_margin) of each joint's range; "
                "0, the default, is the whole range (the project's reading of the paper)")
              .unit("fraction of each joint's range")
              .in_right_open(0, 0.5));
  }
};

template <>
struct Described<engine::TestOptions> {
  static constexpr const char* kName = "test";
  static constexpr const char* kDoc =
      "The offline reaching test (paper section 4.1): learning frozen, T tasks drawn once per "
      "trial from the test's own random stream.";
  template <typename Self, typename Visit>
  static void fields(Self& t, Visit&& visit) {
    constexpr FieldGroup paper = FieldGroup::kPaper, protocol = FieldGroup::kProtocol;
    visit(t.interval, Field("interval", paper,
                            "K: learning iterations between tests (paper: 10,000); the "
                            "iterations must be a multiple of it")
                          .unit("iterations")
                          .in_closed(1, 1e12));
    visit(t.tasks, Field("tasks", paper,
                         "T: reaching tasks per test (paper: 1,000); at most 100,000, and "
                         "its tasks are held in memory")
                       .in_closed(1, 1e5));
    visit(t.start_margin, Field("start_margin", paper,
                                "start postures are uniform in the inner (1 - 2 start_margin) of "
                                "each joint's range (paper: the inner 80 %)")
                              .unit("fraction of each joint's range")
                              .in_right_open(0, 0.5));
    visit(t.goal_offset,
          Field("goal_offset", protocol,
                "the goal is the end effector of the start posture moved by U(-goal_offset, "
                "goal_offset) x each joint's range (\"a short way\" in configuration space)")
              .unit("fraction of each joint's range")
              .in_closed(0, 1));
    visit(t.success_distance,
          Field("success_distance", paper,
                "a task succeeds once the Cartesian distance to the goal is below this (paper: "
                "5 %), in either task space")
              .unit("fraction of the arm length")
              .in_left_open(0, 1));
    visit(t.max_steps,
          Field("max_steps", protocol, "control steps before an unreached task is given up")
              .unit("steps")
              .in_closed(1, 1e6));
    visit(t.noise, Field("noise", protocol,
                         "motor noise during the test, from the test's own random stream (the "
                         "same at every test point)"));
    visit(t.after_event_interval,
          Field("after_event_interval", FieldGroup::kEngine,
                "denser tests after each body change (/events): from its iteration on, every "
                "this many iterations for after_event_span of them; 0, the default: none")
              .unit("iterations")
              .in_closed(0, 1e12));
    visit(t.after_event_span, Field("after_event_span", FieldGroup::kEngine,
                                    "how long after each body change the denser tests go on")
                                  .unit("iterations")
                                  .in_closed(0, 1e12));
  }
};

template <>
struct Described<engine::BodyEvent> {
  static constexpr const char* kName = "bodyEvent";
  static constexpr const char* kDoc =
      "A body change applied from an iteration on (arm/body_change.hpp): to learning, the offline "
      "tests and the single movement.";
  template <typename Self, typename Visit>
  static void fields(Self& e, Visit&& visit) {
    constexpr FieldGroup g = FieldGroup::kExperimental;
    visit(e.at, Field("at", g,
                      "the change holds once this many learning iterations are done, from the "
                      "test at this iteration on; in [1, iterations)")
                    .unit("iterations")
                    .required()
                    .in_closed(1, 1e12));
    visit(e.change,
          Field("change", g,
                "one of {\"tool\": [x, y, z]}, {\"segment_length\": {\"segment\", \"length\" or "
                "\"scale\"}}, {\"joint_lock\": {\"joint\", \"angle\"}}, {\"joint_gain\": "
                "{\"joint\", \"gain\"}}, {\"joint_limits\": {\"joint\", \"min\", \"max\"}}, "
                "{\"sensor_offset\": [x, y, z]}, {\"sensor_rotation\": {\"axis\", \"angle\"}}, "
                "{\"shoulder_shift\": [x, y, z]} (m, rad)")
              .required(),
          arm::BodyChangeCodec{});
  }
};

template <>
struct Described<engine::MovementOptions> {
  static constexpr const char* kName = "movement";
  static constexpr const char* kDoc =
      "The single movement of paper section 4.4 (Figs. 9 and 10), run after learning when "
      "enabled.";
  template <typename Self, typename Visit>
  static void fields(Self& m, Visit&& visit) {
    constexpr FieldGroup paper = FieldGroup::kPaper, protocol = FieldGroup::kProtocol;
    visit(m.enabled, Field("enabled", FieldGroup::kEngine, "whether to run and record it"));
    visit(m.start, Field("start", paper,
                         "start posture, one angle per active joint, each within its joint's "
                         "limits on the body the movement runs on (after every event); empty: "
                         "q = 0 clamped to the limits (paper: q = 0, the extended arm)")
                       .unit("rad")
                       .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
    visit(m.goal,
          Field("goal", paper, "the goal, Cartesian, shoulder frame (paper: [25, 0, -70] cm)")
              .unit("m")
              .in_closed(-arm::kMaxCoordinate, arm::kMaxCoordinate));
    visit(m.steps, Field("steps", paper,
                         "control steps recorded (paper: 1,000); the trace is held in memory, "
                         "within a trial's memory bound")
                       .unit("steps")
                       .in_closed(1, 1e7));
    visit(m.switch_at,
          Field("switch_at", paper,
                "step at which the joint preference replaces the centre constraint (paper: 500)")
              .unit("steps")
              .at_least(0));
    visit(m.joint, Field("joint", paper, "the joint preferred after the switch"));
    visit(m.angle,
          Field("angle", paper,
                "the preferred angle (Fig. 9's caption: -1.4; the text says 1.4), "
                "clamped to the joint's limits; within two full turns either way (4 pi), the "
                "range of a joint's limits")
              .unit("rad")
              .in_closed(-arm::kMaxJointAngle, arm::kMaxJointAngle));
    visit(m.noise, Field("noise", protocol, "motor noise during the movement"));
  }
};

template <>
struct Described<engine::TrialConfig> {
  using Config = engine::TrialConfig;
  static constexpr const char* kName = "trialConfig";
  static constexpr const char* kDoc =
      "A trial configuration (engine/trial_config.hpp): every field optional, the defaults are "
      "the paper's. Also the format of `xcsf-arm trial --config FILE`.";
  template <typename Self, typename Visit>
  static void fields(Self& c, Visit&& visit) {
    constexpr FieldGroup paper = FieldGroup::kPaper, engine = FieldGroup::kEngine;
    visit(c.arm,
          Field("arm", paper,
                "the arm: a built-in name (paper7, the paper's 7-DoF arm; paper2dof and paper3dof, "
                "the reduced arms of Fig. 7), an arm file path (relative to the configuration's "
                "directory) or an arm object"),
          engine::ArmFieldCodec{});
    visit(c.task_space, Field("task_space", paper,
                              "the task space the learner learns and the controller works in: "
                              "cartesian (shoulder frame) or egocentric (eq. 6)"));
    visit(c.learner, Field("learner", paper,
                           "xcsf, the paper's learner; oracle, the arm's analytic Jacobian (the "
                           "ceiling of controller and protocol), which follows body changes; "
                           "stale_oracle, the Jacobian of the body before the first event"));
    visit(c.xcsf, Field("xcsf", paper, "XCSF's options"));
    visit(c.learner_length_unit,
          Field("learner_length_unit", FieldGroup::kExperimental,
                "the unit of the task-space lengths XCSF sees: cm (the paper's unit, in which "
                "eps0 = 0.001 lets learning start) or m"));
    visit(c.learn_from,
          Field("learn_from", FieldGroup::kExperimental,
                "the joint motion a learning sample pairs with the observed motion: executed, "
                "the posture's change (the paper's); command, the command sent to the motors "
                "(an efference copy, before noise, gains and limits), from which a changed "
                "motor's gain or a locked joint is learnable"));
    visit(c.iterations, Field("iterations", paper,
                              "learning iterations, control steps of goal babbling (paper: "
                              "500,000); a multiple of test.interval and of record_interval")
                            .unit("iterations")
                            .in_closed(1, 1e12));
    visit(c.noise, Field("noise", paper, "motor noise"));
    visit(c.null_space_gain,
          Field("null_space_gain", paper,
                "s of the centre constraint q_dot_0 = s (centre - q) (paper eq. 4)")
              .in_closed(0, 1));
    visit(c.controller,
          Field("controller", FieldGroup::kProtocol, "the controller's pseudoinverse"));
    visit(c.babbling, Field("babbling", FieldGroup::kProtocol, "goal babbling"));
    visit(c.test, Field("test", paper, "the offline reaching test"));
    visit(c.record_interval,
          Field("record_interval", engine,
                "iterations per learning-curve point; the iterations must be a multiple of it")
              .unit("iterations")
              .in_closed(1, 1e12));
    visit(c.seed, Field("seed", engine,
                        "the trial's seed, of all its random streams; in a manifest it is set per "
                        "trial from the study's seed and must not be given"));
    visit(c.movement, Field("movement", paper, "the single movement"));
    visit(c.events, Field("events", FieldGroup::kExperimental,
                          "body changes during the trial, in order of their iteration (each "
                          "must apply to the arm as the earlier ones left it); shoulder_shift "
                          "only in the egocentric space"));
  }

  // The events' rules that need the arm, and the movement's start within the limits of the body
  // it runs on (the arm after every event): each named by its own pointer.
  static void check(const Config& c, const std::string& pointer,
                    std::vector<InputProblem>& problems);

  static bool movement_joint_active(const Config& c);
  static bool movement_start_fits(const Config& c);
  static bool memory_fits(const Config& c);
  static std::string memory_detail(const Config& c);
  static const char* memory_key(const Config& c);
  static_assert(engine::kMaxTrialBytes == 1024.0 * 1024.0 * 1024.0, "the rule below says 1 GiB");
  static constexpr CrossRule<Config> kCrossRules[] = {
      {"iterations", "must be a multiple of /test/interval",
       [](const Config& c) { return c.iterations % c.test.interval == 0; },
       [](const Config& c) { return " (" + std::to_string(c.test.interval) + ")"; }},
      {"record_interval", "must divide /iterations",
       [](const Config& c) { return c.iterations % c.record_interval == 0; },
       [](const Config& c) {
         return " (" + std::to_string(c.iterations) + "): the last " +
                std::to_string(c.iterations % c.record_interval) +
                " iterations would have no learning-curve point";
       }},
      {"iterations",
       "must keep a trial within 1 GiB of memory (its curve and test points, receptive fields, "
       "test tasks and movement)",
       memory_fits, memory_detail, memory_key},
      {"movement/joint", "must name an active joint of the arm", movement_joint_active,
       [](const Config& c) { return ": \"" + c.movement.joint + "\""; }},
      {"movement/start", "needs one angle per active joint", movement_start_fits,
       [](const Config& c) { return " (" + std::to_string(arm::ArmModel(c.arm).dof()) + ")"; }},
  };
};

}  // namespace xcsfarm
