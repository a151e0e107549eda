#include "learners/xcsf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/check.hpp"
#include "core/target_clones.hpp"
#include "learners/ellipsoid.hpp"
#include "learners/rls.hpp"
#include "learners/xcsf_detail.hpp"

namespace xcsfarm::learners {

using namespace detail;

namespace {

std::vector<InputProblem> validate_dims(const XcsfDims& d) {
  std::vector<InputProblem> problems;
  if (d.condition_dim < 1) problems.push_back({"condition_dim", "must be at least 1"});
  if (d.output_dim < 1) problems.push_back({"output_dim", "must be at least 1"});
  if (d.prediction_input == PredictionInput::kSeparate && d.prediction_dim < 1) {
    problems.push_back({"prediction_dim", "must be at least 1"});
  }
  if (d.prediction_input == PredictionInput::kCentredCondition &&
      d.prediction_dim != d.condition_dim) {
    problems.push_back({"prediction_dim", "must equal condition_dim for centred-condition input"});
  }
  return problems;
}
}  // namespace

Xcsf::Xcsf(const XcsfDims& dims, const XcsfOptions& options, std::int64_t total_iterations)
    : dims_(dims), options_(options) {
  std::vector<InputProblem> problems = validate_dims(dims);
  for (auto& p : validate(options)) problems.push_back(std::move(p));
  if (total_iterations < 0) problems.push_back({"total_iterations", "must be at least 0"});
  if (!problems.empty()) throw InputError(std::move(problems));
  n_ = dims.condition_dim;
  p_ = dims.prediction_dim;
  m_ = dims.output_dim;
  q_ = p_ + (options.offset ? 1 : 0);
  geo_stride_ = 2 * n_ + n_ * n_;
  gen_stride_ = n_ + angle_count(n_);
  w_stride_ = m_ * q_;
  v_stride_ = q_ * q_;
  integral_nu_ = options.nu == std::floor(options.nu) && options.nu <= 64.0
                     ? static_cast<int>(options.nu)
                     : -1;
  if (total_iterations > 0) {
    condensation_iteration_ = static_cast<std::int64_t>(
        std::llround(options.condensation_start * static_cast<double>(total_iterations)));
  }
  // Covering adds one field and the GA two before deletion restores the bound.
  capacity_ = static_cast<std::int64_t>(options.max_population) + 4;
  reserve_storage();
  // (1 - tau)^k for every possible numerosity k (at most N): the chance that none of a field's k
  // micro-classifiers enters a tournament.
  stay_out_.resize(static_cast<std::size_t>(options.max_population) + 1);
  for (std::size_t k = 0; k < stay_out_.size(); ++k) {
    stay_out_[k] = std::pow(1.0 - options.tau, static_cast<double>(k));
  }
}

double Xcsf::storage_bytes(const XcsfDims& dims, const XcsfOptions& options) {
  const double n = dims.condition_dim, m = dims.output_dim,
               q = dims.prediction_dim + (options.offset ? 1 : 0);
  const double capacity = static_cast<double>(options.max_population) + 4;
  // Per field, in doubles, as reserve_storage(), MatchIndex::reset() and prepare() reserve them:
  // geometry, genome, weights, gain and statistics; the index's box centre, half-widths, radius,
  // Lipschitz bound and shape; and one workspace (workspace_bytes()).
  const double learner = (2 * n + n * n) + (n + n * (n - 1) / 2) + m * q + q * q +
                         static_cast<double>(sizeof(FieldStats)) / sizeof(double);
  const double index = n + n + 1 + 1 + n * n;
  return capacity * (learner + index) * sizeof(double) + workspace_bytes(dims, options);
}

double Xcsf::workspace_bytes(const XcsfDims& dims, const XcsfOptions& options) {
  const double n = dims.condition_dim, m = dims.output_dim;
  const double capacity = static_cast<double>(options.max_population) + 4;
  // Per field: the match set, distances, predictions and scratch, the tracker's memo and the
  // tournament table; up to 7-D the tracker's compact copy (centre, half-widths and shape, its
  // sweep's three results, slot and field indices and the lists of the fields entering and
  // leaving it).
  const double workspace = 1 + 1 + m + 1 + 1 + 1;
  const double copy = n <= 7 ? (2 * n + n * n) + 3 + 2 : 0.0;
  return capacity * (workspace + copy) * sizeof(double);
}

void Xcsf::reserve_storage() {
  const auto cap = static_cast<std::size_t>(capacity_);
  geometry_.reserve(cap * geo_stride_);
  genome_.reserve(cap * gen_stride_);
  weights_.reserve(cap * w_stride_);
  gains_.reserve(cap * v_stride_);
  stats_.reserve(cap);
  index_.reset(n_, capacity_);
}

XcsfWorkspace::XcsfWorkspace(const Xcsf& learner) {
  learner.prepare(*this);
}

void Xcsf::prepare(XcsfWorkspace& w) const {
  if (w.n_ == n_ && w.m_ == m_ && w.q_ == q_ && w.capacity_ >= capacity_) return;
  const auto cap = static_cast<std::size_t>(capacity_);
  w.n_ = n_;
  w.m_ = m_;
  w.q_ = q_;
  w.capacity_ = capacity_;
  w.x_.setZero(n_);
  w.match_.reserve(cap);
  w.d2_.reserve(cap);
  w.match_predictions_.reserve(cap * m_);
  w.scratch_.reserve(cap);
  w.block_sums_.reserve(cap / 64 + 1);
  w.system_.assign(m_, 0.0);
  w.errors_.assign(m_, 0.0);
  w.input_.assign(q_, 0.0);
  w.v_phi_.assign(q_, 0.0);
  w.point_.assign(n_, 0.0);
  for (Child& c : w.children_) {
    c.geometry.assign(geo_stride_, 0.0);
    c.genome.assign(gen_stride_, 0.0);
    c.weights.assign(w_stride_, 0.0);
    c.gain.assign(v_stride_, 0.0);
    c.rotation.assign(n_ * n_, 0.0);
    c.parent_stretches.assign(n_, 0.0);
    c.parent_rotation.assign(n_ * n_, 0.0);
  }
  w.open_ = false;
}

// ---- matching and prediction -------------------------------------------------------------------

// Keeps the matching index's copies of field i in step with its geometry.
void Xcsf::sync_box(int i, MatchTracker* keep) {
  index_.update(i, centre(i), half_widths(i), shape(i), stretches(i), keep);
}

int Xcsf::closest(const double* x) const {
  int best = -1;
  double best_distance = 0.0;
  for (int i = 0; i < macro_size(); ++i) {
    const double d = squared_distance(n_, centre(i), shape(i), x);
    if (best < 0 || d < best_distance) {
      best = i;
      best_distance = d;
    }
  }
  return best;
}

void Xcsf::field_input(int i, const double* x, const double* phi, double* out) const {
  if (dims_.prediction_input == PredictionInput::kCentredCondition) {
    const double* c = centre(i);
    for (int j = 0; j < n_; ++j) out[j] = x[j] - c[j];
  } else {
    for (int j = 0; j < p_; ++j) out[j] = phi[j];
  }
  if (options_.offset) out[p_] = 1.0;
}

void Xcsf::field_predict(int i, const double* x, const double* phi, double* out) const {
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  field_accumulate(i, x, phi, 1.0, out);
}

void Xcsf::field_accumulate(int i, const double* x, const double* phi, double weight,
                            double* out) const {
  const double* w = weights(i);
  const bool centred = dims_.prediction_input == PredictionInput::kCentredCondition;
  const double* c = centre(i);
  if (options_.offset) {
    for (int o = 0; o < m_; ++o) out[o] += weight * w[p_ * m_ + o];
  }
  for (int j = 0; j < p_; ++j) {
    const double v = weight * (centred ? x[j] - c[j] : phi[j]);
    const double* column = w + j * m_;
    for (int o = 0; o < m_; ++o) out[o] += column[o] * v;
  }
}

bool Xcsf::closest_matching() const {
  return condensing_ && options_.condensation_closest > 0 && macro_size() > 0;
}

// During condensation the learner matches by closest classifiers; it predicts as it learns.
void Xcsf::predict_closest(const double* x, const double* phi, double* out) const {
  std::array<int, kMaxCondensationClosest> set;
  const int count = closest_set(x, set.data());
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  double fitness_sum = 0.0;
  for (int a = 0; a < count; ++a) {
    field_accumulate(set[a], x, phi, stats_[set[a]].fitness, out);
    fitness_sum += stats_[set[a]].fitness;
  }
  if (fitness_sum > 0.0) {
    for (int o = 0; o < m_; ++o) out[o] /= fitness_sum;
    return;
  }
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  for (int a = 0; a < count; ++a) field_accumulate(set[a], x, phi, 1.0, out);
  for (int o = 0; o < m_; ++o) out[o] /= static_cast<double>(count);
}

void Xcsf::predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>& phi,
                   Eigen::Ref<Eigen::VectorXd> out) const {
  XCSFARM_CHECK(x.size() == n_ && out.size() == m_, "predict: wrong input or output size");
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(!separate || phi.size() == p_, "predict: phi has the wrong size");
  const double* px = x.data();
  const double* pphi = separate ? phi.data() : nullptr;
  if (closest_matching()) return predict_closest(px, pphi, out.data());
  // The fitness- or equally weighted sum of the matching fields' predictions.
  predict_threshold(px, pphi, out.data(), [&](bool weighted, double* sum, double& weight_sum) {
    for (int o = 0; o < m_; ++o) sum[o] = 0.0;
    weight_sum = 0.0;
    int matched = 0;
    for_each_match(px, [&](int i, double) {
      const double weight = weighted ? stats_[i].fitness : 1.0;
      field_accumulate(i, px, pphi, weight, sum);
      weight_sum += weight;
      ++matched;
    });
    return matched;
  });
}

