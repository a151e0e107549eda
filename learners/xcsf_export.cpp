// XCSF's statistics and its population as named columns (core/receptive_fields.hpp).

#include <nlohmann/json.hpp>

#include "learners/ellipsoid.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::learners {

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
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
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
    const Eigen::Map<const RowMajor> a(shape(i), n_, n_);
    const Eigen::Map<const Eigen::MatrixXd> w(weights(i), m_, q_);
    std::copy_n(centre(i), n, centres.reals.begin() + f * n);
    std::copy_n(stretches(i), n, stretch.reals.begin() + f * n);
    std::copy_n(angles(i), angle.entries_per_field(),
                angle.reals.begin() + f * angle.entries_per_field());
    Eigen::Map<RowMajor>(shapes.reals.data() + f * n * n, n_, n_) = a.transpose() * a;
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
