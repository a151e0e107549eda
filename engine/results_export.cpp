#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "engine/files.hpp"
#include "engine/hdf5.hpp"
#include "engine/results.hpp"
#include "engine/results_layout.hpp"
#include "engine/stop.hpp"
#include "engine/trial_file.hpp"

namespace xcsfarm::engine {

using namespace h5;

namespace {

namespace fs = std::filesystem;

// A CSV file built in memory and written whole by rename (engine/files.hpp): a CSV at its path is
// complete, and one from an earlier export stays until its replacement is.
class CsvFile {
 public:
  explicit CsvFile(std::string path) : path_(std::move(path)) {}
  // Appends one printf-formatted piece.
  template <typename... Args>
  void print(const char* format, Args... args) {
    if constexpr (sizeof...(Args) == 0) {
      text_ += format;
    } else {
      char piece[512];
      const int n = std::snprintf(piece, sizeof piece, format, args...);
      if (n < 0 || static_cast<std::size_t>(n) >= sizeof piece) {
        throw std::runtime_error(path_ + ": a CSV field does not fit its buffer");
      }
      text_.append(piece, static_cast<std::size_t>(n));
    }
  }
  void close() { write_file_atomically(path_, text_); }

 private:
  std::string path_;
  std::string text_;
};

void export_quantiles(const Group& g, const std::string& name, const std::string& path) {
  const auto iterations = read_vector<std::int64_t>(g, "test_iterations");
  const Rows q = read_rows(g, name + "_quantiles");
  if (q.rows() != 5 || q.cols() != static_cast<Eigen::Index>(iterations.size())) {
    g.fail(name + "_quantiles", "is not 5 x " + std::to_string(iterations.size()));
  }
  CsvFile csv(path);
  csv.print("iteration,min,q1,median,q3,max\n");
  for (std::size_t j = 0; j < iterations.size(); ++j) {
    const auto c = static_cast<Eigen::Index>(j);
    csv.print("%lld,%.17g,%.17g,%.17g,%.17g,%.17g\n", static_cast<long long>(iterations[j]),
              q(0, c), q(1, c), q(2, c), q(3, c), q(4, c));
  }
  csv.close();
}

void export_curve(const Group& g, const std::string& path) {
  const auto iterations = read_vector<std::int64_t>(g, "curve_iterations");
  const auto present = read_vector<std::uint8_t>(g, "present");
  const auto rows = static_cast<Eigen::Index>(present.size());
  const auto cols = static_cast<Eigen::Index>(iterations.size());
  std::vector<std::string> names;
  for_each_column(CurvePoint{}, [&](const auto&, const RecordColumn& column) {
    if (std::string(column.name) != "iteration") names.push_back(column.name);
  });
  std::vector<Rows> series;
  for (const std::string& name : names) {
    series.push_back(read_rows(g, name));
    if (series.back().rows() != rows || series.back().cols() != cols) {
      g.fail(name, "is not " + std::to_string(rows) + " x " + std::to_string(cols));
    }
  }
  CsvFile csv(path);
  csv.print("trial,iteration");
  for (const std::string& name : names) csv.print(",%s", name.c_str());
  csv.print("\n");
  for (Eigen::Index i = 0; i < rows; ++i) {
    throw_if_stop_requested();
    if (present[static_cast<std::size_t>(i)] == 0) continue;
    for (Eigen::Index j = 0; j < cols; ++j) {
      csv.print("%lld,%lld", static_cast<long long>(i),
                static_cast<long long>(iterations[static_cast<std::size_t>(j)]));
      for (const Rows& s : series) csv.print(",%.17g", s(i, j));
      csv.print("\n");
    }
  }
  csv.close();
}

}  // namespace

void export_csv(const std::string& results_path, const std::string& out_dir) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{results_path, true};
  const Handle file = open_for_reading(ctx, kResultsFormat, kResultsSchemaVersion);
  const Group experiments = Group::root(file.get(), ctx).open("experiments");
  fs::create_directories(out_dir);
  for (const std::string& name : experiments.members()) {
    throw_if_stop_requested();
    const Group g = experiments.open(name);
    const fs::path base = fs::path(out_dir) / name;
    for (const std::string& series : quantile_series()) {
      export_quantiles(g, series, base.string() + "_" + series + ".csv");
    }
    export_curve(g, base.string() + "_curve.csv");
  }
}

}  // namespace xcsfarm::engine
