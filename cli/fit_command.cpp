// xcsf-arm fit: trains the XCSF learner alone on the rows of a CSV file and reports its error on a
// second one, e.g. the crossed-ridge function of the XCSF literature. Columns are chosen
// by name: x* condition inputs, p* prediction inputs, y* outputs (or --x/--p/--y). Without
// prediction inputs the linear models act on x - centre with a constant term (classic XCSF).
// Condition inputs are rescaled to [0, 1] from the training range (or --x-min/--x-max),
// prediction inputs by their largest training magnitude.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "cli/common.hpp"
#include "core/errors.hpp"
#include "core/input_file.hpp"
#include "core/json_reader.hpp"
#include "engine/stop.hpp"
#include "engine/trial_memory.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::cli {
namespace {

// The most training samples, as a trial's /iterations.
constexpr long kMaxFitIterations = 1'000'000'000'000;

struct FitFlags {
  std::string train, test, config, x, p, y, x_min, x_max;
  long iterations = 100000;
  std::uint64_t seed = 1;
};

struct Table {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ',')) cells.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

Table read_csv(const std::string& path) {
  const std::string text = read_input_file(path, "CSV file", kMaxCsvFileBytes);
  Table t{path, {}, {}};
  std::string line;
  int line_number = 0;
  for (std::size_t start = 0; start < text.size();) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    line.assign(text, start, end - start);
    start = end + 1;
    ++line_number;
    // A NUL byte would end the cell for the number parser, which would read "0.5<NUL>junk" as
    // 0.5; no CSV of numbers holds one.
    if (const std::size_t nul = line.find('\0'); nul != std::string::npos) {
      const auto column =
          std::count(line.begin(), line.begin() + static_cast<std::ptrdiff_t>(nul), ',') + 1;
      throw InputError(path + ":" + std::to_string(line_number) + ":" + std::to_string(column),
                       "holds a NUL byte (not a text CSV file)");
    }
    // A UTF-8 byte order mark (spreadsheets write one) is no part of the first column's name.
    if (line_number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (trim(line).empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (t.header.empty()) {
      t.header = cells;
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const std::string at =
            path + ":" + std::to_string(line_number) + ":" + std::to_string(c + 1);
        if (cells[c].empty()) throw InputError(at, "empty column name in the header");
        // Columns are chosen by name: a repeated name would be used twice or not at all.
        const auto first =
            std::find(cells.begin(), cells.begin() + static_cast<std::ptrdiff_t>(c), cells[c]);
        if (first != cells.begin() + static_cast<std::ptrdiff_t>(c)) {
          throw InputError(at, "column name \"" + cells[c] + "\" repeats column " +
                                   std::to_string(first - cells.begin() + 1));
        }
      }
      continue;
    }
    const std::string row = path + ":" + std::to_string(line_number);
    if (cells.size() != t.header.size()) {
      throw InputError(row, "has " + std::to_string(cells.size()) + " cells, the header has " +
                                std::to_string(t.header.size()));
    }
    std::vector<double> values(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      values[c] = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || *end != '\0' || !std::isfinite(values[c])) {
        throw InputError(
            row + ":" + std::to_string(c + 1),
            "column \"" + t.header[c] + "\" is not a finite number: \"" + cells[c] + "\"");
      }
    }
    t.rows.push_back(std::move(values));
  }
  if (t.header.empty()) throw InputError(path, "is empty (expected a header and rows)");
  if (t.rows.empty()) throw InputError(path, "has a header but no rows");
  return t;
}

// Indices of the named columns (comma-separated `names`), or of those starting with `prefix`.
std::vector<int> columns(const Table& t, const std::string& names, char prefix,
                         const std::string& flag) {
  std::vector<int> out;
  if (names.empty()) {
    for (std::size_t c = 0; c < t.header.size(); ++c) {
      if (t.header[c][0] == prefix) out.push_back(static_cast<int>(c));
    }
    return out;
  }
  for (const std::string& name : split(names)) {
    const auto it = std::find(t.header.begin(), t.header.end(), name);
    if (it == t.header.end()) {
      throw InputError(flag, "column \"" + name + "\" is missing from " + t.path);
    }
    out.push_back(static_cast<int>(it - t.header.begin()));
  }
  return out;
}

struct Layout {
  std::vector<int> x, p, y;
};

