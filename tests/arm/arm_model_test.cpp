#include "arm/arm_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "arm/arm_json.hpp"
#include "tests/support/input_problems.hpp"

namespace xcsfarm::arm {
namespace {

using testing::describe;
using testing::names;
using testing::problems_of;

TEST(ArmModel, PaperArm) {
  const ArmModel model(paper7_spec());
  EXPECT_EQ(model.dof(), 7);
  EXPECT_DOUBLE_EQ(model.length(), 1.0);
  EXPECT_DOUBLE_EQ(model.centre()[3], 1.4);  // the elbow's centre (Fig. 9 caption)
  EXPECT_DOUBLE_EQ(model.range()[0], 3.9);
  EXPECT_DOUBLE_EQ(model.max_velocity()[6], 0.01);
}

TEST(ArmModel, NormaliseRoundTrips) {
  const ArmModel model(paper7_spec());
  EXPECT_NEAR((model.normalise(model.lower())).norm(), 0.0, 1e-15);
  EXPECT_NEAR((model.normalise(model.upper()) - JointVector::Ones(7)).norm(), 0.0, 1e-15);
  JointVector q = model.centre();
  q[0] = 0.3;
  EXPECT_NEAR((model.denormalise(model.normalise(q)) - q).norm(), 0.0, 1e-15);
}

TEST(ArmModel, ReducedArms) {
  const ArmModel two(builtin_arm("paper2dof"));
  EXPECT_EQ(two.dof(), 2);
  EXPECT_EQ(two.active_joint(0).name, "q1");
  EXPECT_EQ(two.active_joint(1).name, "q4");
  EXPECT_EQ(two.active_index("q4"), 1);
  EXPECT_EQ(two.active_index("q2"), -1);
  const ArmModel three(builtin_arm("paper3dof"));
  EXPECT_EQ(three.dof(), 3);
  EXPECT_EQ(three.active_joint(1).name, "q2");
  EXPECT_THROW(with_active_joints(paper7_spec(), {"q9"}), InputError);
  EXPECT_THROW(with_active_joints(paper7_spec(), {}), InputError);
}

TEST(ArmModel, ValidationNamesEveryProblem) {
  ArmSpec spec = paper7_spec();
  spec.joints[0].min = 3.0;      // min > max
  spec.joints[2].length = -0.4;  // negative segment
  spec.joints[4].name = "q1";    // duplicate
  spec.velocity_limit = 0.0;
  const auto problems = validate(spec);
  EXPECT_TRUE(names(problems, "/joints/0/max", "greater than min")) << describe(problems);
  EXPECT_TRUE(names(problems, "/joints/2/length", "must be in [0, 100]")) << describe(problems);
  EXPECT_TRUE(names(problems, "/joints/4/name", "duplicates")) << describe(problems);
  EXPECT_TRUE(names(problems, "/velocity_limit", "must be in (0, 3.14")) << describe(problems);
  EXPECT_THROW(ArmModel{spec}, InputError);
}

TEST(ArmModel, RejectsArmsWithoutActiveJointsOrLength) {
  ArmSpec spec = paper7_spec();
  for (auto& j : spec.joints) j.active = false;
  EXPECT_TRUE(names(validate(spec), "/joints", "active joint"));
  spec = paper7_spec();
  for (auto& j : spec.joints) j.length = 0;
  EXPECT_TRUE(names(validate(spec), "/joints", "more than 0"));
  spec.joints.clear();
  EXPECT_TRUE(names(validate(spec), "/joints", "1 to 16"));
}

TEST(ArmJson, RoundTrip) {
  const ArmSpec spec = builtin_arm("paper3dof");
  const ArmSpec back = arm_spec_from_json(to_json(spec));
  EXPECT_EQ(to_json(back), to_json(spec));
}

TEST(ArmJson, ReadsATool) {
  nlohmann::json j = to_json(paper7_spec());
  j["tool"] = {0.10, 0.0, -0.02};
  const ArmSpec spec = arm_spec_from_json(j);
  ASSERT_TRUE(spec.tool.has_value());
  EXPECT_EQ(*spec.tool, Eigen::Vector3d(0.10, 0.0, -0.02));
  EXPECT_EQ(arm_spec_from_json(to_json(spec)).tool, spec.tool);
  EXPECT_FALSE(paper7_spec().tool.has_value());           // none unless given
  EXPECT_FALSE(to_json(paper7_spec()).contains("tool"));  // and no key: hashes are unchanged
}

// The shipped configs equal the built-in arms.
TEST(ArmJson, ShippedConfigsEqualBuiltins) {
  for (const std::string name : {"paper7", "paper2dof", "paper3dof"}) {
    const ArmSpec file =
        load_arm_file(std::string(XCSFARM_SOURCE_DIR) + "/configs/arms/" + name + ".json");
    EXPECT_EQ(to_json(file), to_json(builtin_arm(name))) << name;
  }
  // And the generated chains beyond seven joints: like the paper's arm, about 1 m long.
  for (const int joints : {10, 14}) {
    const std::string name = "chain" + std::to_string(joints);
    const ArmSpec file =
        load_arm_file(std::string(XCSFARM_SOURCE_DIR) + "/configs/arms/" + name + ".json");
    EXPECT_EQ(to_json(file), to_json(chain_spec(joints))) << name;
    const ArmModel arm(file);
    EXPECT_EQ(arm.dof(), joints);
    EXPECT_NEAR(arm.length(), 1.0, 1e-12);
  }
}

TEST(ArmJson, DefaultsApply) {
  const nlohmann::json j = nlohmann::json::parse(R"({"joints": [
      {"name": "a", "axis": "z", "min": -1, "max": 1, "length": 0.5}]})");
  const ArmSpec spec = arm_spec_from_json(j);
  EXPECT_DOUBLE_EQ(spec.velocity_limit, 0.01);
  EXPECT_TRUE(spec.joints[0].active);
  EXPECT_EQ(ArmModel(spec).dof(), 1);
}

