#include "arm/arm_model.hpp"

#include <gtest/gtest.h>

#include <fstream>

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
  EXPECT_TRUE(names(problems, "/joints/2/length", "at least 0")) << describe(problems);
  EXPECT_TRUE(names(problems, "/joints/4/name", "duplicates")) << describe(problems);
  EXPECT_TRUE(names(problems, "/velocity_limit", "greater than 0")) << describe(problems);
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
       "/joints/0/length", "at least 0"},
      {R"({"joints": [{"name": "a", "axis": "x", "min": "0", "max": 1}]})", "/joints/0/min",
       "must be a number"},
      {R"({"joints": [{"name": "a", "axis": "x", "min": 0, "max": 1, "lenght": 1}]})",
       "/joints/0/lenght", "unknown key"},
      {R"({"joints": [{"axis": "x", "min": 0, "max": 1}]})", "/joints/0/name", "required"},
      {R"({"joints": 3})", "/joints", "array"},
      {R"({"velocity_limit": -1, "joints": []})", "/velocity_limit", "greater than 0"},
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

}  // namespace
}  // namespace xcsfarm::arm
