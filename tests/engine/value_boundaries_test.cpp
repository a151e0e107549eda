// Every number of the arm, of every body-change kind and of the single movement at its
// boundaries: the ends of its range, just beyond them, the huge values 1e154 and 1e308 (and their
// negatives), 0, the smallest subnormal, and inf and NaN (which a JSON text cannot hold, but a
// document built in code can). The arm is entered as an inline arm object of a trial
// configuration, each event kind as the one event of one. A value outside its range is refused by
// validation naming the field's own JSON pointer (a vector's component by the component's). A
// value in its range runs cleanly as a tiny trial (every record there and finite), or is refused
// by one of the rules that tie it to another field (kRulesOfTwoFields below, e.g. a min at the
// top of its range is not below its max); every option runs in range at least once, and the far
// ends that need another field's help run with it (TheFarEndsRunWithTheOtherFieldsHelp). The
// numbers are found by walking the option tables (Described<T>::fields), so a number added to
// them is walked without a change here; an event kind's number needs a base event that gives
// it, which the walk checks.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "arm/arm_json.hpp"
#include "arm/body_change.hpp"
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

constexpr double kInf = std::numeric_limits<double>::infinity();

// One number of a trial configuration: where it goes, its range, and the configuration (valid,
// tiny) it is set in.
struct NumberOption {
  std::string pointer;  // what a refusal of a value beyond the range must name
  Range range;
  bool integer = false;
  nlohmann::json config;
  // A component of a vector: the vector (at vector_pointer) is set whole, the value at `element`
  // and 0 elsewhere.
  std::string vector_pointer;
  int element = -1;
  int elements = 0;
};

// A trial of every size tiny: two iterations (an event at 1 has one on each side), a test of one
// task of one step after each, four receptive fields, a movement of two steps; the paper's arm
// as an inline arm object.
nlohmann::json tiny_config() {
  return {{"arm", arm::to_json(arm::paper7_spec())},
          {"iterations", 2},
          {"record_interval", 1},
          {"test", {{"interval", 1}, {"tasks", 1}, {"max_steps", 1}}},
          {"xcsf", {{"max_population", 4}}},
          {"babbling", {{"max_steps", 1}}},
          {"movement", {{"enabled", true}, {"steps", 2}, {"switch_at", 1}}}};
}

template <typename M>
constexpr bool is_vector3() {
  if constexpr (fields_detail::IsOptional<M>::value) {
    return fields_detail::FixedVector3<typename M::value_type>;
  } else {
    return fields_detail::FixedVector3<M>;
  }
}

template <typename M>
constexpr bool is_real() {
  if constexpr (fields_detail::IsOptional<M>::value) {
    return std::floating_point<typename M::value_type>;
  } else {
    return std::floating_point<M>;
  }
}

void add_vector(const std::string& pointer, const Range& range, int elements,
                const nlohmann::json& config, std::vector<NumberOption>& out) {
  for (int i = 0; i < elements; ++i) {
    NumberOption o;
    o.pointer = pointer + "/" + std::to_string(i);
    o.range = range;
    o.config = config;
    o.vector_pointer = pointer;
    o.element = i;
    o.elements = elements;
    out.push_back(std::move(o));
  }
}

// The numbers of the described struct T at `prefix` into `out`: the keys of `object` when it is
// given (a base event's parameters), else all of them; the integers only when `integers` (the
// movement's are integer_boundaries_test's). `walked` gets the keys walked.
template <DescribedStruct T>
void number_options(const T& value, const std::string& prefix, const nlohmann::json& config,
                    const nlohmann::json* object, std::vector<NumberOption>& out,
                    std::set<std::string>* walked = nullptr, bool integers = true) {
  for_each_field(value, [&](const auto& member, const Field& f, auto&&... codec) {
    using M = std::remove_cvref_t<decltype(member)>;
    const std::string pointer = prefix + "/" + f.key();
    if constexpr (sizeof...(codec) != 0) {
      // The event's change: walked per kind (event_options).
    } else if constexpr (fields_detail::Integer<M> || is_real<M>() || is_vector3<M>()) {
      if (object != nullptr && !object->contains(f.key())) return;
      if (fields_detail::Integer<M> && !integers) return;
      if (walked != nullptr) walked->insert(f.key());
      if constexpr (is_vector3<M>()) {
        add_vector(pointer, f.range(), 3, config, out);
      } else {
        NumberOption o;
        o.pointer = pointer;
        o.range = f.range();
        o.integer = fields_detail::Integer<M>;
        o.config = config;
        out.push_back(std::move(o));
      }
    } else if constexpr (fields_detail::DescribedVector<M>) {
      for (std::size_t k = 0; k < member.size(); ++k) {
        number_options(member[k], pointer + "/" + std::to_string(k), config, nullptr, out);
      }
    } else if constexpr (std::same_as<M, std::vector<double>>) {
      // The movement's start: one angle per active joint.
      nlohmann::json with = config;
      with[nlohmann::json::json_pointer(pointer)] = std::vector<double>(7, 0.0);
      add_vector(pointer, f.range(), 7, with, out);
    } else if constexpr (DescribedStruct<M>) {
      number_options(member, pointer, config, nullptr, out);
    }
  });
}

