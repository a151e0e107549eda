// The bad-input corpus (tests/data/bad/, listed in its cases.tsv) run through the real binary:
// every manifest, arm file, CSV and XCSF options file of it must make its command exit with code
// 2 (not 1, not a signal, not a timeout), name the offending field or file position on stderr,
// print nothing on stdout and create nothing on disk.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <string>
#include <utility>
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

std::string sh_quote(const std::string& s) {
  return "'" + s + "'";
}

// Runs the binary with `args` in `dir` under a timeout; stderr goes to a file outside `dir`.
// `shell` (e.g. "ulimit -n 100 && ") runs before it.
CliResult run_in(const std::string& dir, const std::string& args, const std::string& err_path,
                 const std::string& shell = "") {
  const std::string command = "cd " + sh_quote(dir) + " && " + shell + "exec timeout -k 5 " +
                              std::to_string(kTimeoutSeconds) + " " + sh_quote(XCSFARM_CLI) + " " +
                              args + " 2>" + sh_quote(err_path);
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
    const std::string file = sh_quote(kDataDir + "/" + c.file), good = sh_quote(good_csv_);
    if (c.kind == "manifest") {
      return {"run " + file + " --out " + sh_quote(work_ + "/out"), "validate " + file,
              "slurm " + file + " --out " + sh_quote(work_ + "/out")};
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
      return {"arm --arm " + file + " --q 0", "validate " + sh_quote(wrapper),
              "run " + sh_quote(wrapper) + " --out " + sh_quote(work_ + "/out")};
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

// Runs `args` in `work` and requires what every refusal must do: exit code 2, every text of
// `expected` on stderr, nothing on stdout, nothing created in `work` (no "out" directory either)
// or in the corpus directory.
void expect_refused(const std::string& work, const std::string& args,
                    const std::vector<std::string>& expected, const std::string& shell = "") {
  const std::set<std::string> before = listing(work), corpus = listing(kDataDir);
  const std::string err_path = fs::path(work).parent_path() / "stderr.txt";
  const CliResult r = run_in(work, args, err_path, shell);
  EXPECT_EQ(r.exit_code, 2) << args << "\nexit code " << describe_exit(r.exit_code)
                            << "\nstderr: " << r.err;
  for (const std::string& text : expected) {
    EXPECT_NE(r.err.find(text), std::string::npos)
        << args << "\nexpected on stderr: " << text << "\nstderr: " << r.err;
  }
  EXPECT_EQ(r.out, "") << args;
  EXPECT_FALSE(fs::exists(work + "/out")) << args;
  EXPECT_EQ(listing(work), before) << args << ": created files in the working directory";
  EXPECT_EQ(listing(kDataDir), corpus) << args << ": created files next to the case";
}

TEST_P(BadInput, ExitsTwoNamingTheProblemAndCreatesNothing) {
  const Case& c = GetParam();
  ASSERT_FALSE(c.expected.empty()) << "cases.tsv line " << c.line << " expects no message";
  std::vector<std::string> expected;
  for (std::string text : c.expected) {
    if (const auto at = text.find("{file}"); at != std::string::npos) {
      text.replace(at, 6, kDataDir + "/" + c.file);
    }
    expected.push_back(text);
  }
  for (const std::string& args : commands()) expect_refused(work_, args, expected);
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

// Input that no file of the corpus can be: a directory, a device, a file beyond the size limit,
// and flags.
class BadInputBeyondTheCorpus : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::path(::testing::TempDir()) /
            ("bad_input_" + std::to_string(::getpid()) + "_" + test->name());
    fs::remove_all(root_);
    work_ = (root_ / "work").string();
    fs::create_directories(work_);
    good_csv_ = work_ + "/good.csv";
    std::ofstream(good_csv_) << "x1,x2,y1\n0.1,0.2,0.3\n0.5,0.6,0.7\n0.9,0.1,0.4\n";
    manifest_ = work_ + "/tiny.json";
    std::ofstream(manifest_) << R"({"study": "s", "trials": 3, "base": {"iterations": 1000,
        "test": {"interval": 1000, "tasks": 5}, "xcsf": {"max_population": 50}}})";
  }
  void TearDown() override { fs::remove_all(root_); }

  // The three commands that read a manifest, on `path`.
  std::vector<std::string> manifest_commands(const std::string& path) const {
    const std::string out = sh_quote(work_ + "/out");
    return {"run " + sh_quote(path) + " --out " + out, "validate " + sh_quote(path),
            "slurm " + sh_quote(path) + " --out " + out};
  }

  fs::path root_;
  std::string work_, good_csv_, manifest_;
};

TEST_F(BadInputBeyondTheCorpus, ADirectoryIsNamedAsOne) {
  const std::string dir = kDataDir;  // any existing directory
  for (const std::string& args : manifest_commands(dir)) {
    expect_refused(work_, args, {dir + ": is a directory, not a manifest"});
  }
  expect_refused(work_, "trial --config " + sh_quote(dir),
                 {dir + ": is a directory, not a trial configuration"});
  expect_refused(work_, "arm --arm " + sh_quote(dir) + " --q 0",
                 {"--arm: names a directory, not an arm file"});
  expect_refused(work_, "fit --train " + sh_quote(dir) + " --test " + sh_quote(good_csv_),
                 {dir + ": is a directory, not a CSV file"});
  expect_refused(work_,
                 "fit --train " + sh_quote(good_csv_) + " --test " + sh_quote(good_csv_) +
                     " --config " + sh_quote(dir),
                 {dir + ": is a directory, not an options file"});
}