TEST(ArmJson, BadInputNamesTheField) {
  struct Case {
    const char* json;
    const char* where;
    const char* rule;
  };
  const Case cases[] = {
      {R"({"joints": [{"name": "a", "axis": "w", "min": 0, "max": 1}]})", "/joints/0/axis",
       "one of x, y, z"},
      {R"({"joints": [{"name": "a", "axis": "x", "min": 2, "max": 1, "length": 1}]})",
       "/joints/0/max", "greater than min"},
      {R"({"joints": [{"name": "a", "axis": "x", "min": 0, "max": 1, "length": -1}]})",
       "/joints/0/length", "must be in [0, 100] (got -1)"},
      {R"({"joints": [{"name": "a", "axis": "x", "min": "0", "max": 1}]})", "/joints/0/min",
       "must be a number"},
      {R"({"joints": [{"name": "a", "axis": "x", "min": 0, "max": 1, "lenght": 1}]})",
       "/joints/0/lenght", "unknown key"},
      {R"({"joints": [{"axis": "x", "min": 0, "max": 1}]})", "/joints/0/name", "required"},
      {R"({"joints": 3})", "/joints", "array"},
      {R"({"velocity_limit": -1, "joints": []})", "/velocity_limit", "must be in (0, 3.14"},
      {R"({"shoulder_in_view": [1, 2], "joints": []})", "/shoulder_in_view", "3 elements"},
      {R"({"tool": [0.1, 0], "joints": []})", "/tool", "3 elements"},
      {R"({"tool": "0.1", "joints": []})", "/tool", "array"},
      {R"({"jonits": []})", "/jonits", "unknown key"},
      {R"([1, 2])", "/", "must be an object"},
  };
  for (const Case& c : cases) {
    const auto problems = problems_of([&] { arm_spec_from_json(nlohmann::json::parse(c.json)); });
    EXPECT_TRUE(names(problems, c.where, c.rule)) << c.json << "\n" << describe(problems);
  }
}

