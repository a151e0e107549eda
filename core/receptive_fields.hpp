#pragma once
// A learnt population of receptive fields for analysis and results files, whatever the learner:
// one row per field, in named columns of plain numbers (what HDF5 and numpy hold directly).
//
// By convention a population has the columns
//   centres    (K x n)      the centres in the learner's normalised condition space,
//   shapes     (K x n x n)  D of the activity exp(-(x - c)^T D (x - c)) (paper eq. 5),
//   jacobians  (K x m x p)  the local linear models, in the learner's own units,
// from which the engine derives what it reports (the extents of Fig. 8); a learner adds columns
// of its own (XCSF: stretches, angles, numerosity, fitness, ...) and integer attributes
// (condition_dim, ...). A learner without fields (the oracle) has an empty population.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace xcsfarm {

struct FieldColumn {
  std::string name;
  std::vector<std::size_t> shape;  // of one field's entry: {} a number, {n} a row, {n, n} ...
  bool integer = false;
  std::vector<double> reals;           // K x product(shape), row-major (when !integer)
  std::vector<std::int64_t> integers;  // the same (when integer)

  bool operator==(const FieldColumn&) const = default;

  std::size_t entries_per_field() const {
    std::size_t n = 1;
    for (const std::size_t d : shape) n *= d;
    return n;
  }
};

struct ReceptiveFields {
  std::int64_t count = 0;  // K
  std::vector<std::pair<std::string, std::int32_t>> attributes;
  std::vector<FieldColumn> columns;

  bool operator==(const ReceptiveFields&) const = default;

  // Puts the attributes and the columns in name order, the order of a results file.
  void sort_by_name() {
    std::sort(attributes.begin(), attributes.end());
    std::sort(columns.begin(), columns.end(),
              [](const FieldColumn& a, const FieldColumn& b) { return a.name < b.name; });
  }

  const FieldColumn* column(std::string_view name) const {
    for (const FieldColumn& c : columns) {
      if (c.name == name) return &c;
    }
    return nullptr;
  }
  // Appends a column of reals (K x product(shape)) for the caller to fill.
  FieldColumn& add_reals(std::string name, std::vector<std::size_t> shape) {
    FieldColumn c{std::move(name), std::move(shape), false, {}, {}};
    c.reals.assign(static_cast<std::size_t>(count) * c.entries_per_field(), 0.0);
    columns.push_back(std::move(c));
    return columns.back();
  }
  FieldColumn& add_integers(std::string name) {
    FieldColumn c{std::move(name), {}, true, {}, {}};
    c.integers.assign(static_cast<std::size_t>(count), 0);
    columns.push_back(std::move(c));
    return columns.back();
  }
};

}  // namespace xcsfarm
