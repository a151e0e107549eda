#include "engine/trial_file.hpp"

#include <cstdio>
#include <filesystem>
#include <type_traits>

#include "core/check.hpp"
#include "core/errors.hpp"
#include "engine/hdf5.hpp"
#include "engine/results_layout.hpp"
#include "engine/version.hpp"

namespace xcsfarm::engine {

using namespace h5;

namespace {

namespace fs = std::filesystem;

// Column `index` of `record`, as T (the column's own type).
template <typename T, typename Record>
T column_value(const Record& record, std::size_t index) {
  T out{};
  std::size_t k = 0;
  for_each_column(record, [&](const auto& value, const RecordColumn&) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(value)>, T>) {
      if (k == index) out = value;
    }
    ++k;
  });
  return out;
}

template <typename T, typename Record>
void set_column_value(Record& record, std::size_t index, T v) {
  std::size_t k = 0;
  for_each_column(record, [&](auto& value, const RecordColumn&) {
    if constexpr (std::is_same_v<std::remove_cvref_t<decltype(value)>, T>) {
      if (k == index) value = v;
    }
    ++k;
  });
}

void require_length(const Group& g, const std::string& name, std::size_t got, std::size_t want) {
  if (got != want) {
    g.fail(name, "has " + std::to_string(got) + " entries, expected " + std::to_string(want));
  }
}

}  // namespace

// h5diff skips empty datasets ("not comparable"), so every group states its sizes also as
// attributes, which it compares: two runs differing only in an empty dataset's length still differ.
template <typename Record>
void write_records(const Group& g, const std::vector<Record>& records) {
  write_attribute(g.object(), "points", static_cast<std::int64_t>(records.size()));
  std::size_t index = 0;
  for_each_column(Record{}, [&](const auto& prototype, const RecordColumn& column) {
    using T = std::remove_cvref_t<decltype(prototype)>;
    std::vector<T> values;
    values.reserve(records.size());
    for (const Record& r : records) values.push_back(column_value<T>(r, index));
    write_vector(g, column.name, values);
    ++index;
  });
}

template <typename Record>
std::vector<Record> read_records(const Group& g) {
  const auto points = read_attribute<std::int64_t>(g.object(), "points");
  if (points < 0) g.context().fail(attribute_name(g.object(), "points"), "is negative");
  std::vector<Record> records(static_cast<std::size_t>(points));
  std::size_t index = 0;
  for_each_column(Record{}, [&](const auto& prototype, const RecordColumn& column) {
    using T = std::remove_cvref_t<decltype(prototype)>;
    const std::vector<T> values = read_vector<T>(g, column.name);
    if (values.size() != records.size()) {
      g.context().fail(attribute_name(g.object(), "points"),
                       std::to_string(points) + " while " + column.name + " has " +
                           std::to_string(values.size()) + " entries");
    }
    for (std::size_t i = 0; i < records.size(); ++i) set_column_value(records[i], index, values[i]);
    ++index;
  });
  return records;
}

template void write_records(const Group&, const std::vector<TestPoint>&);
template void write_records(const Group&, const std::vector<CurvePoint>&);
template std::vector<TestPoint> read_records(const Group&);
template std::vector<CurvePoint> read_records(const Group&);

void write_population(const Group& g, const ReceptiveFields& p) {
  for (const auto& [name, value] : p.attributes) write_attribute(g.object(), name, value);
  write_attribute(g.object(), "fields", p.count);
  for (const FieldColumn& c : p.columns) {
    std::vector<hsize_t> dims{static_cast<hsize_t>(p.count)};
    for (const std::size_t d : c.shape) dims.push_back(d);
    if (c.integer) {
      write_array(g, c.name, c.integers.data(), dims);
    } else {
      write_array(g, c.name, c.reals.data(), dims);
    }
  }
}

ReceptiveFields read_population(const Group& g) {
  ReceptiveFields p;
  p.count = read_attribute<std::int64_t>(g.object(), "fields");
  if (p.count < 0) g.context().fail(attribute_name(g.object(), "fields"), "is negative");
  for (const std::string& name : g.attributes()) {
    if (name == "fields") continue;
    p.attributes.emplace_back(name, read_attribute<std::int32_t>(g.object(), name));
  }
  for (const std::string& name : g.members()) {
    FieldColumn c;
    c.name = name;
    std::vector<hsize_t> dims;
    c.integer = dataset_class(g, name) == H5T_INTEGER;
    if (c.integer) {
      Array<std::int64_t> a = read_array<std::int64_t>(g, name, -1);
      dims = a.dims;
      c.integers = std::move(a.data);
    } else {
      Array<double> a = read_array<double>(g, name, -1);
      dims = a.dims;
      c.reals = std::move(a.data);
    }
    if (dims.empty() || dims[0] != static_cast<hsize_t>(p.count)) {
      g.fail(name, "has " + std::to_string(dims.empty() ? 0 : dims[0]) + " rows, but the group " +
                       "holds " + std::to_string(p.count) + " fields");
    }
    c.shape.assign(dims.begin() + 1, dims.end());
    p.columns.push_back(std::move(c));
  }
  p.sort_by_name();
  return p;
}

