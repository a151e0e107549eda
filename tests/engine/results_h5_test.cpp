#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/checksum.hpp"
#include "core/errors.hpp"
#include "engine/files.hpp"
#include "engine/results.hpp"
#include "engine/trial.hpp"
#include "engine/trial_file.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

// 2 experiments x 3 trials: the oracle (empty population; 1,000 iterations, one test point) and
// XCSF (2,000 iterations, two test points, four curve points) with the single movement, so that
// every group of the layout is written. Small, because Debug builds under sanitizers run a
// learning iteration in about a millisecond.
constexpr char kManifest[] = R"({
  "study": "tiny", "seed": 7, "trials": 3,
  "base": {"iterations": 2000, "record_interval": 500, "xcsf": {"max_population": 50},
           "test": {"interval": 1000, "tasks": 20, "max_steps": 60}},
  "experiments": [
    {"name": "oracle", "config": {"learner": "oracle", "iterations": 1000}},
    {"name": "xcsf", "config": {"movement": {"enabled": true, "steps": 40, "switch_at": 20}}}]})";

const Manifest& manifest() {
  static const Manifest m = parse_manifest(nlohmann::json::parse(kManifest), XCSFARM_SOURCE_DIR);
  return m;
}

const Experiment& experiment(const std::string& name) {
  for (const Experiment& e : manifest().experiments) {
    if (e.name == name) return e;
  }
  throw std::logic_error("no experiment " + name);
}

// One real trial per experiment (its trial 0, run once per test binary); the other trials are
// copies with shifted reach shares, errors and times, so that quantiles over trials are not
// trivial while the suite stays fast under sanitizers.
const TrialRecords& records(const std::string& name, int trial) {
  static std::map<std::pair<std::string, int>, TrialRecords> cache;
  auto [it, fresh] = cache.try_emplace({name, trial});
  if (!fresh) return it->second;
  if (trial == 0) {
    TrialConfig c = experiment(name).config;
    c.seed = trial_seed(manifest(), experiment(name), 0);
    it->second = Trial(c).run();
    return it->second;
  }
  TrialRecords r = records(name, 0);
  for (TestPoint& p : r.tests) {
    p.result.reach_share = std::fmod(p.result.reach_share + 0.37 * trial, 1.0);
  }
  for (CurvePoint& c : r.curve) c.mean_error *= 1.0 + trial;
  r.seconds += trial;
  it->second = std::move(r);
  return it->second;
}

// ---- Bit-for-bit comparison ---------------------------------------------------------------------

template <typename T>
void expect_same_bits(const std::vector<T>& a, const std::vector<T>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  if (!a.empty()) {
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(T)), 0) << what;
  }
}

void expect_same_bits(const Rows& a, const Rows& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  if (a.size() > 0) {
    EXPECT_EQ(std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * 8), 0) << what;
  }
}

void expect_same_bits(double a, double b, const std::string& what) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a), std::bit_cast<std::uint64_t>(b)) << what;
}