Layout layout(const Table& t, const FitFlags& f) {
  Layout l{columns(t, f.x, 'x', "--x"), columns(t, f.p, 'p', "--p"), columns(t, f.y, 'y', "--y")};
  if (l.x.empty()) throw InputError(t.path, "has no condition columns (names starting with x)");
  if (l.y.empty()) throw InputError(t.path, "has no output columns (names starting with y)");
  return l;
}

// The test file must have the training file's columns (by name).
Layout same_layout(const Table& train, const Layout& l, const Table& test) {
  const auto find = [&](const std::vector<int>& cols) {
    std::vector<int> out;
    for (const int c : cols) {
      const auto it = std::find(test.header.begin(), test.header.end(), train.header[c]);
      if (it == test.header.end()) {
        throw InputError(test.path,
                         "lacks column \"" + train.header[c] + "\" of the training file");
      }
      out.push_back(static_cast<int>(it - test.header.begin()));
    }
    return out;
  };
  return {find(l.x), find(l.p), find(l.y)};
}

struct Scaling {
  std::vector<double> x_lo, x_span, p_scale;
};

Scaling scaling(const Table& t, const Layout& l, const FitFlags& f) {
  Scaling s;
  const std::size_t n = l.x.size();
  std::vector<double> lo(n, INFINITY), hi(n, -INFINITY);
  for (const auto& row : t.rows) {
    for (std::size_t j = 0; j < n; ++j) {
      lo[j] = std::min(lo[j], row[l.x[j]]);
      hi[j] = std::max(hi[j], row[l.x[j]]);
    }
  }
  if (!f.x_min.empty()) lo = parse_number_list(f.x_min, "--x-min");
  if (!f.x_max.empty()) hi = parse_number_list(f.x_max, "--x-max");
  if (lo.size() != n || hi.size() != n) {
    throw InputError("--x-min/--x-max",
                     "need one value per condition column (" + std::to_string(n) + ")");
  }
  for (std::size_t j = 0; j < n; ++j) {
    s.x_lo.push_back(lo[j]);
    s.x_span.push_back(hi[j] > lo[j] ? hi[j] - lo[j] : 1.0);
  }
  for (const int c : l.p) {
    double m = 0.0;
    for (const auto& row : t.rows) m = std::max(m, std::abs(row[c]));
    s.p_scale.push_back(m > 0.0 ? 1.0 / m : 1.0);
  }
  return s;
}

void load_row(const std::vector<double>& row, const Layout& l, const Scaling& s, Eigen::VectorXd& x,
              Eigen::VectorXd& p, Eigen::VectorXd& y) {
  for (std::size_t j = 0; j < l.x.size(); ++j) x[j] = (row[l.x[j]] - s.x_lo[j]) / s.x_span[j];
  for (std::size_t j = 0; j < l.p.size(); ++j) p[j] = row[l.p[j]] * s.p_scale[j];
  for (std::size_t j = 0; j < l.y.size(); ++j) y[j] = row[l.y[j]];
}

learners::XcsfOptions read_options(const std::string& path, bool centred) {
  learners::XcsfOptions defaults;
  // Classic XCSF function approximation (as the authors' Java XCSF): a constant term besides the
  // slopes on x - centre, and learning from every sample. Learning only from failures (the arm
  // paper's rule) leaves the GA idle once the error is below eps0, so condensation hardly
  // compacts: crossed ridge, seeds 1-3, 4365-4406 macro-classifiers instead of 1269-1308.
  defaults.offset = centred;
  defaults.learn_only_from_failures = !centred;
  if (path.empty()) return defaults;
  const nlohmann::json j = read_json_file(path, "options file");  // its problems name the path
  try {
    return learners::xcsf_options_from_json(j, "", defaults);
  } catch (const InputError& e) {
    std::vector<InputProblem> problems = e.problems();
    for (auto& p : problems) p.where = path + ": " + p.where;
    throw InputError(std::move(problems));
  }
}

