#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <type_traits>

#include "core/check.hpp"
#include "core/errors.hpp"
#include "engine/hdf5.hpp"
#include "engine/results.hpp"
#include "engine/results_layout.hpp"
#include "engine/stop.hpp"
#include "engine/trial_file.hpp"
#include "engine/version.hpp"

namespace xcsfarm::engine {

using namespace h5;

namespace {

namespace fs = std::filesystem;

constexpr char kQuantileRows[] = "min,q1,median,q3,max";
constexpr double kQuantileProbabilities[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The test and curve iterations the configuration implies (for an experiment without any trial
// file): tests as test_iterations() schedules them, curve points every record_interval.
std::vector<std::int64_t> multiples(std::int64_t step, std::int64_t last) {
  std::vector<std::int64_t> out;
  for (std::int64_t i = step; step > 0 && i <= last; i += step) out.push_back(i);
  return out;
}

// The quantiles (rows of kQuantileProbabilities) over the present rows of `values` (trials x
// points) at each point; NaN where no trial is present or a present value is NaN (as numpy).
Rows quantiles_over_trials(const Rows& values, const std::vector<std::uint8_t>& present) {
  Rows out(5, values.cols());
  std::vector<double> column;
  for (Eigen::Index j = 0; j < values.cols(); ++j) {
    column.clear();
    for (Eigen::Index i = 0; i < values.rows(); ++i) {
      if (present[static_cast<std::size_t>(i)] != 0) column.push_back(values(i, j));
    }
    const bool undefined = column.empty() || std::any_of(column.begin(), column.end(),
                                                         [](double v) { return std::isnan(v); });
    std::sort(column.begin(), column.end());
    for (int r = 0; r < 5; ++r) {
      out(r, j) = undefined ? kNaN : type7_quantile(column, kQuantileProbabilities[r]);
    }
  }
  return out;
}

template <typename Record>
std::vector<std::int64_t> iterations(const std::vector<Record>& records) {
  std::vector<std::int64_t> out;
  for (const Record& r : records) out.push_back(r.iteration);
  return out;
}

ExperimentTrials read_experiment(const std::string& study_dir, const Manifest& manifest,
                                 const Experiment& e, MergeReport& report) {
  ExperimentTrials x;
  std::string reference;  // the first present trial file
  for (int t = 0; t < manifest.trials; ++t) {
    throw_if_stop_requested();
    x.seeds.push_back(trial_seed(manifest, e, t));
    const std::string path = trial_result_path(study_dir, e.name, t);
    std::error_code ec;
    if (!fs::exists(path, ec)) {
      x.trials.emplace_back();
      x.present.push_back(0);
      report.missing.emplace_back(e.name, t);
      continue;
    }
    TrialFile f = read_trial_file(path, manifest, e, t);
    const auto tests = iterations(f.records.tests);
    const auto curve = iterations(f.records.curve);
    if (reference.empty()) {
      reference = path;
      x.test_iterations = tests;
      x.curve_iterations = curve;
    } else if (tests != x.test_iterations || curve != x.curve_iterations) {
      throw InputError(path, std::string(tests != x.test_iterations ? "/tests" : "/curve") +
                                 "/iteration: other iterations than in " + reference);
    }
    x.trials.emplace_back(std::move(f.records));
    x.present.push_back(1);
    ++report.present;
  }
  if (reference.empty()) {
    x.test_iterations = test_iterations(e.config);
    x.curve_iterations = multiples(e.config.record_interval, e.config.iterations);
  }
  return x;
}

// Column `index` of `record` as a double.
template <typename Record>
double column_as_double(const Record& record, std::size_t index) {
  double out = 0.0;
  std::size_t k = 0;
  for_each_column(record, [&](const auto& value, const RecordColumn&) {
    if (k++ == index) out = static_cast<double>(value);
  });
  return out;
}

// trials x points of column `index` of every present trial's records; NaN rows for missing
// trials.
template <typename Record>
Rows per_trial(const ExperimentTrials& x, std::size_t points,
               std::vector<Record> TrialRecords::*series, std::size_t index) {
  Rows out = Rows::Constant(static_cast<Eigen::Index>(x.trials.size()),
                            static_cast<Eigen::Index>(points), kNaN);
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    if (!x.trials[i]) continue;
    const std::vector<Record>& items = (*x.trials[i]).*series;
    for (std::size_t j = 0; j < points; ++j) {
      out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
          column_as_double(items[j], index);
    }
  }
  return out;
}

void write_test_series(const Group& g, const std::string& name, const Rows& values,
                       const std::vector<std::uint8_t>& present) {
  write_rows(g, name, values);
  const Rows q = quantiles_over_trials(values, present);
  write_array(g, name + "_quantiles", q.data(), {5, static_cast<hsize_t>(q.cols())});
  const Handle dataset = open_dataset(g, name + "_quantiles");
  write_attribute({dataset.get(), g.child(name + "_quantiles"), &g.context()}, "rows",
                  std::string(kQuantileRows));
}

// Recovery from each body change (docs/RESULTS.md, "recovery"): per trial and event, from the
// trial's tests and learning curve. One test of a learning population swings by several points
// from the next, so a level is the mean of kLevelTests consecutive tests: before the event the
// last ones on the body it changes, after it a running mean from each test on. `window`: the
// iterations either side of the event over which the learning share is averaged, the dip is
// sought and after which the population is read.
constexpr int kLevelTests = 5;

// The measures, in the order of their datasets in the group "recovery" (kRecoveryNames).
enum RecoveryMeasure {
  kReachBefore,
  kReachAfter,
  kReachLow,
  kRecoveryIterations,
  kPathEfficiencyBefore,
  kPathEfficiencyAfter,
  kLearningShareBefore,
  kLearningShareAfter,
  kFieldsBefore,
  kFieldsAfter,
  kRecoveryMeasures,
};
constexpr const char* kRecoveryNames[kRecoveryMeasures] = {"reach_before",
                                                           "reach_after",
                                                           "reach_low",
                                                           "recovery_iterations",
                                                           "path_efficiency_before",
                                                           "path_efficiency_after",
                                                           "learning_share_before",
                                                           "learning_share_after",
                                                           "fields_before",
                                                           "fields_after"};
using EventRecovery = std::array<double, kRecoveryMeasures>;

// The mean of a test measure over tests[first, last) (first < last).
template <class Measure>
double mean_of(const std::vector<TestPoint>& tests, std::size_t first, std::size_t last,
               Measure measure) {
  double sum = 0.0;
  for (std::size_t j = first; j < last; ++j) sum += measure(tests[j].result);
  return sum / static_cast<double>(last - first);
}

// `from` and `until`: the previous event's iteration (0 for the first) and the next one's (past
// the end for the last), which bound every window (a test at `from` is on this event's body
// already; a curve point at `until` still averages iterations on this event's body: the next
// change holds after them).
EventRecovery recovery_of(const TrialRecords& records, std::int64_t at, std::int64_t from,
                          std::int64_t until, std::int64_t window) {
  EventRecovery r;
  r.fill(kNaN);
  const std::vector<TestPoint>& tests = records.tests;
  const auto reach = [](const TestResult& t) { return t.reach_share; };
  const auto efficiency = [](const TestResult& t) { return t.path_efficiency; };
  // Tests [first, split) are on the body before the event, [split, end) on the changed one.
  std::size_t first = 0, split = 0, end = 0;
  for (const TestPoint& p : tests) {
    if (p.iteration < from) ++first;
    if (p.iteration < at) ++split;
    if (p.iteration < until) ++end;
  }
  const std::size_t level_from = std::max(first, split - std::min<std::size_t>(split, kLevelTests));
  if (split > level_from) {
    r[kReachBefore] = mean_of(tests, level_from, split, reach);
    r[kPathEfficiencyBefore] = mean_of(tests, level_from, split, efficiency);
  }
  if (split < end) {
    r[kReachAfter] = tests[split].result.reach_share;
    r[kPathEfficiencyAfter] = tests[split].result.path_efficiency;
  }
  // The running means of kLevelTests tests from each test on the changed body: the lowest one
  // starting within the window is the dip; the first back within 1 point of the level before is
  // the recovery (0 when the change cost nothing; NaN when none is).
  for (std::size_t j = split; j + kLevelTests <= end; ++j) {
    const double level = mean_of(tests, j, j + kLevelTests, reach);
    if (tests[j].iteration < at + window && (std::isnan(r[kReachLow]) || level < r[kReachLow])) {
      r[kReachLow] = level;
    }
    // (1e-12: a level exactly 1 point below counts, whatever the rounding of the difference)
    if (std::isnan(r[kRecoveryIterations]) && level >= r[kReachBefore] - 0.01 - 1e-12) {
      r[kRecoveryIterations] = static_cast<double>(tests[j].iteration - at);
    }
  }
  double share_before = 0.0, share_after = 0.0;
  int n_before = 0, n_after = 0;
  const std::int64_t lower = std::max(at - window, from), upper = std::min(at + window, until);
  for (const CurvePoint& c : records.curve) {
    if (c.iteration > lower && c.iteration <= at) {
      share_before += c.learning_share;
      ++n_before;
    }
    if (c.iteration > at && c.iteration <= upper) {
      share_after += c.learning_share;
      ++n_after;
    }
    if (c.iteration <= at) r[kFieldsBefore] = c.macro;
    if (c.iteration <= upper) r[kFieldsAfter] = c.macro;
  }
  if (n_before > 0) r[kLearningShareBefore] = share_before / n_before;
  if (n_after > 0) r[kLearningShareAfter] = share_after / n_after;
  return r;
}

void write_recovery(const Group& g, const TrialConfig& c, const ExperimentTrials& x) {
  const Group recovery = g.create("recovery");
  const std::size_t events = c.events.size();
  std::vector<std::int64_t> at;
  for (const BodyEvent& e : c.events) at.push_back(e.at);
  write_vector(recovery, "at", at);
  const std::int64_t window = std::max(c.test.after_event_span, c.record_interval);
  write_attribute(recovery.object(), "window", window);
  // Each event's windows are bounded by the events at other iterations (events at one iteration
  // share them).
  std::vector<std::int64_t> from(events, 0), until(events, c.iterations + 1);
  for (std::size_t k = 0; k < events; ++k) {
    for (const std::int64_t other : at) {
      if (other < at[k]) from[k] = std::max(from[k], other);
      if (other > at[k]) until[k] = std::min(until[k], other);
    }
  }
  std::array<Rows, kRecoveryMeasures> values;
  for (Rows& v : values) {
    v = Rows::Constant(static_cast<Eigen::Index>(x.trials.size()),
                       static_cast<Eigen::Index>(events), kNaN);
  }
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    if (!x.trials[i]) continue;
    for (std::size_t k = 0; k < events; ++k) {
      const EventRecovery r = recovery_of(*x.trials[i], at[k], from[k], until[k], window);
      for (std::size_t m = 0; m < r.size(); ++m) {
        values[m](static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = r[m];
      }
    }
  }
  for (std::size_t m = 0; m < values.size(); ++m) {
    write_test_series(recovery, kRecoveryNames[m], values[m], x.present);
  }
}

void write_experiment(const Group& g, const Experiment& e, const ExperimentTrials& x) {
  write_attribute(g.object(), "config", e.resolved.dump());
  write_attribute(g.object(), "config_hash", e.hash);
  write_vector(g, "trial_seeds", x.seeds);
  write_vector(g, "present", x.present);
  const std::size_t t = x.test_iterations.size(), p = x.curve_iterations.size();
  write_attribute(g.object(), "test_points", static_cast<std::int64_t>(t));
  write_attribute(g.object(), "curve_points", static_cast<std::int64_t>(p));
  write_vector(g, "test_iterations", x.test_iterations);
  // Every real-valued test column, per trial and with its quantiles.
  std::size_t index = 0;
  for_each_column(TestPoint{}, [&](const auto& value, const RecordColumn& column) {
    if constexpr (std::is_floating_point_v<std::remove_cvref_t<decltype(value)>>) {
      write_test_series(g, column.name, per_trial(x, t, &TrialRecords::tests, index), x.present);
    }
    ++index;
  });
  write_vector(g, "curve_iterations", x.curve_iterations);
  // Every curve column but the iteration, per trial.
  index = 0;
  for_each_column(CurvePoint{}, [&](const auto&, const RecordColumn& column) {
    if (std::string(column.name) != "iteration") {
      write_rows(g, column.name, per_trial(x, p, &TrialRecords::curve, index));
    }
    ++index;
  });
  // Recovery needs the learning run (a retest's file holds the final test only).
  if (!e.config.events.empty() && !x.curve_iterations.empty()) write_recovery(g, e.config, x);
  const Group populations = g.create("populations");
  bool movement = false;
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    throw_if_stop_requested();
    if (!x.trials[i]) continue;
    write_population(populations.create(trial_group_name(static_cast<int>(i))),
                     x.trials[i]->population);
    movement = movement || has_movement(x.trials[i]->movement);
  }
  if (!movement) return;
  const Group traces = g.create("movement");
  for (std::size_t i = 0; i < x.trials.size(); ++i) {
    if (!x.trials[i] || !has_movement(x.trials[i]->movement)) continue;
    write_movement(traces.create(trial_group_name(static_cast<int>(i))), x.trials[i]->movement);
  }
}

}  // namespace

std::vector<std::string> quantile_series() {
  std::vector<std::string> out;
  for_each_column(TestPoint{}, [&](const auto& value, const RecordColumn& column) {
    if constexpr (std::is_floating_point_v<std::remove_cvref_t<decltype(value)>>) {
      out.push_back(column.name);
    }
  });
  return out;
}

double type7_quantile(const std::vector<double>& sorted, double p) {
  XCSFARM_CHECK(!sorted.empty(), "quantile of no values");
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const double below = std::floor(h);
  const auto i = static_cast<std::size_t>(below);
  if (i + 1 >= sorted.size()) return sorted.back();
  // numpy's _lerp: from the nearer end, so that t = 1 gives b exactly.
  const double a = sorted[i], b = sorted[i + 1], t = h - below, d = b - a;
  return t >= 0.5 ? b - d * (1.0 - t) : a + d * t;
}

void write_results_file(const std::string& out_path, const Manifest& manifest,
                        const std::function<ExperimentTrials(const Experiment&)>& read,
                        const std::vector<std::pair<std::string, std::string>>& provenance) {
  write_durably(out_path, [&](Group& root) {
    const Group experiments = root.create("experiments");
    const Group timing = root.create("timing");
    nlohmann::json names = nlohmann::json::array();
    bool complete = true;
    for (const Experiment& e : manifest.experiments) {
      const ExperimentTrials x = read(e);
      write_experiment(experiments.create(e.name), e, x);
      std::vector<double> seconds(x.trials.size(), kNaN);
      for (std::size_t i = 0; i < x.trials.size(); ++i) {
        if (x.trials[i]) seconds[i] = x.trials[i]->seconds;
        complete = complete && x.present[i] != 0;
      }
      write_vector(timing.create(e.name), "seconds", seconds);
      names.push_back(e.name);
    }
    const Object o = root.object();
    write_attribute(o, "format", std::string(kResultsFormat));
    write_attribute(o, "schema_version", std::int32_t{kResultsSchemaVersion});
    write_attribute(o, "study", manifest.study);
    write_attribute(o, "seed", manifest.seed);
    write_attribute(o, "trials", std::int32_t{manifest.trials});
    write_attribute(o, "experiments", names.dump());
    write_attribute(o, "manifest", manifest.source.dump());
    write_attribute(o, "engine_version", version_string());
    write_attribute(o, "complete", std::int32_t{complete ? 1 : 0});
    for (const auto& [name, value] : provenance) write_attribute(o, name, value);
  });
}

MergeReport write_results(const std::string& study_dir, const Manifest& manifest,
                          const std::string& out_path) {
  MergeReport report;
  report.expected = manifest.trials * static_cast<int>(manifest.experiments.size());
  write_results_file(
      out_path, manifest,
      [&](const Experiment& e) { return read_experiment(study_dir, manifest, e, report); }, {});
  return report;
}

bool results_complete(const std::string& results_path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{results_path, true};
  const Handle file = open_for_reading(ctx, kResultsFormat, kResultsSchemaVersion);
  const Group root = Group::root(file.get(), ctx);
  return read_attribute<std::int32_t>(root.object(), "complete") != 0;
}

bool results_current(const std::string& results_path, const Manifest& manifest) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{results_path, true};
  const Handle file = open_for_reading(ctx, kResultsFormat, kResultsSchemaVersion);
  const Group root = Group::root(file.get(), ctx);
  const Object o = root.object();
  if (read_attribute<std::int32_t>(o, "complete") == 0 ||
      read_string_attribute(o, "study") != manifest.study ||
      read_attribute<std::uint64_t>(o, "seed") != manifest.seed ||
      read_attribute<std::int32_t>(o, "trials") != manifest.trials) {
    return false;
  }
  const Group experiments = root.open("experiments");
  if (experiments.members().size() != manifest.experiments.size()) return false;
  for (const Experiment& e : manifest.experiments) {
    if (!experiments.has(e.name)) return false;
    const Group g = experiments.open(e.name);
    if (read_string_attribute(g.object(), "config_hash") != e.hash) return false;
  }
  return true;
}

}  // namespace xcsfarm::engine