void expect_bit_identical(const TrialRecords& a, const TrialRecords& b) {
  ASSERT_EQ(a.tests.size(), b.tests.size());
  for (std::size_t i = 0; i < a.tests.size(); ++i) {
    const TestResult &x = a.tests[i].result, &y = b.tests[i].result;
    EXPECT_EQ(a.tests[i].iteration, b.tests[i].iteration);
    EXPECT_EQ(x.tasks, y.tasks);
    EXPECT_EQ(x.reached, y.reached);
    expect_same_bits(x.reach_share, y.reach_share, "reach_share");
    expect_same_bits(x.path_efficiency, y.path_efficiency, "path_efficiency");
    expect_same_bits(x.path_efficiency_all, y.path_efficiency_all, "path_efficiency_all");
    expect_same_bits(x.mean_steps, y.mean_steps, "mean_steps");
  }
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].iteration, b.curve[i].iteration);
    EXPECT_EQ(a.curve[i].macro, b.curve[i].macro);
    EXPECT_EQ(a.curve[i].micro, b.curve[i].micro);
    expect_same_bits(a.curve[i].mean_error, b.curve[i].mean_error, "mean_error");
    expect_same_bits(a.curve[i].learning_share, b.curve[i].learning_share, "learning_share");
  }
  const ReceptiveFields &p = a.population, &q = b.population;
  EXPECT_EQ(p.count, q.count);
  EXPECT_EQ(p.attributes, q.attributes);
  ASSERT_EQ(p.columns.size(), q.columns.size());
  for (std::size_t c = 0; c < p.columns.size(); ++c) {
    const FieldColumn &x = p.columns[c], &y = q.columns[c];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.shape, y.shape) << x.name;
    EXPECT_EQ(x.integer, y.integer) << x.name;
    expect_same_bits(x.reals, y.reals, x.name);
    expect_same_bits(x.integers, y.integers, x.name);
  }
  expect_same_bits(a.movement.q, b.movement.q, "movement q");
  expect_same_bits(a.movement.cartesian, b.movement.cartesian, "movement cartesian");
  expect_same_bits(a.movement.egocentric, b.movement.egocentric, "movement egocentric");
  expect_same_bits(a.movement.distance, b.movement.distance, "movement distance");
  EXPECT_EQ(a.movement.switch_at, b.movement.switch_at);
  EXPECT_EQ(a.movement.reached_at, b.movement.reached_at);
  expect_same_bits(a.seconds, b.seconds, "seconds");
}

// ---- Reading results.h5 directly ----------------------------------------------------------------

struct H5Array {
  std::vector<hsize_t> dims;
  std::vector<double> data;
  double at(hsize_t i, hsize_t j) const { return data[i * dims[1] + j]; }
};

H5Array read_doubles(const std::string& file, const std::string& dataset) {
  H5Array a;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, dataset.c_str(), H5P_DEFAULT);
  const hid_t s = H5Dget_space(d);
  a.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, a.dims.data(), nullptr);
  hsize_t n = 1;
  for (const hsize_t k : a.dims) n *= k;
  a.data.resize(n);
  if (n > 0) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, a.data.data());
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return a;
}

long long read_int_attribute(const std::string& file, const std::string& name) {
  long long value = -1;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t a = H5Aopen(f, name.c_str(), H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_LLONG, &value);
  H5Aclose(a);
  H5Fclose(f);
  return value;
}

// Writes the engine's seal (the checksum in the 512-byte user block, engine/hdf5.cpp) for the
// file's present bytes, as the engine would have: a forged but well-formed file.
void reseal(const std::string& file) {
  std::string bytes = read_file(file);
  char text[64];
  std::snprintf(text, sizeof text, "xcsf-arm fnv1a64 %016llx\n",
                static_cast<unsigned long long>(fnv1a64(std::string_view(bytes).substr(512))));
  bytes.replace(0, std::strlen(text), text);
  std::ofstream(file, std::ios::binary) << bytes;
}

// Changes an integer root attribute through HDF5 (which breaks the seal), then reseals when asked.
void set_int_attribute(const std::string& file, const std::string& name, int value,
                       bool resealed = true) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t a = H5Aopen(f, name.c_str(), H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, &value);
  H5Aclose(a);
  H5Fclose(f);
  if (resealed) reseal(file);
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<double> numbers_of(const std::string& line) {
  std::vector<double> out;
  std::stringstream in(line);
  for (std::string cell; std::getline(in, cell, ',');) {
    out.push_back(std::strtod(cell.c_str(), nullptr));
  }
  return out;
}

bool have_h5diff() {
  return std::system("command -v h5diff > /dev/null 2>&1") == 0;
}

// h5diff's exit code: 0 same, 1 different, 2 an error.
int h5diff(const std::string& a, const std::string& b, bool exclude_timing = true) {
  const std::string command = std::string("h5diff -q ") +
                              (exclude_timing ? "--exclude-path /timing " : "") + a + " " + b +
                              " > /dev/null 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

class ResultsH5 : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("xcsfarm-results-" + std::string(info->name()) + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // Writes the given trials of the tiny study into the study directory.
  void write_trials(const std::string& name, const std::vector<int>& trials) const {
    for (const int t : trials) {
      write_trial_file(trial_result_path(dir_.string(), name, t), manifest(), experiment(name), t,
                       records(name, t));
    }
  }
  std::vector<std::string> leftovers() const {
    std::vector<std::string> tmp;
    for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
      if (entry.path().extension() == ".tmp") tmp.push_back(entry.path().string());
    }
    return tmp;
  }

  fs::path dir_;
};

