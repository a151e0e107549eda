// The bad-input corpus (tests/data/bad/, listed in its cases.tsv) run through the real binary:
// every manifest, arm file, CSV and XCSF options file of it must make its command exit with code
// 2 (not 1, not a signal, not a timeout), name the offending field or file position on stderr,
// print nothing on stdout and create nothing on disk.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <string>
#include <vector>

#include "tests/cli/cli_runner.hpp"

namespace xcsfarm::testing {
namespace {

namespace fs = std::filesystem;

const std::string kDataDir = XCSFARM_BAD_INPUT_DIR;

// Seconds a command may take; far more than any of them needs, even under sanitizers.
constexpr int kTimeoutSeconds = 60;

struct Case {
  std::string kind;  // manifest, arm, fit-train, fit-test or fit-config
  std::string file;  // in kDataDir
  std::vector<std::string> expected;
  int line = 0;  // in cases.tsv
};

// What gtest prints for a parameter: "manifest m_empty.json", not its bytes.
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.kind << " " << c.file;
}

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t tab = line.find('\t', start);
    fields.push_back(line.substr(start, tab == std::string::npos ? tab : tab - start));
    if (tab == std::string::npos) return fields;
    start = tab + 1;
  }
}

// The lines of cases.tsv that are neither blank nor comments.
std::vector<Case> load_cases() {
  std::ifstream in(kDataDir + "/cases.tsv");
  std::vector<Case> cases;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields = split_tabs(line);
    Case c{fields[0], fields.size() > 1 ? fields[1] : "", {}, number};
    if (fields.size() > 2) c.expected.assign(fields.begin() + 2, fields.end());
    cases.push_back(std::move(c));
  }
  return cases;
}

std::string quoted(const std::string& s) {
  return "'" + s + "'";
}

// Runs the binary with `args` in `dir` under a timeout; stderr goes to a file outside `dir`.
CliResult run_in(const std::string& dir, const std::string& args, const std::string& err_path) {
  const std::string command = "cd " + quoted(dir) + " && exec timeout -k 5 " +
                              std::to_string(kTimeoutSeconds) + " " + quoted(XCSFARM_CLI) + " " +
                              args + " 2>" + quoted(err_path);
  return run_shell(command, err_path);
}

// Every path under `dir`, relative to it.
std::set<std::string> listing(const std::string& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    out.insert(fs::relative(e.path(), dir).string());
  }
  return out;
}

std::string describe_exit(int code) {
  if (code == 124) return "124 (timed out after " + std::to_string(kTimeoutSeconds) + " s)";
  if (code > 128)
    return std::to_string(code) + " (killed by signal " + std::to_string(code - 128) + ")";
  return std::to_string(code);
}

class BadInput : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    root_ = fs::path(::testing::TempDir()) /
            ("bad_input_" + std::to_string(::getpid()) + "_" + GetParam().file);
    fs::remove_all(root_);
    work_ = (root_ / "work").string();
    fs::create_directories(work_);
    good_csv_ = work_ + "/good.csv";
    std::ofstream(good_csv_) << "x1,x2,y1\n0.1,0.2,0.3\n0.5,0.6,0.7\n0.9,0.1,0.4\n";
  }
  void TearDown() override { fs::remove_all(root_); }

  // The command lines that feed the case's file to the CLI.
  std::vector<std::string> commands() const {
    const Case& c = GetParam();
    const std::string file = quoted(kDataDir + "/" + c.file), good = quoted(good_csv_);
    if (c.kind == "manifest") {
      return {"run " + file + " --out " + quoted(work_ + "/out"), "validate " + file,
              "slurm " + file + " --out " + quoted(work_ + "/out")};
    }
    if (c.kind == "arm") {
      const std::string wrapper = work_ + "/uses_arm.json";
      // A study of a second, should the arm be accepted.
      const nlohmann::json base = {{"arm", kDataDir + "/" + c.file},
                                   {"iterations", 1000},
                                   {"test", {{"interval", 1000}, {"tasks", 5}}},
                                   {"xcsf", {{"max_population", 50}}}};
      std::ofstream(wrapper) << nlohmann::json{
          {"study", "s"},
          {"trials", 1},
          {"base", base}}.dump();
      return {"arm --arm " + file + " --q 0", "validate " + quoted(wrapper),
              "run " + quoted(wrapper) + " --out " + quoted(work_ + "/out")};
    }
    if (c.kind == "fit-train") return {"fit --train " + file + " --test " + good};
    if (c.kind == "fit-test") return {"fit --train " + good + " --test " + file};
    if (c.kind == "fit-config") {
      return {"fit --train " + good + " --test " + good + " --config " + file};
    }
    ADD_FAILURE() << "cases.tsv line " << c.line << ": unknown kind \"" << c.kind << "\"";
    return {};
  }

  fs::path root_;
  std::string work_, good_csv_;
};

TEST_P(BadInput, ExitsTwoNamingTheProblemAndCreatesNothing) {
  const Case& c = GetParam();
  ASSERT_FALSE(c.expected.empty()) << "cases.tsv line " << c.line << " expects no message";
  for (const std::string& args : commands()) {
    const std::set<std::string> before = listing(work_), corpus = listing(kDataDir);
    const CliResult r = run_in(work_, args, (root_ / "stderr.txt").string());
    EXPECT_EQ(r.exit_code, 2) << args << "\nexit code " << describe_exit(r.exit_code)
                              << "\nstderr: " << r.err;
    for (std::string text : c.expected) {
      if (const auto at = text.find("{file}"); at != std::string::npos) {
        text.replace(at, 6, kDataDir + "/" + c.file);
      }
      EXPECT_NE(r.err.find(text), std::string::npos)
          << args << "\nexpected on stderr: " << text << "\nstderr: " << r.err;
    }
    EXPECT_EQ(r.out, "") << args;
    EXPECT_FALSE(fs::exists(work_ + "/out")) << args;
    EXPECT_EQ(listing(work_), before) << args << ": created files in the working directory";
    EXPECT_EQ(listing(kDataDir), corpus) << args << ": created files next to the case";
  }
}

// A readable test name per case: the file name, characters other than A-Z a-z 0-9 as '_'.
std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string name = info.param.file;
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(load_cases()), case_name);

TEST(BadInputCorpus, ListsEveryFileOnceAndHasAtLeast40Cases) {
  const std::vector<Case> cases = load_cases();
  EXPECT_GE(cases.size(), 40u);
  std::set<std::string> listed;
  for (const Case& c : cases) {
    EXPECT_TRUE(listed.insert(c.file).second) << c.file << " is listed twice";
    EXPECT_TRUE(fs::is_regular_file(kDataDir + "/" + c.file))
        << "cases.tsv line " << c.line << ": no file " << c.file;
  }
  for (const auto& e : fs::directory_iterator(kDataDir)) {
    const std::string name = e.path().filename().string();
    if (name == "cases.tsv") continue;
    EXPECT_EQ(listed.count(name), 1u) << name << " is not listed in cases.tsv";
  }
}

}  // namespace
}  // namespace xcsfarm::testing