// The base event of every kind (in order of BodyChangeKind), with the configuration it needs;
// segment_length twice, for its two alternatives.
struct EventBase {
  arm::BodyChangeKind kind;
  nlohmann::json parameters;
  nlohmann::json config;
};

std::vector<EventBase> event_bases() {
  nlohmann::json egocentric = tiny_config();
  egocentric["task_space"] = "egocentric";
  egocentric["arm"]["shoulder_in_view"] = {0, 0, 0};  // so that a shift of 100 m stays in range
  using K = arm::BodyChangeKind;
  return {{K::kTool, {0.05, 0, 0}, tiny_config()},
          {K::kSegmentLength, {{"segment", 2}, {"length", 0.3}}, tiny_config()},
          {K::kSegmentLength, {{"segment", 2}, {"scale", 1.5}}, tiny_config()},
          {K::kJointLock, {{"joint", "q4"}, {"angle", 1.0}}, tiny_config()},
          {K::kJointGain, {{"joint", "q2"}, {"gain", 0.5}}, tiny_config()},
          {K::kJointLimits, {{"joint", "q1"}, {"min", -0.5}, {"max", 2.0}}, tiny_config()},
          {K::kSensorOffset, {0.05, 0, 0}, tiny_config()},
          {K::kSensorRotation, {{"axis", {0, 1, 0}}, {"angle", 0.1745}}, tiny_config()},
          {K::kShoulderShift, {0.05, 0, 0}, egocentric}};
}

nlohmann::json with_event(nlohmann::json config, const std::string& kind,
                          const nlohmann::json& parameters) {
  config["events"] = {{{"at", 1}, {"change", {{kind, parameters}}}}};
  return config;
}

template <typename Part>
void part_options(const EventBase& base, std::vector<NumberOption>& out,
                  std::map<std::string, std::set<std::string>>& walked,
                  std::map<std::string, std::set<std::string>>& numbers) {
  const std::string kind = arm::body_change_name(base.kind);
  const nlohmann::json config = with_event(base.config, kind, base.parameters);
  const Part part{};
  number_options(part, "/events/0/change/" + kind, config, &base.parameters, out, &walked[kind]);
  for_each_field(part, [&](const auto& member, const Field& f, auto&&...) {
    using M = std::remove_cvref_t<decltype(member)>;
    if (fields_detail::Integer<M> || is_real<M>() || is_vector3<M>()) numbers[kind].insert(f.key());
  });
}

