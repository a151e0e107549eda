#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_runner.hpp"

namespace xcsfarm::testing {
namespace {

const std::string kConfigs = std::string(XCSFARM_SOURCE_DIR) + "/configs/arms/";

TEST(ArmCommand, PrintsKinematicsAtAPosture) {
  const CliResult r = run_cli("arm --q=0,0,0,0,0,0,0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["cartesian"][0].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["cartesian"][1].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(j["cartesian"][2].get<double>(), 0.0, 1e-12);
  ASSERT_EQ(j["egocentric"].size(), 3u);
  ASSERT_EQ(j["jacobian_cartesian"].size(), 3u);
  ASSERT_EQ(j["jacobian_egocentric"].size(), 3u);
  for (const auto& row : j["jacobian_cartesian"]) EXPECT_EQ(row.size(), 7u);
  EXPECT_DOUBLE_EQ(j["limits"]["q4"]["max"].get<double>(), 2.8);
  EXPECT_TRUE(j["within_limits"].get<bool>());
}

TEST(ArmCommand, ElbowCheckValueFromAFile) {
  const CliResult r =
      run_cli("arm --arm " + kConfigs + "paper7.json --q 0,0,0,1.5707963267948966,0,0,0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["cartesian"][0].get<double>(), 0.40, 1e-12);
  EXPECT_NEAR(j["cartesian"][2].get<double>(), -0.60, 1e-12);
}

TEST(ArmCommand, ReducedArmTakesOneAnglePerActiveJoint) {
  const CliResult r = run_cli("arm --arm " + kConfigs + "paper2dof.json --q 0.5,1.0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["joints"], nlohmann::json({"q1", "q4"}));
  for (const auto& row : j["jacobian_egocentric"]) EXPECT_EQ(row.size(), 2u);
}

TEST(ArmCommand, WarnsOutsideTheLimits) {
  const CliResult r = run_cli("arm --q 0,0,0,-1,0,0,0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(nlohmann::json::parse(r.out)["within_limits"].get<bool>());
  EXPECT_NE(r.err.find("outside the joint limits"), std::string::npos);
}

struct BadCase {
  std::string args;
  std::string expected;  // a part of stderr that names the field
};

void expect_bad_input(const BadCase& c) {
  const CliResult r = run_cli(c.args);
  EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
  EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\nstderr: " << r.err;
  EXPECT_TRUE(r.out.empty()) << c.args;
}

TEST(ArmCommand, BadAnglesExitWithCodeTwo) {
  for (const BadCase& c : std::vector<BadCase>{
           {"arm --q 0,0,0", "--q: needs one angle per active joint: 7"},
           {"arm --q 0,0,0,x,0,0,0", "--q element 4: is not a number"},
           {"arm --q 0,0,0,nan,0,0,0", "--q element 4: must be a finite number"},
           {"arm --q 0,0,0,1e999,0,0,0", "--q element 4: must be a finite number"},
           {"arm --q 0,,0,0,0,0,0", "--q element 2: is empty"},
           {"arm --q 0,0,0,0,0,0,0,0", "(got 8)"},
           {"arm", "--q is required"},
           {"arm --q 0,0 --arm nosucharm", "--arm: is neither a readable arm file"},
       }) {
    expect_bad_input(c);
  }
}

TEST(ArmCommand, BadArmFilesExitWithCodeTwo) {
  const std::string joint_tail = R"(, "length": 1.0}]})";
  const std::string min_max = write_temp(
      "min_max.json", R"({"joints": [{"name": "a", "axis": "x", "min": 2, "max": 1)" + joint_tail);
  const std::string length =
      write_temp("length.json",
                 R"({"joints": [{"name": "a", "axis": "x", "min": 0, "max": 1, "length": -0.5}]})");
  const std::string zero = write_temp(
      "zero.json", R"({"joints": [{"name": "a", "axis": "x", "min": 0, "max": 1, "length": 0}]})");
  const std::string axis = write_temp(
      "axis.json", R"({"joints": [{"name": "a", "axis": "w", "min": 0, "max": 1)" + joint_tail);
  const std::string syntax = write_temp("syntax.json", "{\"joints\": [\n  {\"name\": 1,,}\n]}");
  const std::string empty = write_temp("empty.json", "");
  for (const BadCase& c : std::vector<BadCase>{
           {"arm --arm " + min_max + " --q 0.5",
            min_max + ": /joints/0/max: must be greater than min"},
           {"arm --arm " + length + " --q 0.5", "/joints/0/length: must be in [0, 100] (got -0.5)"},
           {"arm --arm " + zero + " --q 0.5",
            "/joints: segment lengths must add up to more than 0"},
           {"arm --arm " + axis + " --q 0.5", "/joints/0/axis: must be one of x, y, z"},
           {"arm --arm " + syntax + " --q 0.5", "line 2"},
           {"arm --arm " + empty + " --q 0.5", empty + ": invalid JSON"},
       }) {
    expect_bad_input(c);
  }
}

TEST(ReachCommand, OracleReachesThePapersGoal) {
  for (const std::string space : {"cartesian", "egocentric"}) {
    const CliResult r = run_cli("reach --task-space " + space + " --steps 600");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    ASSERT_TRUE(j["reached_at"].is_number()) << r.out;
    EXPECT_LT(j["reached_at"].get<int>(), 300);
    EXPECT_LT(j["final_distance"].get<double>(), 1e-3);
    EXPECT_LE(j["max_commanded_velocity"].get<double>(), 0.01 + 1e-12);
  }
}

TEST(ReachCommand, BadFlagsExitWithCodeTwo) {
  for (const BadCase& c : std::vector<BadCase>{
           {"reach --task-space polar", "--task-space: must be one of cartesian, egocentric"},
           {"reach --prefer q9=1", "--prefer: names no active joint"},
           {"reach --goal 1,2", "--goal: needs 3"},
           {"reach --steps 0", "--steps"},
           {"reach --bogus", "bogus"},
       }) {
    expect_bad_input(c);
  }
}

TEST(Cli, HelpAndVersionExitZero) {
  EXPECT_EQ(run_cli("--help").exit_code, 0);
  EXPECT_EQ(run_cli("arm --help").exit_code, 0);
  EXPECT_EQ(run_cli("--version").exit_code, 0);
  EXPECT_EQ(run_cli("").exit_code, 2);
}

}  // namespace
}  // namespace xcsfarm::testing