template <typename Accumulate>
void Xcsf::predict_threshold(const double* x, const double* phi, double* out,
                             Accumulate&& accumulate) const {
  double weight_sum = 0.0;
  int matched = accumulate(true, out, weight_sum);
  if (matched > 0 && weight_sum <= 0.0) {  // every fitness zero: the plain mean
    matched = accumulate(false, out, weight_sum);
  }
  if (matched > 0) {
    for (int o = 0; o < m_; ++o) out[o] /= weight_sum;
    return;
  }
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  if (const int c = closest(x); c >= 0) field_accumulate(c, x, phi, 1.0, out);
}

Eigen::VectorXd Xcsf::predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::VectorXd>& phi) const {
  Eigen::VectorXd out(m_);
  predict(x, phi, out);
  return out;
}

void Xcsf::local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out,
                        const double* row_scale, const double* column_scale) const {
  XCSFARM_CHECK(x.size() == n_, "local_models: x has the wrong size");
  XCSFARM_CHECK(out.task_dim() == m_ && out.dof() == p_, "local_models: set has the wrong shape");
  control_models(
      x.data(), [&](auto&& f) { for_each_match(x.data(), f); },
      [&](int i, double d2) { copy_model(i, d2, out, row_scale, column_scale); });
}

template <typename Match, typename Sink>
void Xcsf::control_models(const double* x, Match&& match, Sink&& sink) const {
  const std::int64_t experienced = control_experience();
  bool any = false;
  match([&](int i, double d) {
    if (stats_[i].experience < experienced) return;
    sink(i, d);
    any = true;
  });
  if (!any) closest_fallback(x, sink);
}