// Every number of every event kind: the event's own (at) and its change's. Fails the test when a
// kind has no base event or a number no base event gives.
std::vector<NumberOption> event_options() {
  std::vector<NumberOption> out;
  std::map<std::string, std::set<std::string>> walked, numbers;
  const std::vector<EventBase> bases = event_bases();
  std::set<std::string> kinds;
  for (const EventBase& base : bases) {
    const std::string kind = arm::body_change_name(base.kind);
    kinds.insert(kind);
    const nlohmann::json config = with_event(base.config, kind, base.parameters);
    switch (base.kind) {
      case arm::BodyChangeKind::kTool:
      case arm::BodyChangeKind::kSensorOffset:
      case arm::BodyChangeKind::kShoulderShift:
        add_vector("/events/0/change/" + kind, arm::kVectorChangeRange, 3, config, out);
        walked[kind] = numbers[kind] = {"vector"};
        break;
      case arm::BodyChangeKind::kSegmentLength:
        part_options<arm::SegmentLengthChange>(base, out, walked, numbers);
        break;
      case arm::BodyChangeKind::kJointLock:
        part_options<arm::JointLockChange>(base, out, walked, numbers);
        break;
      case arm::BodyChangeKind::kJointGain:
        part_options<arm::JointGainChange>(base, out, walked, numbers);
        break;
      case arm::BodyChangeKind::kJointLimits:
        part_options<arm::JointLimitsChange>(base, out, walked, numbers);
        break;
      case arm::BodyChangeKind::kSensorRotation:
        part_options<arm::SensorRotationChange>(base, out, walked, numbers);
        break;
    }
  }
  // Each kind once; segment_length's `segment` from its first base only.
  std::set<std::string> seen;
  std::vector<NumberOption> unique;
  for (NumberOption& o : out) {
    if (seen.insert(o.pointer).second) unique.push_back(std::move(o));
  }
  for (int k = 0; k <= static_cast<int>(arm::BodyChangeKind::kShoulderShift); ++k) {
    const std::string kind = arm::body_change_name(static_cast<arm::BodyChangeKind>(k));
    EXPECT_EQ(kinds.count(kind), 1u) << "no base event of kind " << kind;
    EXPECT_EQ(walked[kind], numbers[kind]) << "a number of " << kind << " is not walked";
  }
  // The event's iteration.
  const EventBase& tool = bases.front();
  const BodyEvent event{};
  number_options(event, "/events/0",
                 with_event(tool.config, arm::body_change_name(tool.kind), tool.parameters),
                 nullptr, unique);
  return unique;
}

std::vector<NumberOption> all_options() {
  std::vector<NumberOption> out;
  const TrialConfig defaults;
  number_options(defaults.arm, "/arm", tiny_config(), nullptr, out);
  number_options(defaults.movement, "/movement", tiny_config(), nullptr, out, nullptr, false);
  for (NumberOption& o : event_options()) out.push_back(std::move(o));
  return out;
}

// The values to try, each once: the ends of the range (inside it), just beyond them, 0, the
// smallest subnormals, 1e154 and 1e308 and their negatives, and the non-finite ones.
std::vector<double> boundary_values(const NumberOption& o) {
  std::vector<double> values;
  const Range& r = o.range;
  if (o.integer) {
    for (const double end : {r.min, r.max}) {
      if (!std::isfinite(end)) continue;
      values.insert(values.end(), {end - 1, end, end + 1});
    }
    values.insert(values.end(), {-1, 0, 1, 2147483647.0, -2147483648.0, 9.2e18, 1.5});
  } else {
    if (r.has_min()) {
      values.push_back(r.min_open ? std::nextafter(r.min, kInf) : r.min);
      values.push_back(r.min_open ? r.min : std::nextafter(r.min, -kInf));
    }
    if (r.has_max()) {
      values.push_back(r.max_open ? std::nextafter(r.max, -kInf) : r.max);
      values.push_back(r.max_open ? r.max : std::nextafter(r.max, kInf));
    }
    values.insert(values.end(), {0.0, 5e-324, -5e-324});
  }
  values.insert(values.end(), {1e154, -1e154, 1e308, -1e308, kInf, -kInf,
                               std::numeric_limits<double>::quiet_NaN()});
  std::vector<double> out;
  for (const double v : values) {
    bool seen = false;
    for (const double w : out) seen = seen || w == v || (std::isnan(w) && std::isnan(v));
    if (!seen) out.push_back(v);
  }
  return out;
}

bool in_range(const NumberOption& o, double v) {
  if (!std::isfinite(v) || !o.range.contains(v)) return false;
  if (!o.integer) return true;
  return std::floor(v) == v && v >= -2147483648.0 && v <= 9.2e18;
}

nlohmann::json value_json(const NumberOption& o, double v) {
  if (o.integer && std::isfinite(v) && std::floor(v) == v && std::abs(v) < 9.3e18) {
    return static_cast<std::int64_t>(v);
  }
  return v;
}

nlohmann::json config_with(const NumberOption& o, double v) {
  nlohmann::json config = o.config;
  if (o.element < 0) {
    config[nlohmann::json::json_pointer(o.pointer)] = value_json(o, v);
  } else {
    nlohmann::json vector = nlohmann::json::array();
    for (int i = 0; i < o.elements; ++i) vector.push_back(i == o.element ? v : 0.0);
    config[nlohmann::json::json_pointer(o.vector_pointer)] = vector;
  }
  return config;
}

std::string label(const NumberOption& o, double v) {
  return o.pointer + " = " + format_number(v);
}