TEST(ArmJson, FileErrorsNameThePath) {
  const auto missing = problems_of([] { load_arm_file("/nonexistent/arm.json"); });
  ASSERT_EQ(missing.size(), 1u);
  EXPECT_EQ(missing[0].where, "/nonexistent/arm.json");
  const std::string path = ::testing::TempDir() + "/bad_arm.json";
  std::ofstream(path) << "{\"joints\": [\n  {\"name\": \"a\",}\n]}";
  const auto syntax = problems_of([&] { load_arm_file(path); });
  ASSERT_EQ(syntax.size(), 1u);
  EXPECT_EQ(syntax[0].where, path);
  EXPECT_NE(syntax[0].rule.find("line 2"), std::string::npos) << syntax[0].rule;
}

// Every number of an arm has a physical range (arm/arm_model.hpp, the option tables): beyond it
// a value is refused by its own JSON pointer (a vector's component by the component's), however
// large. These values used to be accepted and put NaN or inf into the results.
TEST(ArmRanges, ValuesBeyondTheirRangesAreRefusedByPointer) {
  struct Case {
    const char* pointer;  // where the value goes
    double value;
    const char* where;  // what the refusal names
    const char* rule;
  };
  const Case cases[] = {
      {"/tool", 1e154, "/tool/0", "must be in [-100, 100] (got 1e+154)"},
      {"/tool", -100.5, "/tool/0", "must be in [-100, 100]"},
      {"/sensor_offset", 1e308, "/sensor_offset/0", "must be in [-100, 100]"},
      {"/shoulder_in_view", -1e308, "/shoulder_in_view/0", "must be in [-100, 100]"},
      {"/sensor_rotation", 3.2, "/sensor_rotation/0", "must be in [-3.14"},
      {"/velocity_limit", 3.2, "/velocity_limit", "must be in (0, 3.14"},
      {"/velocity_limit", 1e308, "/velocity_limit", "must be in (0, 3.14"},
      {"/joints/2/length", 100.5, "/joints/2/length", "must be in [0, 100]"},
      {"/joints/2/length", 1e154, "/joints/2/length", "must be in [0, 100]"},
      {"/joints/0/min", -1e308, "/joints/0/min", "must be in [-12.56"},
      {"/joints/0/max", 12.6, "/joints/0/max", "must be in [-12.56"},
      {"/joints/3/max_velocity", 4, "/joints/3/max_velocity", "must be in (0, 3.14"},
      {"/joints/3/locked_at", 1e300, "/joints/3/locked_at", "must be in [-12.56"},
      {"/joints/3/gain", 1e154, "/joints/3/gain", "must be in [-10, 10]"},
  };
  for (const Case& c : cases) {
    nlohmann::json j = to_json(paper7_spec());
    const nlohmann::json::json_pointer at(c.pointer);
    const bool vector = std::string(c.where) != c.pointer;
    j[at] = vector ? nlohmann::json::array({c.value, 0, 0}) : nlohmann::json(c.value);
    const auto problems = problems_of([&] { arm_spec_from_json(j); });
    EXPECT_TRUE(names(problems, c.where, c.rule)) << c.pointer << " = " << c.value << "\n"
                                                  << describe(problems);
    // Built in code, the same arm is refused by validate() at the field.
    ArmSpec spec = paper7_spec();
    if (std::string(c.pointer) == "/tool") spec.tool = Eigen::Vector3d(c.value, 0, 0);
    if (std::string(c.pointer) == "/sensor_offset") {
      spec.sensor_offset = Eigen::Vector3d(c.value, 0, 0);
    }
    if (std::string(c.pointer) == "/shoulder_in_view") spec.shoulder_in_view = {c.value, 0, 0};
    if (std::string(c.pointer) == "/velocity_limit") spec.velocity_limit = c.value;
    if (std::string(c.pointer) == "/joints/2/length") spec.joints[2].length = c.value;
    if (std::string(c.pointer) == "/joints/0/min") spec.joints[0].min = c.value;
    if (std::string(c.pointer) == "/joints/0/max") spec.joints[0].max = c.value;
    if (std::string(c.pointer) == "/joints/3/locked_at") spec.joints[3].locked_at = c.value;
    if (std::string(c.pointer) == "/joints/3/gain") spec.joints[3].gain = c.value;
    if (std::string(c.pointer) == "/joints/3/max_velocity") spec.joints[3].max_velocity = c.value;
    if (std::string(c.pointer) == "/sensor_rotation") {
      spec.sensor_rotation = Eigen::Vector3d(c.value, 0, 0);
    }
    EXPECT_TRUE(names(validate(spec), c.pointer, "")) << c.pointer << " = " << c.value << "\n"
                                                      << describe(validate(spec));
  }
}