TEST(TrialResultPath, PadsTheTrialToThreeDigits) {
  EXPECT_EQ(trial_result_path("results/s", "n500", 7), "results/s/trials/n500/trial-007.h5");
  EXPECT_EQ(trial_result_path("d", "e", 1234), "d/trials/e/trial-1234.h5");
}

// Hyndman-Fan type 7 by hand: h = (n - 1) p, interpolate between the neighbours of floor(h).
TEST(Type7Quantile, MatchesHandComputedValues) {
  const std::vector<double> three{1.0, 2.0, 3.0};  // h = 0, 0.5, 1, 1.5, 2
  EXPECT_EQ(type7_quantile(three, 0.0), 1.0);
  EXPECT_EQ(type7_quantile(three, 0.25), 1.5);
  EXPECT_EQ(type7_quantile(three, 0.5), 2.0);
  EXPECT_EQ(type7_quantile(three, 0.75), 2.5);
  EXPECT_EQ(type7_quantile(three, 1.0), 3.0);
  const std::vector<double> four{1.0, 2.0, 4.0, 10.0};  // h = 0, 0.75, 1.5, 2.25, 3
  EXPECT_EQ(type7_quantile(four, 0.25), 1.75);
  EXPECT_EQ(type7_quantile(four, 0.5), 3.0);
  EXPECT_EQ(type7_quantile(four, 0.75), 5.5);
  EXPECT_EQ(type7_quantile(four, 1.0), 10.0);
  EXPECT_EQ(type7_quantile({0.25}, 0.75), 0.25);
}

TEST_F(ResultsH5, TrialFilesRoundTripBitIdentically) {
  for (const char* name : {"oracle", "xcsf"}) {
    const std::string file = trial_result_path(dir_.string(), name, 1);
    write_trial_file(file, manifest(), experiment(name), 1, records(name, 1));
    EXPECT_TRUE(fs::exists(file));
    expect_bit_identical(read_trial_file(file, experiment(name)).records, records(name, 1));
  }
  EXPECT_EQ(records("oracle", 1).population.count, 0);
  EXPECT_GT(records("xcsf", 1).population.count, 0);
  EXPECT_GT(records("xcsf", 1).movement.q.rows(), 0);
  EXPECT_TRUE(leftovers().empty());
}

TEST_F(ResultsH5, H5diffSeesOnlyWhatIsOutsideTiming) {
  if (!have_h5diff()) GTEST_SKIP() << "h5diff is not on PATH";
  TrialRecords same = records("xcsf", 0);
  same.seconds += 1.0;
  TrialRecords other = records("xcsf", 0);
  other.tests[1].result.path_efficiency =
      std::nextafter(other.tests[1].result.path_efficiency, 2.0);
  write_trial_file(path("a.h5"), manifest(), experiment("xcsf"), 0, records("xcsf", 0));
  write_trial_file(path("b.h5"), manifest(), experiment("xcsf"), 0, same);
  write_trial_file(path("c.h5"), manifest(), experiment("xcsf"), 0, other);
  EXPECT_EQ(h5diff(path("a.h5"), path("b.h5")), 0);
  EXPECT_EQ(h5diff(path("a.h5"), path("b.h5"), false), 1);  // the time differs
  EXPECT_EQ(h5diff(path("a.h5"), path("c.h5")), 1);         // one ulp of one value differs
  // h5diff skips empty datasets; the sizes stated as attributes still tell the files apart.
  TrialRecords empty = records("xcsf", 0);
  ReceptiveFields& p = empty.population;
  p.count = 0;
  for (FieldColumn& c : p.columns) {
    c.reals.clear();
    c.integers.clear();
  }
  write_trial_file(path("d.h5"), manifest(), experiment("xcsf"), 0, empty);
  EXPECT_EQ(h5diff(path("a.h5"), path("d.h5")), 1);
}

