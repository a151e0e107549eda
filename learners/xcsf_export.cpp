// XCSF's statistics and its population as named columns (core/receptive_fields.hpp).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>

#include "core/errors.hpp"
#include "learners/ellipsoid.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// D = A^T A of a field's shape A (n x n, row-major) into `out` (n x n, row-major): the `shapes`
// column, computed one way for the export and for the check of an imported population.
void activity_shape(int n, const double* a, double* out) {
  const Eigen::Map<const RowMajor> shape(a, n, n);
  Eigen::Map<RowMajor>(out, n, n) = shape.transpose() * shape;
}

[[noreturn]] void fail_population(const std::string& source, const std::string& where,
                                  const std::string& rule) {
  throw InputError(source + where, rule);
}

}  // namespace

nlohmann::json evolution_json(const XcsfStatistics& s) {
  return {{"covering_events", s.covering_events},
          {"ga_events", s.ga_events},
          {"offspring_subsumed", s.offspring_subsumed},
          {"offspring_merged", s.offspring_merged},
          {"offspring_inserted", s.offspring_inserted},
          {"mean_match_set", s.iterations > 0 ? static_cast<double>(s.match_set_sum) /
                                                    static_cast<double>(s.iterations)
                                              : 0.0}};
}

XcsfStatistics Xcsf::statistics() const {
  XcsfStatistics s;
  s.macro = macro_size();
  s.micro = micro_;
  s.iterations = iteration_;
  s.learning_iterations = learning_iterations_;
  static_cast<XcsfEventCounts&>(s) = events_;
  s.learning_share =
      iteration_ > 0 ? static_cast<double>(learning_iterations_) / static_cast<double>(iteration_)
                     : 0.0;
  s.condensing = condensing_;
  return s;
}

ReceptiveFields Xcsf::export_population() const {
  ReceptiveFields e;
  const int k = macro_size();
  const auto n = static_cast<std::size_t>(n_), m = static_cast<std::size_t>(m_),
             p = static_cast<std::size_t>(p_);
  e.count = k;
  e.attributes = {{"condition_dim", n_},
                  {"prediction_dim", p_},
                  {"output_dim", m_},
                  {"offset", options_.offset ? 1 : 0}};
  e.columns.reserve(11);  // the references below stay valid
  FieldColumn& centres = e.add_reals("centres", {n});
  FieldColumn& stretch = e.add_reals("stretches", {n});
  FieldColumn& angle = e.add_reals("angles", {static_cast<std::size_t>(angle_count(n_))});
  FieldColumn& shapes = e.add_reals("shapes", {n, n});
  FieldColumn& jacobians = e.add_reals("jacobians", {m, p});
  FieldColumn& offsets = e.add_reals("offsets", {options_.offset ? m : 0});
  FieldColumn& numerosity = e.add_integers("numerosity");
  FieldColumn& experience = e.add_integers("experience");
  FieldColumn& fitness = e.add_reals("fitness", {});
  FieldColumn& error = e.add_reals("error", {});
  FieldColumn& set_size = e.add_reals("set_size", {});
  for (int i = 0; i < k; ++i) {
    const auto f = static_cast<std::size_t>(i);
    const Eigen::Map<const Eigen::MatrixXd> w(weights(i), m_, q_);
    std::copy_n(centre(i), n, centres.reals.begin() + f * n);
    std::copy_n(stretches(i), n, stretch.reals.begin() + f * n);
    std::copy_n(angles(i), angle.entries_per_field(),
                angle.reals.begin() + f * angle.entries_per_field());
    activity_shape(n_, shape(i), shapes.reals.data() + f * n * n);
    Eigen::Map<RowMajor>(jacobians.reals.data() + f * m * p, m_, p_) = w.leftCols(p_);
    if (options_.offset) {
      for (int o = 0; o < m_; ++o) offsets.reals[f * m + o] = w(o, p_);
    }
    const FieldStats& s = stats_[i];
    numerosity.integers[f] = s.numerosity;
    experience.integers[f] = s.experience;
    fitness.reals[f] = s.fitness;
    error.reals[f] = s.error;
    set_size.reals[f] = s.set_size;
  }
  return e;
}

}  // namespace xcsfarm::learners

