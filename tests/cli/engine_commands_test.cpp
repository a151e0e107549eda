// End-to-end runs of xcsf-arm trial, validate and fit on tiny inputs, and their bad-input paths.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>

#include "tests/cli/cli_runner.hpp"

namespace xcsfarm::testing {
namespace {

void expect_bad(const std::string& args, const std::string& expected) {
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_NE(r.err.find(expected), std::string::npos) << args << "\nstderr: " << r.err;
  EXPECT_TRUE(r.out.empty()) << args;
}

TEST(TrialCommand, OracleTrialPrintsItsTestPoints) {
  const CliResult r =
      run_cli("trial --learner oracle --iterations 2000 --test-interval 1000 --test-tasks 50");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_GE(j["final_reach"].get<double>(), 0.99);
  ASSERT_EQ(j["tests"].size(), 2u);
  EXPECT_EQ(j["tests"][1]["iteration"], 2000);
  EXPECT_EQ(j["learner"], "oracle");
  EXPECT_FALSE(j.contains("evolution"));  // no GA behind the oracle
}

TEST(TrialCommand, XcsfTrialWritesRecords) {
  const std::string records = write_temp("records.json", "");
  const CliResult r = run_cli(
      "trial --population 100 --iterations 1000 --test-interval 500 --test-tasks 20 --records " +
      records);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json out = nlohmann::json::parse(r.out);
  EXPECT_LE(out["micro"].get<int>(), 100);
  const nlohmann::json& evo = out["evolution"];
  EXPECT_GE(evo["covering_events"].get<int>(), 1);
  EXPECT_EQ(evo["offspring_subsumed"].get<int>() + evo["offspring_merged"].get<int>() +
                evo["offspring_inserted"].get<int>(),
            2 * evo["ga_events"].get<int>());
  EXPECT_GE(evo["mean_match_set"].get<double>(), 1.0);
  const nlohmann::json rec = nlohmann::json::parse(read_file(records));
  EXPECT_EQ(rec["curve"].size(), 1u);  // one point per 1,000 iterations
  EXPECT_EQ(rec["config"]["xcsf"]["max_population"], 100);
  EXPECT_EQ(rec["extents"].size(), rec["population"]["numerosity"].size());
}

TEST(TrialCommand, BadConfigurationsNameTheField) {
  expect_bad("trial --task-space polar", "/task_space: must be one of cartesian, egocentric");
  expect_bad("trial --iterations 1500", "/iterations: must be a multiple of /test/interval");
  expect_bad("trial --population 0", "/xcsf/max_population");
  const std::string config = write_temp("trial_bad.json", R"({"test": {"tasks": "many"}})");
  expect_bad("trial --config " + config, "/test/tasks: must be an integer");
  expect_bad("trial --config /nonexistent/trial.json", "/nonexistent/trial.json");
  // A problem is named by the file that holds the value, or by the flag that set it.
  const std::string odd = write_temp("trial_odd.json", R"({"iterations": 1500})");
  expect_bad("trial --config " + odd, odd + ": /iterations: must be a multiple of /test/interval");
  expect_bad("trial --config " + config + " --population 0", "--population: /xcsf/max_population");
}

// Integer flags are taken exactly: CLI11 2.1 alone clamped a 64-bit value that overflows to the
// type's limit (and an int64 --seed above 2^63 - 1 ran as 2^63 - 1), and reads "-1" as 2^64 - 1
// for an unsigned flag.
TEST(TrialCommand, IntegerFlagsAreTakenExactly) {
  const std::string oracle =
      "trial --learner oracle --iterations 1000 --test-interval 1000 "
      "--test-tasks 5 ";
  const CliResult r = run_cli(oracle + "--seed 18446744073709551615");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["seed"].get<std::uint64_t>(), 18446744073709551615u);
  const CliResult plus = run_cli(oracle + "--seed +9223372036854775808");
  ASSERT_EQ(plus.exit_code, 0) << plus.err;
  EXPECT_EQ(nlohmann::json::parse(plus.out)["seed"].get<std::uint64_t>(), 9223372036854775808u);
  // Decimal, whatever the leading zeros (CLI11 alone reads 010 as octal 8).
  const CliResult zeros = run_cli(oracle + "--seed 010");
  ASSERT_EQ(zeros.exit_code, 0) << zeros.err;
  EXPECT_EQ(nlohmann::json::parse(zeros.out)["seed"].get<std::uint64_t>(), 10u);
  for (const std::string& bad :
       {std::string("--seed 18446744073709551616"), std::string("--seed -1"),
        std::string("--seed 1e3"), std::string("--seed 12x")}) {
    expect_bad(oracle + bad, "--seed: must be a whole number in [0, 18446744073709551615]");
  }
  expect_bad(oracle + "--seed 18446744073709551616", "(got \"18446744073709551616\")");
  expect_bad("trial --iterations 99999999999999999999",
             "--iterations: must be a whole number in [-9223372036854775808, "
             "9223372036854775807] (got \"99999999999999999999\")");
  expect_bad("trial --population 9223372036854775808", "--population: must be a whole number");
  expect_bad("trial --test-tasks 1.5", "--test-tasks: must be a whole number");
  expect_bad("fit --train a.csv --test b.csv --seed -1", "--seed: must be a whole number");
  expect_bad("fit --train a.csv --test b.csv --iterations 1e5", "--iterations: must be a whole");
  expect_bad("reach --seed 18446744073709551616", "--seed: must be a whole number");
  expect_bad("reach --steps 0x10", "--steps: must be a whole number in [-2147483648, 2147483647]");
  expect_bad("reach --switch-at 99999999999", "--switch-at: must be a whole number");
}

TEST(ValidateCommand, PrintsTheExpandedExperiments) {
  const std::string manifest =
      write_temp("manifest.json", R"({"study": "demo", "trials": 3, "base": {"iterations": 20000},
          "sweep": {"/task_space": ["cartesian", "egocentric"]}})");
  const CliResult r = run_cli("validate " + manifest);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("task_space-cartesian"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("task_space-egocentric"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("total: 6 trials, 120000 learning iterations"), std::string::npos) << r.out;
}

TEST(ValidateCommand, ListsEveryProblem) {
  const std::string manifest =
      write_temp("bad_manifest.json", R"({"study": "../x", "trials": 0, "tpyo": 1})");
  const CliResult r = run_cli("validate " + manifest);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("/study: must be safe"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/trials: must be in [1, 100000]"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("/tpyo: unknown key"), std::string::npos) << r.err;
  const std::string syntax = write_temp("syntax_manifest.json", "{\"study\": \"x\",\n}");
  expect_bad("validate " + syntax, "line 2");
}

std::string linear_csv(const std::string& name) {
  std::string text = "x1,y1\n";
  for (int i = 0; i <= 50; ++i) {
    const double x = i / 50.0;
    text += std::to_string(x) + "," + std::to_string(0.5 * x + 0.1) + "\n";
  }
  return write_temp(name, text);
}

// The options reference and the schema come from the engine's own option descriptions: every
// group is there, an experimental switch is named as such, and a retired key is accepted.
TEST(ReferenceCommands, OptionsAndSchemaDescribeEveryOption) {
  const CliResult options = run_cli("options --json");
  ASSERT_EQ(options.exit_code, 0) << options.err;
  const nlohmann::json rows = nlohmann::json::parse(options.out);
  std::map<std::string, nlohmann::json> by_pointer;
  for (const auto& row : rows) by_pointer[row["pointer"].get<std::string>()] = row;
  ASSERT_TRUE(by_pointer.count("/xcsf/eps0"));
  EXPECT_EQ(by_pointer["/xcsf/eps0"]["group"], "paper");
  EXPECT_EQ(by_pointer["/xcsf/eps0"]["default"], "0.001");
  EXPECT_EQ(by_pointer["/xcsf/eps0"]["allowed"], "> 0");
  EXPECT_EQ(by_pointer["/xcsf/young_field_gate"]["group"], "experimental");
  EXPECT_EQ(by_pointer["/test/interval"]["unit"], "iterations");
  const CliResult experimental = run_cli("options --group experimental");
  ASSERT_EQ(experimental.exit_code, 0);
  EXPECT_NE(experimental.out.find("/noise/basis"), std::string::npos);
  EXPECT_EQ(experimental.out.find("/xcsf/eps0"), std::string::npos);
  expect_bad("options --group bogus", "--group: must be one of paper, protocol, engine");

  const CliResult schema = run_cli("schema");
  ASSERT_EQ(schema.exit_code, 0) << schema.err;
  const nlohmann::json s = nlohmann::json::parse(schema.out);
  const nlohmann::json& xcsf = s["$defs"]["xcsf"]["properties"];
  EXPECT_EQ(xcsf["max_population"]["minimum"], 1);
  EXPECT_EQ(xcsf["max_population"]["maximum"], 2147483647);
  EXPECT_TRUE(xcsf["stats_window"]["deprecated"].get<bool>());
  EXPECT_TRUE(s["properties"]["sweep"]["properties"].contains("/xcsf/young_field_gate"));
  // A retired key is accepted (and ignored) by the engine, as the schema says.
  const std::string manifest =
      write_temp("retired.json", R"({"study": "r", "base": {"xcsf": {"stats_window": 500}}})");
  EXPECT_EQ(run_cli("validate '" + manifest + "'").exit_code, 0);
}

TEST(FitCommand, LearnsALinearFunction) {
  const std::string data = linear_csv("linear.csv");
  const CliResult r = run_cli("fit --train " + data + " --test " + data + " --iterations 2000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_LT(j["test_mae"].get<double>(), 0.01);
  EXPECT_GE(j["macro"].get<int>(), 1);
  EXPECT_TRUE(j.contains("seconds"));
  EXPECT_GE(j["evolution"]["ga_events"].get<int>(), 1);
  // The training error of the last 1,000 samples: small once the function is learnt.
  EXPECT_GE(j["recent_mae"].get<double>(), 0.0);
  EXPECT_LT(j["recent_mae"].get<double>(), 0.05);
}

// Spreadsheets save "CSV UTF-8" with a byte order mark: it is no part of the first column's name
// (which would then not start with x, and the column would not be an input).
TEST(FitCommand, IgnoresAUtf8ByteOrderMark) {
  const std::string plain = linear_csv("plain.csv");
  const std::string marked = write_temp("marked.csv", "\xEF\xBB\xBF" + read_file(plain));
  const CliResult r = run_cli("fit --train " + marked + " --test " + plain + " --iterations 2000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(nlohmann::json::parse(r.out)["test_mae"].get<double>(), 0.01);
}

TEST(FitCommand, BadCsvsNameRowAndColumn) {
  const std::string good = linear_csv("good.csv");
  const std::string ragged = write_temp("ragged.csv", "x1,x2,y1\n0.1,0.2,0.3\n0.4,0.5\n");
  const std::string text = write_temp("text.csv", "x1,x2,y1\n0.1,abc,0.3\n");
  const std::string no_y = write_temp("no_y.csv", "x1,x2\n0.1,0.2\n");
  const std::string empty = write_temp("empty.csv", "");
  expect_bad("fit --train " + ragged + " --test " + good, ragged + ":3: has 2 cells");
  expect_bad("fit --train " + text + " --test " + good, text + ":2:2: column \"x2\"");
  expect_bad("fit --train " + no_y + " --test " + good, "no output columns");
  expect_bad("fit --train " + empty + " --test " + good, empty + ": is empty");
  expect_bad("fit --train /nonexistent.csv --test " + good, "/nonexistent.csv");
}

// A trial file of the previous release (tests/data/previous_release/): its own test
// configuration gives its final test point; a --test file changes it; a change to what was learnt
// is refused with exit 2 and nothing written.
TEST(RetestCommand, RetestsAStoredTrialFile) {
  const std::string trial = std::string(XCSFARM_SOURCE_DIR) +
                            "/tests/data/previous_release/study/trials/cartesian/trial-000.h5";
  const CliResult own = run_cli("retest " + trial);
  ASSERT_EQ(own.exit_code, 0) << own.err;
  const nlohmann::json j = nlohmann::json::parse(own.out);
  ASSERT_EQ(j.size(), 1u);
  EXPECT_EQ(j[0]["experiment"], "cartesian");
  EXPECT_EQ(j[0]["trial"], 0);
  EXPECT_EQ(j[0]["reach"], j[0]["stored_reach"]);
  EXPECT_EQ(j[0]["path_efficiency"], j[0]["stored_path_efficiency"]);
  EXPECT_EQ(j[0]["tasks"], 20);

  const std::string changes =
      write_temp("retest_changes.json", R"({"test": {"tasks": 30, "max_steps": 50}})");
  const std::string out = write_temp("retest_out.h5", "");
  std::remove(out.c_str());
  const std::string tasks = out + ".tasks.csv";
  const CliResult changed = run_cli("retest " + trial + " --test " + changes + " --out " + out +
                                    " --tasks " + tasks + " --jobs 2");
  ASSERT_EQ(changed.exit_code, 0) << changed.err;
  EXPECT_EQ(nlohmann::json::parse(changed.out)[0]["tasks"], 30);
  EXPECT_FALSE(read_file(out).empty());
  const std::string csv = read_file(tasks);
  EXPECT_EQ(csv.rfind("experiment,trial,task,reached,steps,path_efficiency,models,"
                      "jacobian_error,x1,x2,x3,x4,x5,x6,x7\n",
                      0),
            0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 31);  // the header and 30 tasks

  const std::string learnt = write_temp("retest_learnt.json", R"({"iterations": 100})");
  const std::string none = out + ".none";
  const CliResult refused = run_cli("retest " + trial + " --test " + learnt + " --out " + none);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find(learnt + ": /iterations"), std::string::npos) << refused.err;
  EXPECT_TRUE(refused.out.empty());
  EXPECT_NE(std::system(("test -e " + none).c_str()), 0) << "a refused retest wrote " << none;
  expect_bad("retest /nonexistent/results.h5", "/nonexistent/results.h5");
  expect_bad("retest " + changes, "not an HDF5 file");
}

// A change whose problem lies at a stored value (a cross rule) is named by the key its file
// holds, with the stored value's pointer in the rule.
TEST(RetestCommand, ARefusedChangeIsNamedByTheKeyItsFileHolds) {
  const std::string trial = std::string(XCSFARM_SOURCE_DIR) +
                            "/tests/data/previous_release/study/trials/cartesian/trial-000.h5";
  const std::string changes = write_temp("retest_interval.json", R"({"test": {"interval": 7}})");
  expect_bad("retest " + trial + " --test " + changes,
             changes + ": /test/interval: makes the stored configuration invalid: /iterations");
}

TEST(RetestCommand, ADirectoryAndAStudyWithNoTrialDoneAreRefusedWithTheReason) {
  const std::string dir = ::testing::TempDir() + "/retest_empty_" + std::to_string(getpid());
  std::system(("rm -rf '" + dir + "'").c_str());
  const std::string manifest =
      write_temp("retest_empty.json", R"({"study": "empty", "trials": 2, "base": {"iterations": 100,
        "record_interval": 100, "test": {"interval": 100, "tasks": 2}}})");
  ASSERT_EQ(run_cli("slurm " + manifest + " --out " + dir).exit_code, 0);
  expect_bad("retest " + dir, dir + ": is a directory, not a file");
  ASSERT_EQ(run_cli("merge " + dir).exit_code, 0);
  expect_bad("retest " + dir + "/results.h5", "holds no finished trial");
  std::system(("rm -rf '" + dir + "'").c_str());
}

}  // namespace
}  // namespace xcsfarm::testing