bool Xcsf::control_falls_back() const {
  return (condensing_ || options_.control_fallback_always) && options_.condensation_closest > 0 &&
         macro_size() > 0;
}

template <typename Sink>
void Xcsf::closest_fallback(const double* x, Sink&& sink) const {
  // No experienced field matches. During condensation covering has stopped, and learn() and
  // predict() use the closest-classifier set; the controller falls back to the same set, so no
  // posture is left without a model. With control_fallback_always also before condensation.
  if (!control_falls_back()) return;
  const std::int64_t experienced = control_experience();
  std::array<int, kMaxCondensationClosest> set;
  const int count = closest_set(x, set.data());
  for (int a = 0; a < count; ++a) {
    const int i = set[a];
    if (stats_[i].experience < experienced) continue;
    sink(i, squared_distance(n_, centre(i), shape(i), x));
  }
}

void Xcsf::copy_model(int i, double d2, LocalModelSet& out, const double* row_scale,
                      const double* column_scale) const {
  double* j = out.append_uninitialised(std::exp(-d2));
  model_jacobian(i, row_scale, column_scale, j);
}

void Xcsf::model_jacobian(int i, const double* row_scale, const double* column_scale,
                          double* j) const {
  // J (m x p, column-major: the first m * p weights), each entry (row_scale[o] * J_ok) *
  // column_scale[k] when scaled.
  const double* w = weights(i);
  if (row_scale == nullptr) {
    std::copy(w, w + m_ * p_, j);
    return;
  }
  if (m_ == 3) {
    // The arm's case (3 task-space outputs), the same products with the row scales in registers.
    const double r0 = row_scale[0], r1 = row_scale[1], r2 = row_scale[2];
    for (int k = 0; k < p_; ++k) {
      const double c = column_scale[k];
      const double* wk = w + 3 * k;
      double* jk = j + 3 * k;
      jk[0] = r0 * wk[0] * c;
      jk[1] = r1 * wk[1] * c;
      jk[2] = r2 * wk[2] * c;
    }
    return;
  }
  for (int k = 0; k < p_; ++k) {
    for (int o = 0; o < m_; ++o) j[k * m_ + o] = row_scale[o] * w[k * m_ + o] * column_scale[k];
  }
}