// Every object of a written file, the root group included, carries no access, modification, change
// or birth time: the same records give the same bytes in any second.
std::vector<std::string> objects_with_times(const std::string& file) {
  std::vector<std::string> timed;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Ovisit2(
      f, H5_INDEX_NAME, H5_ITER_NATIVE,
      [](hid_t, const char* name, const H5O_info_t* info, void* out) -> herr_t {
        if (info->atime != 0 || info->mtime != 0 || info->ctime != 0 || info->btime != 0) {
          static_cast<std::vector<std::string>*>(out)->push_back(name);
        }
        return 0;
      },
      &timed, H5O_INFO_TIME);
  H5Fclose(f);
  return timed;
}

TEST_F(ResultsH5, NoObjectCarriesATime) {
  write_trials("xcsf", {0});
  write_trials("oracle", {0});
  const std::string out = path("results.h5");
  write_results(dir_.string(), manifest(), out);
  EXPECT_EQ(objects_with_times(out), std::vector<std::string>{});
  EXPECT_EQ(objects_with_times(trial_result_path(dir_.string(), "xcsf", 0)),
            std::vector<std::string>{});
}

TEST_F(ResultsH5, FullMergeHoldsEverySeriesAndItsQuantiles) {
  write_trials("oracle", {0, 1, 2});
  write_trials("xcsf", {0, 1, 2});
  const std::string out = path("results.h5");
  const MergeReport report = write_results(dir_.string(), manifest(), out);
  EXPECT_EQ(report.present, 6);
  EXPECT_EQ(report.expected, 6);
  EXPECT_TRUE(report.missing.empty());
  EXPECT_EQ(read_int_attribute(out, "complete"), 1);
  const H5Array reach = read_doubles(out, "/experiments/xcsf/reach");
  ASSERT_EQ(reach.dims, (std::vector<hsize_t>{3, 2}));
  const H5Array q = read_doubles(out, "/experiments/xcsf/reach_quantiles");
  ASSERT_EQ(q.dims, (std::vector<hsize_t>{5, 2}));
  for (hsize_t j = 0; j < 2; ++j) {
    std::vector<double> column{reach.at(0, j), reach.at(1, j), reach.at(2, j)};
    EXPECT_EQ(column[1], records("xcsf", 1).tests[j].result.reach_share);
    std::sort(column.begin(), column.end());
    EXPECT_EQ(q.at(2, j), column[1]);
    EXPECT_EQ(q.at(1, j), type7_quantile(column, 0.25));
  }
  const H5Array macro = read_doubles(out, "/experiments/xcsf/macro");
  EXPECT_EQ(macro.dims, (std::vector<hsize_t>{3, 4}));
  EXPECT_EQ(read_doubles(out, "/experiments/oracle/reach").dims, (std::vector<hsize_t>{3, 1}));
  EXPECT_EQ(read_doubles(out, "/experiments/xcsf/populations/trial-002/centres").dims,
            (std::vector<hsize_t>{static_cast<hsize_t>(records("xcsf", 2).population.count), 7}));
  EXPECT_EQ(read_doubles(out, "/experiments/xcsf/movement/trial-001/q").dims,
            (std::vector<hsize_t>{40, 7}));
  EXPECT_TRUE(leftovers().empty());
  if (have_h5diff()) {
    write_results(dir_.string(), manifest(), path("again.h5"));
    EXPECT_EQ(h5diff(out, path("again.h5")), 0);
  }
  // For tests/python/check_results.py: XCSFARM_KEEP_RESULTS=DIR keeps a copy.
  if (const char* keep = std::getenv("XCSFARM_KEEP_RESULTS"); keep != nullptr) {
    fs::create_directories(keep);
    fs::copy_file(out, fs::path(keep) / "results.h5", fs::copy_options::overwrite_existing);
    std::printf("kept %s/results.h5\n", keep);
  }
}