namespace xcsfarm::learners {

Xcsf Xcsf::from_population(const XcsfDims& dims, const XcsfOptions& options,
                           std::int64_t total_iterations, const ReceptiveFields& population,
                           const std::string& source) {
  Xcsf x(dims, options, total_iterations);
  const int n = x.n_, m = x.m_, p = x.p_;
  const auto k = population.count;
  const auto fail = [&source](const std::string& where, const std::string& rule) {
    fail_population(source, where, rule);
  };
  for (const auto& [key, want] : {std::pair<const char*, int>{"condition_dim", n},
                                  {"prediction_dim", p},
                                  {"output_dim", m},
                                  {"offset", options.offset ? 1 : 0}}) {
    // A named copy: clang before 16 cannot capture a structured binding in a lambda.
    const std::string name = key;
    const auto it = std::find_if(population.attributes.begin(), population.attributes.end(),
                                 [&](const auto& a) { return a.first == name; });
    if (it == population.attributes.end() || it->second != want) {
      fail(std::string("/") + name, "must be " + std::to_string(want) +
                                        " for this configuration's learner (a population of "
                                        "another arm or configuration)");
    }
  }
  if (k < 0 || k > x.capacity_) {
    fail("/fields", "must be in [0, " + std::to_string(x.capacity_) + "] (max_population + 4)");
  }
  const auto column = [&](const char* name, std::size_t width, bool integer) -> const FieldColumn& {
    const FieldColumn* c = population.column(name);
    if (c == nullptr) fail_population(source, std::string("/") + name, "is missing");
    const std::size_t size = integer ? c->integers.size() : c->reals.size();
    if (c->integer != integer || c->entries_per_field() != width ||
        size != static_cast<std::size_t>(k) * width) {
      fail(std::string("/") + name, "has the wrong type or shape for this learner");
    }
    return *c;
  };
  const auto nn = static_cast<std::size_t>(n);
  const auto angles = static_cast<std::size_t>(angle_count(n));
  const FieldColumn& centres = column("centres", nn, false);
  const FieldColumn& stretches = column("stretches", nn, false);
  const FieldColumn& angle = column("angles", angles, false);
  const FieldColumn& shapes = column("shapes", nn * nn, false);
  const FieldColumn& jacobians = column("jacobians", static_cast<std::size_t>(m * p), false);
  const FieldColumn& offsets =
      column("offsets", options.offset ? static_cast<std::size_t>(m) : 0, false);
  const FieldColumn& numerosity = column("numerosity", 1, true);
  const FieldColumn& experience = column("experience", 1, true);
  const FieldColumn& fitness = column("fitness", 1, false);
  const FieldColumn& error = column("error", 1, false);
  const FieldColumn& set_size = column("set_size", 1, false);

  std::vector<double> geometry(static_cast<std::size_t>(x.geo_stride_)),
      genome(static_cast<std::size_t>(x.gen_stride_)), w(static_cast<std::size_t>(x.w_stride_)),
      v(static_cast<std::size_t>(x.v_stride_)), rotation(nn * nn), check(nn * nn);
  x.reset_gain(v.data());
  for (std::int64_t i = 0; i < k; ++i) {
    const auto f = static_cast<std::size_t>(i);
    const std::string field = "field " + std::to_string(i);
    std::copy_n(centres.reals.begin() + f * nn, nn, geometry.begin());
    std::copy_n(stretches.reals.begin() + f * nn, nn, genome.begin());
    std::copy_n(angle.reals.begin() + f * angles, angles, genome.begin() + n);
    for (int j = 0; j < n; ++j) {
      if (!(genome[j] > 0.0) || !std::isfinite(genome[j]) || !std::isfinite(geometry[j])) {
        fail("/stretches", field + " has a non-finite centre or a stretch that is not positive");
      }
    }
    shape_from_genome(n, genome.data(), genome.data() + n, options.rotation_order,
                      geometry.data() + 2 * n, geometry.data() + n, rotation.data());
    // The stored shape must follow from the genome as this learner builds it: otherwise the
    // population came from another engine or configuration and would be tested as another model.
    activity_shape(n, geometry.data() + 2 * n, check.data());
    if (std::memcmp(check.data(), shapes.reals.data() + f * nn * nn, nn * nn * sizeof(double)) !=
        0) {
      fail("/shapes", field +
                          ": does not follow from its stretches and angles as this "
                          "configuration builds ellipsoids (a population of another engine or "
                          "configuration, e.g. another rotation_order)");
    }
    // W (m x q, column-major): the Jacobian's p columns, then the offset.
    for (int o = 0; o < m; ++o) {
      for (int j = 0; j < p; ++j) {
        w[static_cast<std::size_t>(j * m + o)] =
            jacobians
                .reals[f * static_cast<std::size_t>(m * p) + static_cast<std::size_t>(o * p + j)];
      }
      if (options.offset) {
        w[static_cast<std::size_t>(p * m + o)] = offsets.reals[f * static_cast<std::size_t>(m) + o];
      }
    }
    FieldStats s;
    s.numerosity = numerosity.integers[f];
    s.experience = experience.integers[f];
    s.fitness = fitness.reals[f];
    s.error = error.reals[f];
    s.set_size = set_size.reals[f];
    s.time_stamp = total_iterations;
    if (s.numerosity < 1 || s.experience < 0) {
      fail("/numerosity", field + " has a numerosity below 1 or a negative experience");
    }
    x.append_field(geometry.data(), genome.data(), w.data(), v.data(), s, nullptr);
  }
  if (x.micro_ > static_cast<std::int64_t>(options.max_population) + 4) {
    fail("/numerosity", "sums to " + std::to_string(x.micro_) + ", more than max_population + 4");
  }
  x.iteration_ = total_iterations;
  x.condensing_ = x.condensation_iteration_ >= 0 && total_iterations > x.condensation_iteration_;
  return x;
}

}  // namespace xcsfarm::learners