// ---- matching once, along a path ----------------------------------------------------------------

void Xcsf::match(const Eigen::Ref<const Eigen::VectorXd>& x, XcsfWorkspace& w) const {
  XCSFARM_CHECK(x.size() == n_, "match: x has the wrong size");
  prepare(w);
  w.x_ = x;
  w.open_ = true;
  w.match_.clear();
  w.d2_.clear();
  index_.for_each_match_tracked(w.x_.data(), field_geometry(), w.tracker_, [&](int i, double d) {
    w.match_.push_back(i);
    w.d2_.push_back(d);
  });
}

void Xcsf::local_models(const XcsfWorkspace& w, LocalModelSet& out, const double* row_scale,
                        const double* column_scale) const {
  XCSFARM_CHECK(w.open_, "local_models: no match()");
  XCSFARM_CHECK(out.task_dim() == m_ && out.dof() == p_, "local_models: set has the wrong shape");
  control_models(w.x_.data(), remembered_match(w),
                 [&](int i, double d2) { copy_model(i, d2, out, row_scale, column_scale); });
}

void Xcsf::local_model_keys(const XcsfWorkspace& w, LocalModelSet& out) const {
  XCSFARM_CHECK(w.open_, "local_model_keys: no match()");
  control_models(w.x_.data(), remembered_match(w),
                 [&](int i, double d2) { out.append_constant(std::exp(-d2), i); });
}

void Xcsf::predict(const XcsfWorkspace& w, const Eigen::Ref<const Eigen::VectorXd>& phi,
                   Eigen::Ref<Eigen::VectorXd> out) const {
  XCSFARM_CHECK(w.open_, "predict: no match()");
  XCSFARM_CHECK(out.size() == m_, "predict: wrong output size");
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(!separate || phi.size() == p_, "predict: phi has the wrong size");
  const double* px = w.x_.data();
  const double* pphi = separate ? phi.data() : nullptr;
  if (closest_matching()) return predict_closest(px, pphi, out.data());
  // Over the remembered match set (the same fields in the same order as a full pass).
  predict_threshold(px, pphi, out.data(), [&](bool weighted, double* sum, double& weight_sum) {
    for (int o = 0; o < m_; ++o) sum[o] = 0.0;
    weight_sum = 0.0;
    for (const int i : w.match_) {
      const double weight = weighted ? stats_[i].fitness : 1.0;
      field_accumulate(i, px, pphi, weight, sum);
      weight_sum += weight;
    }
    return static_cast<int>(w.match_.size());
  });
}