// The rules that may refuse a value in its range, because they tie it to another field: the
// pointer's end and a part of the rule. Any other refusal in range fails the walk.
struct TwoFieldRule {
  const char* pointer_end;
  const char* rule;
};
constexpr TwoFieldRule kRulesOfTwoFields[] = {
    {"/max", "must be greater than min"},                      // a min at the top of its range
    {"/locked_at", "within min and max"},                      // a lock outside the joint's limits
    {"/joint_lock/angle", "within the joint's limits"},        // the same by an event
    {"/sensor_rotation/axis", "must not be the zero vector"},  // any finite axis but zero
    {"/segment_length/segment", "names no segment"},           // the paper's arm has three
    {"/segment_length", "makes the arm invalid: /joints/"},    // scaled to more than 100 m
    {"/at", "must be below /iterations"},                      // an event after the trial's end
    {"/start/", "must be within the limits of joint"},         // a start outside the limits
};

bool two_field_refusal(const std::vector<InputProblem>& problems) {
  for (const InputProblem& p : problems) {
    bool known = false;
    for (const TwoFieldRule& r : kRulesOfTwoFields) {
      const std::string end = r.pointer_end;
      const bool ends = p.where.size() >= end.size() &&
                        (p.where.compare(p.where.size() - end.size(), end.size(), end) == 0 ||
                         (end.back() == '/' && p.where.find(end) != std::string::npos));
      known = known || (ends && p.rule.find(r.rule) != std::string::npos);
    }
    if (!known) return false;
  }
  return !problems.empty();
}

// Runs `config` as a trial to its end: every test point, curve point and movement step there,
// and finite (Trial::records() refuses anything else). Returns the failure, or "".
std::string run_cleanly(const TrialConfig& config) {
  try {
    Trial trial(config);
    const TrialRecords records = trial.run();
    if (records.tests.size() != test_iterations(config).size()) return "test points missing";
    if (records.curve.size() != static_cast<std::size_t>(config.iterations)) {
      return "curve points missing";
    }
    if (records.movement.q.rows() != config.movement.steps) return "movement steps missing";
    if (records.population.count == 0 && config.learner == LearnerKind::kXcsf) {
      return "no receptive fields";
    }
    return "";
  } catch (const std::exception& e) {
    return e.what();
  }
}

TEST(ValueBoundaries, TheWalkFindsTheArmsTheEventsAndTheMovementsNumbers) {
  std::set<std::string> pointers;
  for (const NumberOption& o : all_options()) pointers.insert(o.pointer);
  for (const char* p : {"/arm/velocity_limit",
                        "/arm/shoulder_in_view/0",
                        "/arm/tool/2",
                        "/arm/sensor_offset/1",
                        "/arm/sensor_rotation/0",
                        "/arm/joints/0/min",
                        "/arm/joints/0/max",
                        "/arm/joints/2/length",
                        "/arm/joints/6/max_velocity",
                        "/arm/joints/3/gain",
                        "/arm/joints/3/locked_at",
                        "/movement/start/6",
                        "/movement/goal/0",
                        "/movement/angle",
                        "/events/0/at",
                        "/events/0/change/tool/0",
                        "/events/0/change/segment_length/segment",
                        "/events/0/change/segment_length/length",
                        "/events/0/change/segment_length/scale",
                        "/events/0/change/joint_lock/angle",
                        "/events/0/change/joint_gain/gain",
                        "/events/0/change/joint_limits/min",
                        "/events/0/change/joint_limits/max",
                        "/events/0/change/sensor_offset/2",
                        "/events/0/change/sensor_rotation/axis/1",
                        "/events/0/change/sensor_rotation/angle",
                        "/events/0/change/shoulder_shift/0"}) {
    EXPECT_EQ(pointers.count(p), 1u) << p;
  }
  // Every number of the arm's and the events' tables has a range, but the rotation axis (any
  // finite vector but zero: only its direction counts).
  for (const NumberOption& o : all_options()) {
    if (o.pointer.find("/sensor_rotation/axis/") != std::string::npos) continue;
    EXPECT_TRUE(o.range.has_min() && o.range.has_max()) << o.pointer << " has no range";
  }
}

