#pragma once
// What the research diagnostics share: reading a trial configuration, quantiles and correlations,
// and the columns of a learnt population (core/receptive_fields.hpp) by name.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/receptive_fields.hpp"
#include "engine/records.hpp"
#include "engine/trial_config.hpp"

namespace diagnostics {

// The JSON document of file `path` (a trial configuration, as for `xcsf-arm trial --config`).
inline nlohmann::json read_json(const char* path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(std::string("cannot read ") + path);
  return nlohmann::json::parse(in);
}

// The p-quantile of `v` (the element at floor(p (size - 1)) of the sorted values); 0 when empty.
inline double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

// The upper median (the element at size / 2 of the sorted values); 0 when empty.
inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

inline double mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (const double a : v) sum += a;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size());
}

// Pearson's correlation of a and b (equal sizes).
inline double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = mean(a), mb = mean(b);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

// The slope of the least-squares line of b on a.
inline double slope(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = mean(a), mb = mean(b);
  double sab = 0.0, saa = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
  }
  return sab / saa;
}

// Read access to a population's columns by name: real(name, field, entry) and integer(name,
// field). A missing column throws, naming it.
class Fields {
 public:
  explicit Fields(const xcsfarm::ReceptiveFields& population) : population_(population) {}

  std::int64_t count() const { return population_.count; }
  const xcsfarm::FieldColumn& column(const std::string& name) const {
    const xcsfarm::FieldColumn* c = population_.column(name);
    if (c == nullptr) throw std::runtime_error("the population has no column " + name);
    return *c;
  }
  // Field k's entries of column `name` (entries_per_field() of them, row-major).
  const double* row(const std::string& name, std::int64_t k) const {
    const xcsfarm::FieldColumn& c = column(name);
    return c.reals.data() + static_cast<std::size_t>(k) * c.entries_per_field();
  }
  double real(const std::string& name, std::int64_t k, std::size_t entry = 0) const {
    return row(name, k)[entry];
  }
  double integer(const std::string& name, std::int64_t k) const {
    return static_cast<double>(column(name).integers[static_cast<std::size_t>(k)]);
  }

 private:
  const xcsfarm::ReceptiveFields& population_;
};

// The share of learning iterations that triggered learning, from a trial's learning curve: the
// mean over its points (each the share over one record interval, so over the whole run when the
// iterations are a multiple of the interval).
inline double learning_share(const std::vector<xcsfarm::engine::CurvePoint>& curve) {
  double sum = 0.0;
  for (const xcsfarm::engine::CurvePoint& p : curve) sum += p.learning_share;
  return curve.empty() ? 0.0 : sum / static_cast<double>(curve.size());
}

}  // namespace diagnostics