// ---- learning ----------------------------------------------------------------------------------

bool Xcsf::learn(XcsfWorkspace& w, const Eigen::Ref<const Eigen::VectorXd>& phi,
                 const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng) {
  XCSFARM_CHECK(w.open_, "learn: no match()");
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(y.size() == m_, "learn: wrong output size");
  XCSFARM_CHECK(!separate || phi.size() == p_, "learn: phi has the wrong size");
  w.open_ = false;
  return learn_at(w, separate ? phi.data() : nullptr, y.data(), rng, true);
}

bool Xcsf::learn(XcsfWorkspace& w, const Eigen::Ref<const Eigen::VectorXd>& x,
                 const Eigen::Ref<const Eigen::VectorXd>& phi,
                 const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng) {
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(x.size() == n_ && y.size() == m_, "learn: wrong input or output size");
  XCSFARM_CHECK(!separate || phi.size() == p_, "learn: phi has the wrong size");
  prepare(w);
  w.x_ = x;
  w.open_ = false;
  return learn_at(w, separate ? phi.data() : nullptr, y.data(), rng, false);
}

bool Xcsf::learn_at(XcsfWorkspace& w, const double* pphi, const double* y, Rng& rng, bool matched) {
  const double* px = w.x_.data();
  ++iteration_;
  if (!condensing_ && condensation_iteration_ >= 0 && iteration_ > condensation_iteration_) {
    start_condensation();  // changes gains only: a remembered match set stays valid
  }
  if (closest_matching()) {
    form_closest_set(w);
  } else {
    if (!matched) form_match_set(w);
    if (w.match_.empty() && condensing_ && macro_size() > 0) w.match_.push_back(closest(px));
  }
  if (w.match_.empty()) cover(w, y, rng);
  events_.match_set_sum += static_cast<std::int64_t>(w.match_.size());

  system_prediction(w, pphi);
  double error = 0.0;
  for (int o = 0; o < m_; ++o) error += std::abs(w.system_[o] - y[o]);
  if (options_.error_over_outputs == OutputError::kMean) error /= m_;
  w.error_ = error;
  const bool learned = !options_.learn_only_from_failures || error >= options_.eps0;
  if (!learned) return false;
  ++learning_iterations_;
  update_match_set(w, pphi, y);
  run_ga(w, rng);
  return true;
}

void Xcsf::form_match_set(XcsfWorkspace& w) const {
  w.match_.clear();
  for_each_match(w.x_.data(), [&](int i, double) { w.match_.push_back(i); });
}

// Closest-classifier matching (condensation): the fields nearest to x by d^2 (highest activity),
// nearest first (ties by lower index), until their numerosities reach
// options_.condensation_closest. The k nearest fields hold at least k micro-classifiers, so a
// sorted buffer of the k nearest suffices. Writes the fields to `out`; returns their count.
int Xcsf::closest_set(const double* x, int* out) const {
  const int k = std::min(options_.condensation_closest, macro_size());
  std::array<std::pair<double, int>, kMaxCondensationClosest> best;
  int filled = 0;
  for (int i = 0; i < macro_size(); ++i) {
    // Early exit once the partial sum reaches the k-th best (a full sum is the same value).
    const double bound = filled == k ? best[k - 1].first : HUGE_VAL;
    const double d = bounded_distance(n_, centre(i), shape(i), x, bound);
    if (filled == k && !(d < bound)) continue;
    int r = filled < k ? filled++ : k - 1;
    while (r > 0 && d < best[r - 1].first) {
      best[r] = best[r - 1];
      --r;
    }
    best[r] = {d, i};
  }
  int count = 0;
  std::int64_t numerosity = 0;
  while (count < filled && numerosity < options_.condensation_closest) {
    out[count] = best[count].second;
    numerosity += stats_[out[count]].numerosity;
    ++count;
  }
  return count;
}