TEST_F(BadInputBeyondTheCorpus, DevZeroIsReadOnlyToTheSizeLimit) {
  // Endless input: read to limit + 1 bytes, then refused with the limit (it used to be read until
  // std::bad_alloc, 2 GB later).
  const std::string json_limit = "is larger than the size limit of 16 MiB (16777216 bytes)";
  for (const std::string& args : manifest_commands("/dev/zero")) {
    expect_refused(work_, args, {"/dev/zero: " + json_limit + " for a manifest"});
  }
  expect_refused(work_, "trial --config /dev/zero",
                 {"/dev/zero: " + json_limit + " for a trial configuration"});
  expect_refused(work_,
                 "fit --train " + sh_quote(good_csv_) + " --test " + sh_quote(good_csv_) +
                     " --config /dev/zero",
                 {"/dev/zero: " + json_limit + " for an options file"});
  expect_refused(work_, "fit --train /dev/zero --test " + sh_quote(good_csv_),
                 {"/dev/zero: is larger than the size limit of 256 MiB (268435456 bytes) for a "
                  "CSV file"});
}

TEST_F(BadInputBeyondTheCorpus, FilesBeyondTheSizeLimitAreRefusedAndFilesAtItRead) {
  constexpr std::uintmax_t kLimit = 16u << 20;
  // Sparse files one byte beyond the limit: refused by their size, unread.
  const std::string big_manifest = work_ + "/big_manifest.json";
  const std::string big_arm = work_ + "/big_arm.json";
  std::ofstream(big_manifest) << "{}";
  std::ofstream(big_arm) << "{}";
  fs::resize_file(big_manifest, kLimit + 1);
  fs::resize_file(big_arm, kLimit + 1);
  const std::string uses_big_arm = work_ + "/uses_big_arm.json";
  std::ofstream(uses_big_arm)
      << nlohmann::json{{"study", "s"}, {"trials", 1}, {"base", {{"arm", "big_arm.json"}}}}.dump();
  const std::string limit_text = "is larger than the size limit of 16 MiB (16777216 bytes)";
  for (const std::string& args : manifest_commands(big_manifest)) {
    expect_refused(work_, args, {big_manifest + ": " + limit_text + " for a manifest"});
  }
  for (const std::string& args : manifest_commands(uses_big_arm)) {
    expect_refused(work_, args, {"/base/arm: arm file " + big_arm + ": " + limit_text});
  }
  expect_refused(work_, "arm --arm " + sh_quote(big_arm) + " --q 0",
                 {big_arm + ": " + limit_text + " for an arm file"});
  // A manifest of exactly the limit (padded with spaces) is read.
  const std::string at_limit = work_ + "/at_limit.json";
  {
    std::string text = R"({"study": "s", "trials": 1, "base": {"iterations": 1000,
        "test": {"interval": 1000, "tasks": 5}, "xcsf": {"max_population": 50}}})";
    text.resize(kLimit, ' ');
    std::ofstream(at_limit) << text;
  }
  ASSERT_EQ(fs::file_size(at_limit), kLimit);
  const CliResult r =
      run_in(work_, "validate " + sh_quote(at_limit), (root_ / "stderr.txt").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST_F(BadInputBeyondTheCorpus, RangeErrorsOfFlagsStateTheRangeInWords) {
  const std::string run = "run " + sh_quote(manifest_) + " --out " + sh_quote(work_ + "/out") + " ";
  const std::string fit =
      "fit --train " + sh_quote(good_csv_) + " --test " + sh_quote(good_csv_) + " ";
  const std::pair<std::string, std::string> cases[] = {
      {run + "--jobs -1", "--jobs: must be in [0, 1024] (0: all cores; got -1)"},
      {run + "--jobs 5000", "--jobs: must be in [0, 1024] (0: all cores; got 5000)"},
      {run + "--checkpoint-every 0", "--checkpoint-every: must be at least 1 (got 0)"},
      {run + "--trials 0-25",
       "--trials: \"0-25\" goes beyond the last trial (use indices and ranges such as 0,3,5-9; "
       "the study has 3 trials, indices 0 to 2)"},
      {run + "--trials 2-1", "--trials: \"2-1\" ends before it starts"},
      {run + "--trials 1,-2", "--trials: \"-2\" is negative: trial indices start at 0"},
      // Refused at once: the range is not expanded first.
      {run + "--trials 0-999999999", "--trials: \"0-999999999\" goes beyond the last trial"},
      {"slurm " + sh_quote(manifest_) + " --out " + sh_quote(work_ + "/out") +
           " --cpus-per-task 5000",
       "--cpus-per-task: must be in [1, 1024] (each task's --jobs; got 5000)"},
      {fit + "--iterations 0", "--iterations: must be in [1, 1000000000000] (got 0)"},
      {fit + "--iterations 10000000000000",
       "--iterations: must be in [1, 1000000000000] (got 10000000000000)"},
      {"reach --steps 0", "--steps: must be in [1, 10000000] (got 0)"},
      {"reach --steps 10000001", "--steps: must be in [1, 10000000] (got 10000001)"},
  };
  for (const auto& [args, message] : cases) {
    expect_refused(work_, args, {message});
    // No bound printed as a double (CLI11's own range checks print DBL_MAX).
    const CliResult r = run_in(work_, args, (root_ / "stderr.txt").string());
    EXPECT_EQ(r.err.find("179769313"), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(r.err.find(".000000"), std::string::npos) << args << ": " << r.err;
  }
}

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