// Three and four trials with chosen reach shares at the first test point, through the merge.
TEST_F(ResultsH5, MergedQuantilesAreType7) {
  nlohmann::json source = nlohmann::json::parse(kManifest);
  source["trials"] = 4;
  const Manifest four = parse_manifest(source, XCSFARM_SOURCE_DIR);
  const Experiment& e = four.experiments[0];
  const double shares[4] = {0.4, 0.1, 1.0, 0.2};  // sorted 0.1 0.2 0.4 1.0
  for (int t = 0; t < 4; ++t) {
    TrialRecords r = records("oracle", 0);
    r.tests[0].result.reach_share = shares[t];
    write_trial_file(trial_result_path(dir_.string(), e.name, t), four, e, t, r);
  }
  const auto row_of = [&](const std::string& csv) {
    const std::vector<std::string> lines = lines_of(csv);
    EXPECT_EQ(lines.size(), 2u);  // header + 1 test point
    return numbers_of(lines.at(1));
  };
  write_results(dir_.string(), four, path("four.h5"));
  export_csv(path("four.h5"), path("csv4"));
  const std::vector<double> q4 = row_of(path("csv4/oracle_reach.csv"));
  const std::vector<double> want4{1000, 0.1, 0.175, 0.3, 0.55, 1.0};  // h = 0, .75, 1.5, 2.25, 3
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(q4[i], want4[i], 1e-15) << i;
  fs::remove(trial_result_path(dir_.string(), e.name, 3));  // 0.1 0.4 1.0 left
  write_results(dir_.string(), four, path("three.h5"));
  export_csv(path("three.h5"), path("csv3"));
  const std::vector<double> q3 = row_of(path("csv3/oracle_reach.csv"));
  const std::vector<double> want3{1000, 0.1, 0.25, 0.4, 0.7, 1.0};  // h = 0, .5, 1, 1.5, 2
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(q3[i], want3[i], 1e-15) << i;
}

TEST_F(ResultsH5, PartialMergeReportsMissingTrialsAsNaNRows) {
  write_trials("oracle", {0, 2});
  write_trials("xcsf", {1});
  const std::string out = path("results.h5");
  const MergeReport report = write_results(dir_.string(), manifest(), out);
  EXPECT_EQ(report.present, 3);
  EXPECT_EQ(report.expected, 6);
  using Missing = std::vector<std::pair<std::string, int>>;
  EXPECT_EQ(report.missing, (Missing{{"oracle", 1}, {"xcsf", 0}, {"xcsf", 2}}));
  EXPECT_EQ(read_int_attribute(out, "complete"), 0);
  const H5Array reach = read_doubles(out, "/experiments/oracle/reach");
  const H5Array error = read_doubles(out, "/experiments/oracle/mean_error");
  ASSERT_EQ(error.dims, (std::vector<hsize_t>{3, 2}));
  EXPECT_TRUE(std::isnan(reach.at(1, 0)));
  EXPECT_FALSE(std::isnan(reach.at(0, 0)));
  EXPECT_FALSE(std::isnan(reach.at(2, 0)));
  EXPECT_TRUE(std::isnan(error.at(1, 0)) && std::isnan(error.at(1, 1)));
  // One present trial: every quantile is its value.
  const H5Array q = read_doubles(out, "/experiments/xcsf/reach_quantiles");
  for (hsize_t r = 0; r < 5; ++r) {
    EXPECT_EQ(q.at(r, 1), records("xcsf", 1).tests[1].result.reach_share);
  }
  // No trial at all: iterations from the configuration, NaN quantiles.
  for (const char* name : {"oracle", "xcsf"}) {
    fs::remove_all(dir_ / "trials" / name);
  }
  write_results(dir_.string(), manifest(), out);
  EXPECT_EQ(read_doubles(out, "/experiments/xcsf/test_iterations").data,
            (std::vector<double>{1000, 2000}));
  EXPECT_EQ(read_doubles(out, "/experiments/xcsf/curve_iterations").data,
            (std::vector<double>{500, 1000, 1500, 2000}));
  EXPECT_TRUE(std::isnan(read_doubles(out, "/experiments/xcsf/reach_quantiles").at(2, 0)));
}