TEST(ValueBoundaries, EveryNumberIsRefusedByItsPointerOrRunsCleanly) {
  int runs = 0, refusals = 0, refused_in_range = 0;
  std::map<std::string, int> runs_of;  // per option
  const std::vector<NumberOption> options = all_options();
  for (const NumberOption& o : options) {
    runs_of[o.pointer] += 0;
    for (const double v : boundary_values(o)) {
      SCOPED_TRACE(label(o, v));
      const std::vector<InputProblem> problems =
          testing::problems_of([&] { trial_config_from_json(config_with(o, v)); });
      if (!in_range(o, v)) {
        ++refusals;
        EXPECT_TRUE(testing::names(problems, o.pointer, "")) << "not refused by its pointer\n"
                                                             << testing::describe(problems);
        continue;
      }
      if (!problems.empty()) {
        ++refused_in_range;
        EXPECT_TRUE(two_field_refusal(problems)) << "refused in range\n"
                                                 << testing::describe(problems);
        continue;
      }
      const TrialConfig config = trial_config_from_json(config_with(o, v));
      EXPECT_EQ(run_cleanly(config), "");
      ++runs;
      ++runs_of[o.pointer];
    }
  }
  for (const auto& [pointer, count] : runs_of) {
    EXPECT_GT(count, 0) << pointer << ": no value in its range ran";
  }
  RecordProperty("options", static_cast<int>(options.size()));
  RecordProperty("runs", runs);
  RecordProperty("refusals", refusals);
  RecordProperty("refused_in_range", refused_in_range);
  // The walk is not vacuous.
  EXPECT_GT(options.size(), 80u);
  EXPECT_GT(runs, 200);
  EXPECT_GT(refusals, 500);
  EXPECT_GT(refused_in_range, 10);
}

// The far ends that another field keeps from running in the walk run where that field allows
// them, all at once, as a study of one trial through its trial file and results.h5: joint limits
// of two full turns either way with the locks at their ends, 100 m segments, the fastest joints,
// positions at 100 m, a sensor turned by pi, the movement starting at the ends of the limits, and
// every event kind at the ends of its ranges.
TEST(ValueBoundaries, TheFarEndsRunWithTheOtherFieldsHelp) {
  const double turns = arm::kMaxJointAngle;
  nlohmann::json config = tiny_config();
  config["iterations"] = 8;
  config["task_space"] = "egocentric";
  nlohmann::json& a = config["arm"];
  for (int k = 0; k < 7; ++k) {
    a["joints"][k]["min"] = -turns;
    a["joints"][k]["max"] = turns;
  }
  a["joints"][0]["locked_at"] = turns;
  a["joints"][1]["locked_at"] = -turns;
  a["joints"][2]["length"] = arm::kMaxSegmentLength;
  a["joints"][6]["length"] = 0.1;
  a["joints"][5]["max_velocity"] = arm::kMaxVelocity;
  a["joints"][6]["max_velocity"] = 5e-324;
  a["joints"][3]["gain"] = -10;
  a["velocity_limit"] = arm::kMaxVelocity;
  a["shoulder_in_view"] = {0, 0, 0};
  a["tool"] = {100, -100, 100};
  a["sensor_offset"] = {-100, 0, 100};
  a["sensor_rotation"] = {0, -std::numbers::pi, 0};
  config["movement"]["start"] = {turns, -turns, -turns, turns, 0, -turns, turns};
  config["movement"]["goal"] = {100, -100, 100};
  config["movement"]["angle"] = -turns;
  const nlohmann::json events[] = {
      {{"segment_length", {{"segment", 2}, {"scale", 1e3}}}},   // the hand: 0.1 m to 100 m
      {{"segment_length", {{"segment", 0}, {"scale", 1e-3}}}},  // the upper arm: 100 m to 0.1 m
      {{"segment_length", {{"segment", 1}, {"length", 100}}}},  // the forearm
      {{"joint_limits", {{"joint", "q4"}, {"min", -turns}, {"max", turns}}}},
      {{"joint_lock", {{"joint", "q4"}, {"angle", -turns}}}},
      {{"joint_gain", {{"joint", "q5"}, {"gain", 10}}}},
      {{"tool", {-100, 100, -100}}},
      {{"sensor_offset", {100, -100, -100}}},
      {{"sensor_rotation", {{"axis", {1e-320, 0, 1e308}}, {"angle", -std::numbers::pi}}}},
      {{"shoulder_shift", {100, -100, 100}}},
  };
  config["events"] = nlohmann::json::array();
  for (std::size_t k = 0; k < std::size(events); ++k) {
    config["events"].push_back({{"at", 1 + static_cast<int>(k) / 2}, {"change", events[k]}});
  }
  const Manifest manifest =
      parse_manifest({{"study", "far_ends"}, {"trials", 1}, {"base", config}});
  const TrialConfig& c = manifest.experiments.front().config;
  const arm::ArmSpec last = bodies(c).back();
  EXPECT_EQ(last.joints[2].length, 0.1);
  EXPECT_EQ(last.joints[4].length, 100);
  EXPECT_EQ(last.joints[6].length, 100);
  RunOptions run;
  run.out_dir = testing::scratch_dir("value_boundaries", "far_ends", false);
  run.jobs = 1;
  run.quiet = true;
  const RunSummary summary = run_study(manifest, run);
  EXPECT_EQ(summary.done, 1);
  ASSERT_TRUE(summary.failed.empty()) << summary.failed.front().second;
  EXPECT_TRUE(summary.results_written);
  const TrialRecords records =
      read_trial_file(trial_path(run.out_dir, manifest.experiments.front().name, 0, ".h5"),
                      manifest.experiments.front())
          .records;
  EXPECT_EQ(records.tests.size(), 8u);
  EXPECT_NO_THROW(require_finite_records(records));
  // The movement started at the ends of the limits (the locked q1 and q4 at their locks).
  ASSERT_EQ(records.movement.q.rows(), 2);
  EXPECT_EQ(records.movement.q(0, 0), turns);
  EXPECT_EQ(records.movement.q(0, 1), -turns);
  EXPECT_EQ(records.movement.q(0, 3), -turns);
  EXPECT_EQ(records.movement.q(0, 5), -turns);
}