bool has_movement(const MovementTrace& m) {
  return m.q.rows() > 0 || !m.distance.empty();
}

void write_movement(const Group& g, const MovementTrace& m) {
  write_attribute(g.object(), "switch_at", std::int32_t{m.switch_at});
  write_attribute(g.object(), "reached_at", std::int32_t{m.reached_at});
  write_rows(g, "q", m.q);
  write_rows(g, "cartesian", m.cartesian);
  write_rows(g, "egocentric", m.egocentric);
  write_vector(g, "distance", m.distance);
}

namespace {

void require_shape(const Group& g, const std::string& name, const Rows& m, Eigen::Index rows,
                   Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) {
    g.fail(name, "has shape " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) +
                     ", expected " + std::to_string(rows) + " x " + std::to_string(cols));
  }
}

MovementTrace read_movement(const Group& g) {
  MovementTrace m;
  m.switch_at = read_attribute<std::int32_t>(g.object(), "switch_at");
  m.reached_at = read_attribute<std::int32_t>(g.object(), "reached_at");
  m.q = read_rows(g, "q");
  m.cartesian = read_rows(g, "cartesian");
  m.egocentric = read_rows(g, "egocentric");
  m.distance = read_vector<double>(g, "distance");
  const Eigen::Index steps = m.q.rows();
  require_shape(g, "cartesian", m.cartesian, steps, 3);
  require_shape(g, "egocentric", m.egocentric, steps, 3);
  require_length(g, "distance", m.distance.size(), static_cast<std::size_t>(steps));
  return m;
}

}  // namespace

std::string trial_group_name(int trial) {
  char name[32];
  std::snprintf(name, sizeof name, "trial-%03d", trial);
  return name;
}

std::string trial_result_path(const std::string& study_dir, const std::string& experiment,
                              int trial) {
  XCSFARM_CHECK(trial >= 0, "negative trial index");
  return (fs::path(study_dir) / "trials" / experiment / (trial_group_name(trial) + ".h5")).string();
}

void write_trial_file(const std::string& path, const Manifest& manifest,
                      const Experiment& experiment, int trial, const TrialRecords& records) {
  write_durably(path, [&](Group& root) {
    const Object o = root.object();
    write_attribute(o, "format", std::string(kTrialFormat));
    write_attribute(o, "schema_version", std::int32_t{kResultsSchemaVersion});
    write_attribute(o, "study", manifest.study);
    write_attribute(o, "experiment", experiment.name);
    write_attribute(o, "trial", std::int32_t{trial});
    write_attribute(o, "seed", trial_seed(manifest, experiment, trial));
    write_attribute(o, "config", experiment.resolved.dump());
    write_attribute(o, "config_hash", experiment.hash);
    write_attribute(o, "engine_version", version_string());
    write_records(root.create("tests"), records.tests);
    write_records(root.create("curve"), records.curve);
    write_population(root.create("population"), records.population);
    if (has_movement(records.movement)) write_movement(root.create("movement"), records.movement);
    write_array(root.create("timing"), "seconds", &records.seconds, {});
  });
}

TrialFile read_trial_file(const std::string& path, const Experiment& experiment) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const Context ctx{path, true};
  const Handle file = open_for_reading(ctx, kTrialFormat, kResultsSchemaVersion);
  const Group root = Group::root(file.get(), ctx);
  const std::string name = read_string_attribute(root.object(), "experiment");
  if (name != experiment.name) {
    throw InputError(path,
                     "a trial of experiment '" + name + "', expected '" + experiment.name + "'");
  }
  const std::string hash = read_string_attribute(root.object(), "config_hash");
  if (hash != experiment.hash &&
      !same_configuration(read_string_attribute(root.object(), "config"), experiment)) {
    throw InputError(path, "written under configuration hash " + hash + ", but experiment '" +
                               experiment.name + "' now has hash " + experiment.hash +
                               " (the configuration changed)");
  }
  TrialFile f;
  f.study = read_string_attribute(root.object(), "study");
  f.trial = read_attribute<std::int32_t>(root.object(), "trial");
  f.seed = read_attribute<std::uint64_t>(root.object(), "seed");
  f.records.tests = read_records<TestPoint>(root.open("tests"));
  f.records.curve = read_records<CurvePoint>(root.open("curve"));
  f.records.population = read_population(root.open("population"));
  if (root.has("movement")) f.records.movement = read_movement(root.open("movement"));
  const Group timing = root.open("timing");
  f.records.seconds = read_array<double>(timing, "seconds", 0).data.at(0);
  return f;
}

TrialFile read_trial_file(const std::string& path, const Manifest& manifest,
                          const Experiment& experiment, int trial) {
  TrialFile f = read_trial_file(path, experiment);
  if (f.study != manifest.study) {
    throw InputError(path, "a trial of study '" + f.study + "', expected '" + manifest.study + "'");
  }
  const std::uint64_t seed = trial_seed(manifest, experiment, trial);
  if (f.trial != trial || f.seed != seed) {
    throw InputError(path, "holds trial " + std::to_string(f.trial) + " with seed " +
                               std::to_string(f.seed) + ", expected trial " +
                               std::to_string(trial) + " with seed " + std::to_string(seed));
  }
  return f;
}

}  // namespace xcsfarm::engine