TEST(ArmRanges, TheEndsOfTheRangesAreAccepted) {
  ArmSpec spec = paper7_spec();
  spec.joints[0].min = -kMaxJointAngle;
  spec.joints[0].max = kMaxJointAngle;
  spec.joints[0].locked_at = kMaxJointAngle;
  spec.joints[1].locked_at = spec.joints[1].min;
  spec.joints[2].length = kMaxSegmentLength;
  spec.joints[4].length = 0;
  spec.velocity_limit = kMaxVelocity;
  spec.joints[5].max_velocity = kMaxVelocity;
  spec.joints[6].max_velocity = std::nextafter(0.0, 1.0);
  spec.joints[3].gain = -10;
  spec.tool = Eigen::Vector3d(kMaxCoordinate, -kMaxCoordinate, kMaxCoordinate);
  spec.sensor_offset = Eigen::Vector3d(-kMaxCoordinate, 0, kMaxCoordinate);
  spec.shoulder_in_view = {kMaxCoordinate, kMaxCoordinate, -kMaxCoordinate};
  spec.sensor_rotation = Eigen::Vector3d(0, -std::numbers::pi, 0);
  EXPECT_TRUE(validate(spec).empty()) << describe(validate(spec));
  EXPECT_TRUE(problems_of([&] { arm_spec_from_json(to_json(spec)); }).empty());
}

// The tool, the sensor offset and the shoulder's place in the view are at most 100 arm lengths
// long (ArmModel::length(), the sum of the segment lengths): relative to the arm.
TEST(ArmRanges, PositionsAreAtMostAHundredArmLengthsLong) {
  ArmSpec spec = paper7_spec();  // 1 m long
  spec.tool = Eigen::Vector3d(100, 0, 0);
  spec.sensor_offset = Eigen::Vector3d(0, 0, -100);
  spec.shoulder_in_view = {0, 100, 0};
  EXPECT_TRUE(validate(spec).empty()) << describe(validate(spec));
  spec.tool = Eigen::Vector3d(60, 60, 60);             // each component in range, 103.9 m long
  spec.sensor_offset = Eigen::Vector3d(0, 99.9, 4.5);  // 100.001 m
  spec.shoulder_in_view = {-80, 0, -80};
  auto problems = validate(spec);
  EXPECT_EQ(problems.size(), 3u) << describe(problems);
  EXPECT_TRUE(names(problems, "/tool", "at most 100 arm lengths long")) << describe(problems);
  EXPECT_TRUE(names(problems, "/sensor_offset", "at most 100 arm lengths")) << describe(problems);
  EXPECT_TRUE(names(problems, "/shoulder_in_view", "the arm's 1 m")) << describe(problems);
  // A millimetre arm: the paper's shoulder, 18 cm from the centre of view, is too far.
  spec = paper7_spec();
  for (JointSpec& j : spec.joints) j.length /= 1000;
  problems = validate(spec);
  ASSERT_EQ(problems.size(), 1u) << describe(problems);
  EXPECT_EQ(problems[0].where, "/shoulder_in_view");
  spec.shoulder_in_view = {0.05, -0.05, 0};
  EXPECT_TRUE(validate(spec).empty()) << describe(validate(spec));
  // And from JSON, by the field's pointer.
  nlohmann::json j = to_json(paper7_spec());
  j["tool"] = {99, 20, 0};
  EXPECT_TRUE(names(problems_of([&] { arm_spec_from_json(j); }), "/tool", "100 arm lengths"));
}

}  // namespace
}  // namespace xcsfarm::arm