void Xcsf::form_closest_set(XcsfWorkspace& w) const {
  w.match_.resize(static_cast<std::size_t>(std::min(options_.condensation_closest, macro_size())));
  w.match_.resize(static_cast<std::size_t>(closest_set(w.x_.data(), w.match_.data())));
}

// Covering (docs/DESIGN.md section 4): centre x, random stretches and angles, zero slopes and,
// with the offset term, the offset set to the observed y (as the authors' Java XCSF initialises
// its RLS prediction), so that a new field starts by predicting the sample it was made for.
void Xcsf::cover(XcsfWorkspace& w, const double* y, Rng& rng) {
  ++events_.covering_events;
  Child& c = w.children_[0];
  double* stretch = c.genome.data();
  double* angle = stretch + n_;
  for (int j = 0; j < n_; ++j) {
    stretch[j] = uniform(rng, options_.cover_stretch_min, options_.cover_stretch_max);
  }
  for (int a = 0; a < angle_count(n_); ++a) angle[a] = uniform(rng, 0.0, kTwoPi);
  std::copy(w.x_.data(), w.x_.data() + n_, c.geometry.begin());
  shape_from_genome(n_, stretch, angle, options_.rotation_order, c.geometry.data() + 2 * n_,
                    c.geometry.data() + n_, c.rotation.data());
  std::fill(c.weights.begin(), c.weights.end(), 0.0);
  if (options_.offset) std::copy(y, y + m_, c.weights.begin() + p_ * m_);
  reset_gain(c.gain.data());
  FieldStats s;
  s.fitness = kCoverFitness;
  s.time_stamp = iteration_;
  make_room(w, 1, rng);
  append_field(c.geometry.data(), c.genome.data(), c.weights.data(), c.gain.data(), s, &w.tracker_);
  w.match_.push_back(macro_size() - 1);
}

// kappa = 1 if eps <= eps0 (as the authors' Java XCSF), else alpha (eps0 / eps)^nu; an integral
// nu (the usual 5) by repeated squaring instead of std::pow.
double Xcsf::accuracy(double error) const {
  if (error <= options_.eps0) return 1.0;
  const double ratio = options_.eps0 / error;
  if (integral_nu_ < 0) return options_.alpha * std::pow(ratio, options_.nu);
  double result = 1.0, base = ratio;
  for (int e = integral_nu_; e > 0; e >>= 1) {
    if (e & 1) result *= base;
    base *= base;
  }
  return options_.alpha * result;
}

void Xcsf::reset_gain(double* v) const {
  std::fill(v, v + v_stride_, 0.0);
  for (int k = 0; k < q_; ++k) v[k * q_ + k] = options_.rls_init;
}

void Xcsf::system_prediction(XcsfWorkspace& w, const double* phi) const {
  const double* x = w.x_.data();
  double* out = w.system_.data();
  w.match_predictions_.resize(w.match_.size() * m_);
  double fitness_sum = 0.0;
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  for (std::size_t a = 0; a < w.match_.size(); ++a) {
    const int i = w.match_[a];
    double* p = w.match_predictions_.data() + a * m_;
    field_predict(i, x, phi, p);
    for (int o = 0; o < m_; ++o) out[o] += stats_[i].fitness * p[o];
    fitness_sum += stats_[i].fitness;
  }
  if (fitness_sum > 0.0) {
    for (int o = 0; o < m_; ++o) out[o] /= fitness_sum;
    return;
  }
  // All fitness zero: the plain mean.
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  for (std::size_t a = 0; a < w.match_.size(); ++a) {
    for (int o = 0; o < m_; ++o) out[o] += w.match_predictions_[a * m_ + o];
  }
  for (int o = 0; o < m_; ++o) out[o] /= static_cast<double>(w.match_.size());
}