// The movement's start must lie within the limits of the body it runs on: the arm after every
// event (the movement runs after learning). Refused by the element's pointer; a start within the
// limits before the events but outside after them too, and the other way round.
TEST(ValueBoundaries, TheMovementsStartIsWithinTheLimitsOfItsBody) {
  nlohmann::json config = tiny_config();
  config["movement"]["start"] = {0, 0, 0, -0.1, 0, 0, 0.7};  // q4 below its limit 0
  auto problems = testing::problems_of([&] { trial_config_from_json(config); });
  ASSERT_EQ(problems.size(), 1u) << testing::describe(problems);
  EXPECT_EQ(problems[0].where, "/movement/start/3");
  EXPECT_NE(problems[0].rule.find("must be within the limits of joint q4 [0, 2.8] (got -0.1)"),
            std::string::npos)
      << problems[0].rule;
  // An event widens q4's limits: the same start is a posture of the body the movement runs on.
  config["events"] = {
      {{"at", 1}, {"change", {{"joint_limits", {{"joint", "q4"}, {"min", -1}, {"max", 2.8}}}}}}};
  EXPECT_TRUE(testing::problems_of([&] { trial_config_from_json(config); }).empty());
  EXPECT_EQ(run_cleanly(trial_config_from_json(config)), "");
  // One narrows q7's: the start at 0.7, valid before it, is not after it.
  config["events"].push_back(
      {{"at", 1}, {"change", {{"joint_limits", {{"joint", "q7"}, {"min", -0.5}, {"max", 0.5}}}}}});
  problems = testing::problems_of([&] { trial_config_from_json(config); });
  ASSERT_EQ(problems.size(), 1u) << testing::describe(problems);
  EXPECT_EQ(problems[0].where, "/movement/start/6");
  EXPECT_NE(problems[0].rule.find("after the events"), std::string::npos) << problems[0].rule;
  // In a manifest, by the base's pointer; a disabled movement's start is not checked.
  problems = testing::problems_of([&] {
    parse_manifest({{"study", "start"}, {"trials", 1}, {"base", config}});
  });
  EXPECT_TRUE(testing::names(problems, "/base/movement/start/6", "within the limits"))
      << testing::describe(problems);
  config["movement"]["enabled"] = false;
  EXPECT_TRUE(testing::problems_of([&] { trial_config_from_json(config); }).empty());
  // A locked joint's start may be anywhere within its limits: it starts at its lock angle.
  config = tiny_config();
  config["events"] = {{{"at", 1}, {"change", {{"joint_lock", {{"joint", "q4"}, {"angle", 1.0}}}}}}};
  config["movement"]["start"] = {0, 0, 0, 2.0, 0, 0, 0};
  const TrialConfig locked = trial_config_from_json(config);
  Trial trial(locked);
  const TrialRecords records = trial.run();
  EXPECT_EQ(records.movement.q(0, 3), 1.0);
}

}  // namespace
}  // namespace xcsfarm::engine