int run_fit(const FitFlags& f) {
  if (f.iterations < 1 || f.iterations > kMaxFitIterations) {
    throw InputError("--iterations", "must be in [1, " + std::to_string(kMaxFitIterations) +
                                         "] (got " + std::to_string(f.iterations) + ")");
  }
  const Table train = read_csv(f.train);
  const Table test = read_csv(f.test);
  const Layout l = layout(train, f);
  const Layout lt = same_layout(train, l, test);
  const Scaling s = scaling(train, l, f);
  const bool centred = l.p.empty();
  const learners::XcsfOptions options = read_options(f.config, centred);
  const int n = static_cast<int>(l.x.size()), m = static_cast<int>(l.y.size());
  const learners::XcsfDims dims{n, centred ? n : static_cast<int>(l.p.size()), m,
                                centred ? learners::PredictionInput::kCentredCondition
                                        : learners::PredictionInput::kSeparate};

  if (const double bytes = learners::Xcsf::storage_bytes(dims, options);
      bytes > engine::kMaxTrialBytes) {
    throw InputError((f.config.empty() ? "--config" : f.config) + ": /max_population",
                     "needs about " + engine::format_bytes(bytes) + " of memory for " +
                         std::to_string(options.max_population) + " receptive fields of " +
                         std::to_string(n) + " inputs, more than the " +
                         engine::format_bytes(engine::kMaxTrialBytes) + " a fit may use");
  }
  const auto start = std::chrono::steady_clock::now();
  learners::Xcsf learner(dims, options, f.iterations);
  learners::XcsfWorkspace workspace(learner);
  Rng rng(f.seed);
  Eigen::VectorXd x(n), p(l.p.size()), y(m), out(m);
  const auto rows = static_cast<std::uint64_t>(train.rows.size());
  // The training error of the last kRecent samples (the system prediction before each update).
  constexpr std::size_t kRecent = 1000;
  std::vector<double> recent(kRecent, 0.0);
  engine::install_stop_handlers();
  for (long t = 0; t < f.iterations; ++t) {
    engine::check_stop_every(t, 1024);
    // Uniform row index by rejection, independent of the standard library's distributions.
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % rows;
    std::uint64_t r;
    do {
      r = rng();
    } while (r >= limit);
    load_row(train.rows[r % rows], l, s, x, p, y);
    learner.learn(workspace, x, p, y, rng);
    recent[static_cast<std::size_t>(t) % kRecent] = workspace.error();
  }
  const std::size_t recent_count =
      std::min<std::size_t>(kRecent, static_cast<std::size_t>(f.iterations));
  double recent_sum = 0.0;
  for (std::size_t k = 0; k < recent_count; ++k) recent_sum += recent[k];
  const auto trained = std::chrono::steady_clock::now();
  double error = 0.0;
  for (const auto& row : test.rows) {
    load_row(row, lt, s, x, p, y);
    learner.predict(x, p, out);
    error += (out - y).cwiseAbs().mean();
  }
  const auto done = std::chrono::steady_clock::now();
  const learners::XcsfStatistics st = learner.statistics();
  const nlohmann::json result = {
      {"test_mae", error / static_cast<double>(test.rows.size())},
      {"macro", st.macro},
      {"micro", st.micro},
      {"seconds", std::chrono::duration<double>(done - start).count()},
      {"train_seconds", std::chrono::duration<double>(trained - start).count()},
      {"iterations", st.iterations},
      {"learning_share", st.learning_share},
      {"recent_mae", recent_sum / static_cast<double>(recent_count)},
      {"evolution", learners::evolution_json(st)}};
  std::cout << result.dump() << "\n";
  return kExitOk;
}

}  // namespace

void add_fit_command(CLI::App& app, std::function<int()>& action) {
  auto flags = std::make_shared<FitFlags>();
  CLI::App* cmd = app.add_subcommand(
      "fit", "Train XCSF on the rows of a CSV file and report its error on another (JSON)");
  cmd->add_option("--train", flags->train, "Training CSV (header names the columns)")->required();
  cmd->add_option("--test", flags->test, "Test CSV with the same column names")->required();
  cmd->add_option("--config", flags->config, "XCSF options JSON (max_population, eps0, ...)");
  add_integer_option(cmd, "--iterations", flags->iterations,
                     "Training samples, drawn uniformly from rows")
      ->default_val(100000);
  add_integer_option(cmd, "--seed", flags->seed, "Random seed")->default_val(1);
  cmd->add_option("--x", flags->x, "Condition input columns (default: names starting with x)");
  cmd->add_option("--p", flags->p, "Prediction input columns (default: names starting with p)");
  cmd->add_option("--y", flags->y, "Output columns (default: names starting with y)");
  cmd->add_option("--x-min", flags->x_min, "Condition input lower bounds (default: training min)");
  cmd->add_option("--x-max", flags->x_max, "Condition input upper bounds (default: training max)");
  cmd->callback([flags, &action] { action = [flags] { return run_fit(*flags); }; });
}

}  // namespace xcsfarm::cli