void Xcsf::update_match_set(XcsfWorkspace& w, const double* phi, const double* y) {
  // Fixed-size paths for the classic 2-D problems (q = 3 with the offset, m = 1) and the arm's
  // 7-D velocity kinematics (q = 7, m = 3).
  if (q_ == 3 && m_ == 1) return update_fields<3, 1>(w, phi, y);
  if (q_ == 7 && m_ == 3) return update_fields<7, 3>(w, phi, y);
  update_fields<0, 0>(w, phi, y);
}

namespace {

// rls_update<7, 3> (the arm's local Jacobians: 7 joint velocities, 3 task outputs) built for
// AVX-512, AVX2 and the baseline (target_clones, as the matching kernels): vectorised across the
// independent entries of V phi, W and V, each computed in the same order, without fused
// multiply-adds, so every variant gives the same bits.
XCSFARM_CLONES void rls_update_7x3(const double* phi, const double* error, double lambda,
                                   double* weights, double* gain, double* v_phi) {
  rls_update<7, 3>(7, 3, phi, error, lambda, weights, gain, v_phi);
}

}  // namespace

template <int Q, int M>
void Xcsf::update_fields(XcsfWorkspace& w, const double* phi, const double* y) {
  const int m = M > 0 ? M : m_;
  const double* x = w.x_.data();
  double numerosity_sum = 0.0;
  for (const int i : w.match_) numerosity_sum += static_cast<double>(stats_[i].numerosity);
  w.scratch_.resize(w.match_.size());
  double accuracy_sum = 0.0;
  for (std::size_t a = 0; a < w.match_.size(); ++a) {
    const int i = w.match_[a];
    FieldStats& s = stats_[i];
    const double* p = w.match_predictions_.data() + a * m;
    double abs_error = 0.0;
    for (int o = 0; o < m; ++o) {
      w.errors_[o] = y[o] - p[o];
      abs_error += std::abs(w.errors_[o]);
    }
    ++s.experience;
    field_input(i, x, phi, w.input_.data());
    if constexpr (Q == 7 && M == 3) {
      rls_update_7x3(w.input_.data(), w.errors_.data(), options_.rls_lambda, weights(i), gain(i),
                     w.v_phi_.data());
    } else {
      rls_update<Q, M>(q_, m_, w.input_.data(), w.errors_.data(), options_.rls_lambda, weights(i),
                       gain(i), w.v_phi_.data());
    }
    if (!options_.a_priori_error) {
      // The a-posteriori error: with the prediction after the update (see XcsfOptions).
      linear_predict<Q, M>(q_, m_, weights(i), w.input_.data(), w.errors_.data());
      abs_error = 0.0;
      for (int o = 0; o < m; ++o) abs_error += std::abs(y[o] - w.errors_[o]);
    }
    if (options_.error_over_outputs == OutputError::kMean) abs_error /= m;
    // Moyenne adaptive modifiee: plain averages for the first 1/beta samples.
    const double rate = std::max(1.0 / static_cast<double>(s.experience), options_.beta);
    s.error += rate * (abs_error - s.error);
    s.set_size += rate * (numerosity_sum - s.set_size);
    const double kappa = accuracy(s.error);
    // A young field (with the young-field gate) keeps its fitness: marked by a negative share.
    if (options_.young_field_gate && young(s, options_.beta)) {
      w.scratch_[a] = -1.0;
      continue;
    }
    w.scratch_[a] = kappa * static_cast<double>(s.numerosity);
    accuracy_sum += w.scratch_[a];
  }
  if (accuracy_sum <= 0.0) return;
  for (std::size_t a = 0; a < w.match_.size(); ++a) {
    if (w.scratch_[a] < 0.0) continue;
    FieldStats& s = stats_[w.match_[a]];
    s.fitness += options_.beta * (w.scratch_[a] / accuracy_sum - s.fitness);
  }
}

void Xcsf::start_condensation() {
  if (condensing_) return;
  condensing_ = true;
  if (!options_.condensation_gain_boost) return;
  for (int i = 0; i < macro_size(); ++i) {
    double* v = gain(i);
    for (int k = 0; k < q_; ++k) v[k * q_ + k] += options_.rls_init;
  }
}

}  // namespace xcsfarm::learners