TEST_F(ResultsH5, DamagedAndForeignFilesAreRefusedWithTheirPath) {
  write_trials("xcsf", {0, 1, 2});
  const std::string file = trial_result_path(dir_.string(), "xcsf", 1);
  const auto read = [&](const std::string& p, const Experiment& e) {
    return error_of([&] { read_trial_file(p, e); });
  };
  Experiment changed = experiment("xcsf");
  changed.resolved["xcsf"]["max_population"] = 51;
  changed.hash = config_hash(changed.resolved);
  EXPECT_NE(read(file, changed).find(file), std::string::npos);
  EXPECT_NE(read(file, changed).find("hash"), std::string::npos);
  // Another hash for the same configuration (an earlier engine's resolved form) is the same.
  Experiment rehashed = experiment("xcsf");
  rehashed.hash = "0123456789abcdef";
  EXPECT_EQ(read(file, rehashed), "");
  EXPECT_NE(read(file, experiment("oracle")).find("experiment 'xcsf'"), std::string::npos);
  EXPECT_EQ(read(file, experiment("xcsf")), "");

  fs::copy_file(file, path("v2.h5"));
  set_int_attribute(path("v2.h5"), "schema_version", 2, false);
  EXPECT_NE(read(path("v2.h5"), experiment("xcsf")).find(path("v2.h5") + ": checksum mismatch"),
            std::string::npos);
  reseal(path("v2.h5"));
  EXPECT_NE(read(path("v2.h5"), experiment("xcsf")).find(path("v2.h5") + ": schema version 2"),
            std::string::npos);
  // Written by another program: plain HDF5 without the seal.
  const hid_t plain = H5Fcreate(path("plain.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(plain);
  EXPECT_NE(read(path("plain.h5"), experiment("xcsf")).find("without the xcsf-arm checksum"),
            std::string::npos);
  std::ofstream(path("text.h5")) << "not hdf5\n";
  EXPECT_NE(read(path("text.h5"), experiment("xcsf")).find("not an HDF5 file"), std::string::npos);
  write_results(dir_.string(), manifest(), path("results.h5"));
  EXPECT_NE(read(path("results.h5"), experiment("xcsf")).find("not an xcsf-arm trial file"),
            std::string::npos);
  EXPECT_NE(error_of([&] { export_csv(file, path("csv")); }).find("not an xcsf-arm results file"),
            std::string::npos);

  // Truncated: refused on its own, and the merge names it and leaves nothing behind.
  fs::resize_file(file, fs::file_size(file) / 2);
  EXPECT_NE(read(file, experiment("xcsf")).find(file), std::string::npos);
  const std::string merge =
      error_of([&] { write_results(dir_.string(), manifest(), path("merged.h5")); });
  EXPECT_NE(merge.find(file), std::string::npos) << merge;
  EXPECT_FALSE(fs::exists(path("merged.h5")));
  EXPECT_TRUE(leftovers().empty());
}

// True when expect_bit_identical(a, b) would pass (its failures intercepted, not reported).
bool bit_identical(const TrialRecords& a, const TrialRecords& b) {
  ::testing::TestPartResultArray failures;
  {
    const ::testing::ScopedFakeTestPartResultReporter intercept(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
    expect_bit_identical(a, b);
  }
  return failures.size() == 0;
}

TEST_F(ResultsH5, FlippedBytesAnywhereAreDetectedOrChangeNothing) {
  const std::string file = path("trial.h5");
  const TrialRecords& original = records("xcsf", 1);
  write_trial_file(file, manifest(), experiment("xcsf"), 1, original);
  const std::string bytes = read_file(file);
  // A byte of raw data: the first test point's reach share, stored uncompressed.
  const double reach = original.tests.at(0).result.reach_share;
  const std::size_t in_data = bytes.find(std::string(reinterpret_cast<const char*>(&reach), 8));
  ASSERT_NE(in_data, std::string::npos);
  std::vector<std::size_t> positions{in_data, in_data + 7};
  for (std::size_t p = 0; p < bytes.size(); p += bytes.size() / 300) positions.push_back(p);
  int detected = 0, harmless = 0;
  for (const std::size_t p : positions) {
    std::string damaged = bytes;
    damaged[p] = static_cast<char>(damaged[p] ^ 0x10);
    write_file_atomically(path("damaged.h5"), damaged);
    TrialRecords read;
    try {
      read = read_trial_file(path("damaged.h5"), experiment("xcsf")).records;
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(path("damaged.h5")), std::string::npos) << e.what();
      ++detected;
      continue;
    }
    ++harmless;
    // Not detected: then the flip hit a byte that does not matter (free space, padding, the
    // wall-clock time), and what is read is exactly what was written.
    read.seconds = original.seconds;
    EXPECT_TRUE(bit_identical(read, original))
        << "an undetected flip at byte " << p << " of " << bytes.size() << " changed the records";
  }
  std::printf("%zu flips in a %zu-byte trial file: %d detected, %d harmless\n", positions.size(),
              bytes.size(), detected, harmless);
  EXPECT_GT(detected, 0);
  // Raw data is not checksummed by HDF5; the engine's seal catches these flips.
  for (const std::size_t p : {in_data, in_data + 7}) {
    std::string damaged = bytes;
    damaged[p] = static_cast<char>(damaged[p] ^ 0x10);
    write_file_atomically(path("damaged.h5"), damaged);
    EXPECT_NE(error_of([&] {
                read_trial_file(path("damaged.h5"), experiment("xcsf"));
              }).find("checksum mismatch"),
              std::string::npos);
  }
}

TEST_F(ResultsH5, TrialsWithOtherIterationsAreRefused) {
  write_trials("xcsf", {0});
  TrialRecords shorter = records("xcsf", 1);
  shorter.tests.pop_back();
  const std::string file = trial_result_path(dir_.string(), "xcsf", 1);
  write_trial_file(file, manifest(), experiment("xcsf"), 1, shorter);
  const std::string message =
      error_of([&] { write_results(dir_.string(), manifest(), path("results.h5")); });
  EXPECT_NE(message.find(file + ": /tests/iteration"), std::string::npos) << message;
  // A file renamed to another trial's place is refused too.
  fs::rename(trial_result_path(dir_.string(), "xcsf", 0),
             trial_result_path(dir_.string(), "xcsf", 2));
  fs::remove(file);
  EXPECT_NE(error_of([&] {
              write_results(dir_.string(), manifest(), path("results.h5"));
            }).find("holds trial 0"),
            std::string::npos);
}

TEST_F(ResultsH5, ExportCsvWritesQuartileTablesAndCurves) {
  write_trials("oracle", {0, 1, 2});
  write_trials("xcsf", {0, 2});
  write_results(dir_.string(), manifest(), path("results.h5"));
  const std::string out = path("csv/nested");
  export_csv(path("results.h5"), out);
  struct Expected {
    const char* name;
    std::size_t tests, present, points;
    const char* last;
  };
  for (const Expected& e :
       {Expected{"oracle", 1, 3, 2, "1000,"}, Expected{"xcsf", 2, 2, 4, "2000,"}}) {
    const std::string base = out + "/" + e.name;
    for (const char* table : {"_reach.csv", "_path_efficiency.csv"}) {
      const std::vector<std::string> lines = lines_of(base + table);
      ASSERT_EQ(lines.size(), 1 + e.tests) << base << table;
      EXPECT_EQ(lines[0], "iteration,min,q1,median,q3,max");
      EXPECT_EQ(lines.back().substr(0, 5), e.last);
    }
    const std::vector<std::string> curve = lines_of(base + "_curve.csv");
    ASSERT_FALSE(curve.empty());
    EXPECT_EQ(curve[0], "trial,iteration,macro,micro,mean_error,learning_share");
    EXPECT_EQ(curve.size(), 1 + e.present * e.points);
  }
  // Full precision: the value read back is the stored double.
  const std::vector<double> row = numbers_of(lines_of(out + "/xcsf_curve.csv").at(1));
  EXPECT_EQ(row[0], 0.0);
  EXPECT_EQ(row[1], 500.0);
  EXPECT_EQ(row[4], records("xcsf", 0).curve[0].mean_error);
}

}  // namespace
}  // namespace xcsfarm::engine
