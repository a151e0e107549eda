#include "learners/xcsf.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/check.hpp"
#include "core/target_clones.hpp"
#include "learners/ellipsoid.hpp"
#include "learners/rls.hpp"

namespace xcsfarm::learners {
namespace {

// Uniform in [0, 1) from the top 53 bits of one draw: fixed by the engine alone, independent of
// the standard library's distributions.
double uniform(Rng& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
double uniform(Rng& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform(rng);
}

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kCoverFitness = 0.01;     // DESIGN.md section 4
constexpr double kOffspringFitness = 0.1;  // offspring fitness = 0.1 * parent fitness per micro
constexpr double kMaxAngleStep = std::numbers::pi / 4.0;

// A geometry version no learner has used before (MatchTracker's staleness check).
std::uint64_t next_geometry_version() {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

double wrap_angle(double a) {
  a = std::fmod(a, kTwoPi);
  return a < 0.0 ? a + kTwoPi : a;
}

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
  geometry_version_ = next_geometry_version();
  window_error_.assign(static_cast<std::size_t>(options_.stats_window), 0.0);
  window_learned_.assign(static_cast<std::size_t>(options_.stats_window), 0);
  system_.assign(m_, 0.0);
  error_.assign(m_, 0.0);
  input_.assign(q_, 0.0);
  v_phi_.assign(q_, 0.0);
  point_.assign(n_, 0.0);
  // (1 - tau)^k for every possible numerosity k (at most N): the chance that none of a field's k
  // micro-classifiers enters a tournament.
  stay_out_.resize(static_cast<std::size_t>(options.max_population) + 1);
  for (std::size_t k = 0; k < stay_out_.size(); ++k) {
    stay_out_[k] = std::pow(1.0 - options.tau, static_cast<double>(k));
  }
  for (Child& c : children_) {
    c.geometry.assign(geo_stride_, 0.0);
    c.genome.assign(gen_stride_, 0.0);
    c.weights.assign(w_stride_, 0.0);
    c.gain.assign(v_stride_, 0.0);
    c.rotation.assign(n_ * n_, 0.0);
  }
}

void Xcsf::reserve_storage() {
  const auto cap = static_cast<std::size_t>(capacity_);
  geometry_.reserve(cap * geo_stride_);
  genome_.reserve(cap * gen_stride_);
  weights_.reserve(cap * w_stride_);
  gains_.reserve(cap * v_stride_);
  stats_.reserve(cap);
  match_.reserve(cap);
  step_d2_.reserve(cap);
  step_x_.setZero(n_);
  match_predictions_.reserve(cap * m_);
  scratch_.reserve(cap);
  block_sums_.reserve(cap / 64 + 1);
  // Padded by one register of eight lanes: the dense kernel reads whole registers.
  box_centre_.assign(cap * n_ + 8, 0.0);
  box_half_.assign(cap * n_, 0.0);
  box_radius2_.assign(cap, 0.0);
  box_lipschitz_.assign(cap, 0.0);
  box_shape_.assign(cap * n_ * n_ + 8, 0.0);
}

// ---- matching and prediction -------------------------------------------------------------------

double Xcsf::match_distance_of(int i, const double* x) const {
  return match_distance(n_, centre(i), half_widths(i), shape(i), x);
}

namespace {

// |A (x - c)|^2 for N = n (N > 0: unrolled fixed size; 0: any n), stopping as soon as the partial
// sum reaches 1 (then any value >= 1 is returned).
template <int N>
double partial_distance(int n_dynamic, const double* centre, const double* shape, const double* x) {
  if constexpr (N == 0) {
    return bounded_distance(n_dynamic, centre, shape, x, 1.0);
  } else {
    double diff[N];
    for (int j = 0; j < N; ++j) diff[j] = x[j] - centre[j];
    double sum = 0.0;
    for (int k = 0; k < N; ++k) {
      const double* row = shape + k * N;
      double dot = 0.0;
      for (int j = 0; j < N; ++j) dot += row[j] * diff[j];
      sum += dot * dot;
      if (sum >= 1.0) return sum;
    }
    return sum;
  }
}

}  // namespace

namespace {

// The matching kernels on the structure-of-arrays copies of a block of `len` fields (coordinate j
// of field t's centre at centre[j * stride + t], likewise its half-widths; entry e of its A,
// row-major, at shape[e * stride + t]). Vectorised across fields, they are built for AVX-512, AVX2
// and the x86-64 baseline and chosen at load time by the CPU (target_clones). None may contract
// a * b + c into a fused multiply-add (the build passes -ffp-contract=off), so every variant
// computes the same bits (core/target_clones.hpp).

// Bounding box: worst[t] = max_j |x_j - c_tj| - h_tj; with kSphere also radial[t] = |x - c_t|^2.
// N = 0: any number of dimensions, n_dynamic.
template <int N, bool kSphere>
[[gnu::always_inline]] inline void box_test_impl(const double* x, const double* centre,
                                                 const double* half, std::size_t stride, int len,
                                                 double* worst, double* radial, int n_dynamic = N) {
  const int n = N > 0 ? N : n_dynamic;
  {
    const double xj = x[0];
    for (int t = 0; t < len; ++t) {
      const double d = xj - centre[t];
      worst[t] = std::abs(d) - half[t];
      if constexpr (kSphere) radial[t] = d * d;
    }
  }
  for (int j = 1; j < n; ++j) {
    const double* c = centre + j * stride;
    const double* h = half + j * stride;
    const double xj = x[j];
    for (int t = 0; t < len; ++t) {
      const double d = xj - c[t];
      worst[t] = std::max(worst[t], std::abs(d) - h[t]);
      if constexpr (kSphere) radial[t] += d * d;
    }
  }
}

// sum[t] = |A_t (x - c_t)|^2 in partial_distance()'s order of operations for each field, eight
// fields at a time held in registers. Reads up to len rounded up to 8 (the arrays are padded).
template <int N>
[[gnu::always_inline]] inline void dense_distances_impl(const double* x, const double* centre,
                                                        const double* shape, std::size_t stride,
                                                        int len, double* sum) {
  constexpr int kLanes = 8;
  for (int t0 = 0; t0 < len; t0 += kLanes) {
    double diff[N][kLanes];
    for (int j = 0; j < N; ++j) {
      const double* c = centre + j * stride + t0;
      for (int u = 0; u < kLanes; ++u) diff[j][u] = x[j] - c[u];
    }
    double acc[kLanes] = {};
    for (int k = 0; k < N; ++k) {
      double dot[kLanes] = {};
      for (int j = 0; j < N; ++j) {
        const double* a = shape + (k * N + j) * stride + t0;
        for (int u = 0; u < kLanes; ++u) dot[u] += a[u] * diff[j][u];
      }
      for (int u = 0; u < kLanes; ++u) acc[u] += dot[u] * dot[u];
    }
    for (int u = 0; u < kLanes; ++u) sum[t0 + u] = acc[u];
  }
}

#define XCSFARM_KERNELS(N)                                                                       \
  XCSFARM_CLONES void box_test_##N(const double* x, const double* centre, const double* half,    \
                                   std::size_t stride, int len, double* worst, double* radial) { \
    box_test_impl<N, (N >= 4)>(x, centre, half, stride, len, worst, radial);                     \
  }                                                                                              \
  XCSFARM_CLONES void dense_distances_##N(const double* x, const double* centre,                 \
                                          const double* shape, std::size_t stride, int len,      \
                                          double* sum) {                                         \
    dense_distances_impl<N>(x, centre, shape, stride, len, sum);                                 \
  }
XCSFARM_KERNELS(1)
XCSFARM_KERNELS(2)
XCSFARM_KERNELS(3)
XCSFARM_KERNELS(4)
XCSFARM_KERNELS(5)
XCSFARM_KERNELS(6)
XCSFARM_KERNELS(7)
#undef XCSFARM_KERNELS

// The fixed-size kernels by N (1..7).
template <int N>
void box_test(const double* x, const double* centre, const double* half, std::size_t stride,
              int len, double* worst, double* radial) {
  static_assert(N >= 1 && N <= 7);
  constexpr void (*kernels[])(const double*, const double*, const double*, std::size_t, int,
                              double*, double*) = {box_test_1, box_test_2, box_test_3, box_test_4,
                                                   box_test_5, box_test_6, box_test_7};
  kernels[N - 1](x, centre, half, stride, len, worst, radial);
}

template <int N>
void dense_distances(const double* x, const double* centre, const double* shape, std::size_t stride,
                     int len, double* sum) {
  static_assert(N >= 1 && N <= 7);
  constexpr void (*kernels[])(const double*, const double*, const double*, std::size_t, int,
                              double*) = {dense_distances_1, dense_distances_2, dense_distances_3,
                                          dense_distances_4, dense_distances_5, dense_distances_6,
                                          dense_distances_7};
  kernels[N - 1](x, centre, shape, stride, len, sum);
}

}  // namespace

// Calls f(i, d2) for every field i whose ellipsoid contains x (d2 = d^2 < 1), in index order.
// Blocks of fields first pass the bounding-box (and, from 4-D on, bounding-sphere) test on the
// structure-of-arrays copies of centre and half-widths (branch-free, vectorised: the largest |x_j -
// c_j| - h_j over j must be <= 0, exactly the per-coordinate test of match_distance()), then the
// exact distance with early exit.
template <int N, typename F>
void Xcsf::match_fixed(const double* x, F&& f) const {
  constexpr int kBlock = 256;
  // From 4-D on, the bounding sphere (radius = the longest semi-axis) cuts most of the box's
  // corners; in 2-D it would cost more than it saves.
  constexpr bool kSphere = N == 0 || N >= 4;
  alignas(64) double worst[kBlock];
  alignas(64) double radial[kSphere ? kBlock : 1];
  const int n = N > 0 ? N : n_;
  const int fields = macro_size();
  const auto cap = static_cast<std::size_t>(capacity_);
  for (int b = 0; b < fields; b += kBlock) {
    const int len = std::min(kBlock, fields - b);
    if constexpr (N > 0) {
      box_test<N>(x, box_centre_.data() + b, box_half_.data() + b, cap, len, worst, radial);
    } else {
      box_test_impl<0, true>(x, box_centre_.data() + b, box_half_.data() + b, cap, len, worst,
                             radial, n);
    }
    // Branch-free compaction of the candidates, then the exact test.
    int candidates[kBlock];
    int count = 0;
    if constexpr (kSphere) {
      const double* r2 = box_radius2_.data() + b;
      for (int t = 0; t < len; ++t) {
        candidates[count] = t;
        count += ((worst[t] <= 0.0) & (radial[t] <= r2[t])) ? 1 : 0;
      }
    } else {
      for (int t = 0; t < len; ++t) {
        candidates[count] = t;
        count += worst[t] <= 0.0 ? 1 : 0;
      }
    }
    if constexpr (N > 0) {
      if (4 * count > len) {
        // Many candidates (large fields, as early in learning and with overgeneral populations):
        // the exact distance of every field of the block, vectorised across fields on the
        // structure-of-arrays copy of the shapes. Each field's sum is formed in the same order as
        // partial_distance()'s (which stops early only once it is >= 1, and the sum only grows),
        // and the predicate is the same, so the fields and distances are identical.
        alignas(64) double sum[kBlock];
        dense_distances<N>(x, box_centre_.data() + b, box_shape_.data() + b, cap, len, sum);
        for (int c = 0; c < count; ++c) {
          const int t = candidates[c];
          if (sum[t] < 1.0) f(b + t, sum[t]);
        }
        continue;
      }
    }
    if constexpr (kSphere) {
      // Branch-free again on the first row of A (the shortest axis), which rules out most of the
      // remaining candidates in high dimensions.
      int kept = 0;
      for (int c = 0; c < count; ++c) {
        const int i = b + candidates[c];
        const double* ce = centre(i);
        const double* row = shape(i);
        double dot = 0.0;
        for (int j = 0; j < n; ++j) dot += row[j] * (x[j] - ce[j]);
        candidates[kept] = candidates[c];
        kept += dot * dot < 1.0 ? 1 : 0;
      }
      count = kept;
    }
    for (int c = 0; c < count; ++c) {
      const int i = b + candidates[c];
      const double d = partial_distance<N>(n, centre(i), shape(i), x);
      if (d < 1.0) f(i, d);
    }
  }
}

template <typename F>
void Xcsf::for_each_match(const double* x, F&& f) const {
  switch (n_) {
    case 1:
      return match_fixed<1>(x, f);
    case 2:
      return match_fixed<2>(x, f);
    case 3:
      return match_fixed<3>(x, f);
    case 4:
      return match_fixed<4>(x, f);
    case 5:
      return match_fixed<5>(x, f);
    case 6:
      return match_fixed<6>(x, f);
    case 7:
      return match_fixed<7>(x, f);
    default:
      return match_fixed<0>(x, f);
  }
}

// Binds `t` to this learner's current fields (every field to be examined) unless it is bound
// already, and advances its path to x.
void Xcsf::bind_tracker(const double* x, MatchTracker& t) const {
  const auto cap = static_cast<std::size_t>(capacity_);
  if (t.owner_ == this && t.version_ == geometry_version_ && t.clear_.size() == cap) {
    double step2 = 0.0;
    for (int j = 0; j < n_; ++j) {
      const double d = x[j] - t.x_[static_cast<std::size_t>(j)];
      step2 += d * d;
    }
    const double path = t.path_ + std::sqrt(step2);
    if (std::isfinite(path)) {
      t.path_ = path;
      std::copy(x, x + n_, t.x_.begin());
      return;
    }
  }
  // Unbound, stale, or a non-finite input or path: start afresh.
  t.owner_ = this;
  t.version_ = geometry_version_;
  t.path_ = 0.0;
  t.x_.assign(x, x + n_);
  t.clear_.assign(cap, -HUGE_VAL);
}

// for_each_match() through a tracker. The fields whose clearance the path has used up are
// examined in full (box, bounding sphere, d^2 in bounded_distance()'s order) and called with
// match_fixed()'s predicate; each field that does not match gets a new clearance: how far x can
// move before the field could match, the larger of the distance to its bounding box and
// (d - 1) / ||A||_2, shrunk by margins far above rounding. A matching field is examined again at
// the next pass.
template <int N, typename F>
void Xcsf::match_tracked_fixed(const double* x, MatchTracker& t, F&& f) const {
  constexpr bool kSphere = N == 0 || N >= 4;
  const int n = N > 0 ? N : n_;
  bind_tracker(x, t);
  const double path = t.path_;
  const double* clear = t.clear_.data();
  const double slack = 1e-12 * (1.0 + path);
  const int fields = macro_size();
  const auto cap = static_cast<std::size_t>(capacity_);
  // Field i's verdict from its box excess, radial distance and d^2 (as computed by
  // match_fixed()'s kernels or its scalar code, which agree bit for bit).
  const auto settle = [&](int i, double worst, double radial, double d2) {
    const bool inside_sphere = !kSphere || radial <= box_radius2_[static_cast<std::size_t>(i)];
    if (worst <= 0.0 && inside_sphere && d2 < 1.0) {
      t.clear_[static_cast<std::size_t>(i)] = path;
      f(i, d2);
      return;
    }
    double room = std::max(worst, (std::sqrt(d2) - 1.0) / box_lipschitz_[i]);
    room = room * (1.0 - 1e-9) - slack;
    t.clear_[static_cast<std::size_t>(i)] = room > 0.0 ? path + room : path;
  };
  constexpr int kBlock = 256;
  int examined = 0;
  for (int b = 0; b < fields; b += kBlock) {
    const int len = std::min(kBlock, fields - b);
    int candidates[kBlock];
    int count = 0;
    for (int u = 0; u < len; ++u) {
      candidates[count] = u;
      count += clear[b + u] <= path ? 1 : 0;
    }
    examined += count;
    if constexpr (N > 0) {
      if (4 * count > len) {
        // Many fields to examine (overgeneral populations): the block's kernels, vectorised
        // across fields, as in match_fixed().
        alignas(64) double worst[kBlock], radial[kBlock], sum[kBlock];
        box_test<N>(x, box_centre_.data() + b, box_half_.data() + b, cap, len, worst, radial);
        dense_distances<N>(x, box_centre_.data() + b, box_shape_.data() + b, cap, len, sum);
        for (int c = 0; c < count; ++c) {
          const int u = candidates[c];
          settle(b + u, worst[u], kSphere ? radial[u] : 0.0, sum[u]);
        }
        continue;
      }
    }
    for (int c = 0; c < count; ++c) {
      const int i = b + candidates[c];
      const double* ce = centre(i);
      const double* h = half_widths(i);
      double worst = -HUGE_VAL, radial = 0.0;
      for (int j = 0; j < n; ++j) {
        const double d = x[j] - ce[j];
        worst = std::max(worst, std::abs(d) - h[j]);
        radial += d * d;
      }
      settle(i, worst, radial, squared_distance(n, ce, shape(i), x));
    }
  }
  t.examined_ = examined;
}

template <typename F>
void Xcsf::for_each_match_tracked(const double* x, MatchTracker& t, F&& f) const {
  switch (n_) {
    case 1:
      return match_tracked_fixed<1>(x, t, f);
    case 2:
      return match_tracked_fixed<2>(x, t, f);
    case 3:
      return match_tracked_fixed<3>(x, t, f);
    case 4:
      return match_tracked_fixed<4>(x, t, f);
    case 5:
      return match_tracked_fixed<5>(x, t, f);
    case 6:
      return match_tracked_fixed<6>(x, t, f);
    case 7:
      return match_tracked_fixed<7>(x, t, f);
    default:
      return match_tracked_fixed<0>(x, t, f);
  }
}

// Keeps the structure-of-arrays bounding-box copies of field i in step with its geometry.
void Xcsf::sync_box(int i) {
  const auto cap = static_cast<std::size_t>(capacity_);
  for (int j = 0; j < n_; ++j) {
    box_centre_[j * cap + i] = centre(i)[j];
    box_half_[j * cap + i] = half_widths(i)[j];
  }
  for (int e = 0; e < n_ * n_; ++e) box_shape_[e * cap + i] = shape(i)[e];
  // The ellipsoid lies in the ball of its longest semi-axis; the margin keeps rounding from
  // rejecting a point the exact test accepts.
  const double longest = *std::max_element(stretches(i), stretches(i) + n_);
  box_radius2_[i] = longest * longest * (1.0 + 1e-9);
  const double shortest = *std::min_element(stretches(i), stretches(i) + n_);
  box_lipschitz_[i] = (1.0 + 1e-9) / shortest;
  geometry_version_ = next_geometry_version();
  // begin_step()'s tracker follows every change: field i is examined afresh at the next step.
  if (step_tracker_.owner_ == this) {
    step_tracker_.version_ = geometry_version_;
    step_tracker_.clear_[static_cast<std::size_t>(i)] = -HUGE_VAL;
  }
}

void Xcsf::rebuild_boxes() {
  for (int i = 0; i < macro_size(); ++i) sync_box(i);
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

int Xcsf::accumulate_matching(const double* x, const double* phi, bool weighted, double* out,
                              double& weight_sum) const {
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  weight_sum = 0.0;
  int matched = 0;
  for_each_match(x, [&](int i, double) {
    const double weight = weighted ? stats_[i].fitness : 1.0;
    field_accumulate(i, x, phi, weight, out);
    weight_sum += weight;
    ++matched;
  });
  return matched;
}

void Xcsf::predict(const Eigen::Ref<const Eigen::VectorXd>& x,
                   const Eigen::Ref<const Eigen::VectorXd>& phi,
                   Eigen::Ref<Eigen::VectorXd> out) const {
  XCSFARM_CHECK(x.size() == n_ && out.size() == m_, "predict: wrong input or output size");
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(!separate || phi.size() == p_, "predict: phi has the wrong size");
  const double* px = x.data();
  const double* pphi = separate ? phi.data() : nullptr;
  if (condensing_ && options_.condensation_closest > 0 && macro_size() > 0) {
    // During condensation the learner matches by closest classifiers; predict as it learns.
    std::array<int, kMaxCondensationClosest> set;
    const int count = closest_set(px, set.data());
    out.setZero();
    double fitness_sum = 0.0;
    for (int a = 0; a < count; ++a) {
      field_accumulate(set[a], px, pphi, stats_[set[a]].fitness, out.data());
      fitness_sum += stats_[set[a]].fitness;
    }
    if (fitness_sum > 0.0) {
      out /= fitness_sum;
    } else {
      out.setZero();
      for (int a = 0; a < count; ++a) field_accumulate(set[a], px, pphi, 1.0, out.data());
      out /= static_cast<double>(count);
    }
    return;
  }
  predict_threshold(px, pphi, out.data(), [&](bool weighted, double* sum, double& weight_sum) {
    return accumulate_matching(px, pphi, weighted, sum, weight_sum);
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

void Xcsf::local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out) const {
  local_models(x, out, nullptr, nullptr);
}

void Xcsf::local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out,
                        const double* row_scale, const double* column_scale) const {
  XCSFARM_CHECK(x.size() == n_, "local_models: x has the wrong size");
  local_models_with(x.data(), out, row_scale, column_scale,
                    [&](auto&& f) { for_each_match(x.data(), f); });
}

void Xcsf::local_models(const Eigen::Ref<const Eigen::VectorXd>& x, LocalModelSet& out,
                        const double* row_scale, const double* column_scale,
                        MatchTracker& tracker) const {
  XCSFARM_CHECK(x.size() == n_, "local_models: x has the wrong size");
  local_models_with(x.data(), out, row_scale, column_scale,
                    [&](auto&& f) { for_each_match_tracked(x.data(), tracker, f); });
}

// local_models() with `match(f)` calling f(i, d2) for every matching field in index order.
template <typename Match>
void Xcsf::local_models_with(const double* x, LocalModelSet& out, const double* row_scale,
                             const double* column_scale, Match&& match) const {
  XCSFARM_CHECK(out.task_dim() == m_ && out.dof() == p_, "local_models: set has the wrong shape");
  const std::int64_t experienced = control_experience();
  const auto before = out.size();
  match([&](int i, double d) {
    if (stats_[i].experience >= experienced) copy_model(i, d, out, row_scale, column_scale);
  });
  if (out.size() == before) append_closest_fallback(x, out, row_scale, column_scale);
}

bool Xcsf::control_falls_back() const {
  return (condensing_ || options_.control_fallback_always) && options_.condensation_closest > 0 &&
         macro_size() > 0;
}

void Xcsf::append_closest_fallback(const double* x, LocalModelSet& out, const double* row_scale,
                                   const double* column_scale) const {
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
    copy_model(i, squared_distance(n_, centre(i), shape(i), x), out, row_scale, column_scale);
  }
}

void Xcsf::copy_model(int i, double d2, LocalModelSet& out, const double* row_scale,
                      const double* column_scale) const {
  // J (m x p, column-major: the first m * p weights), each entry (row_scale[o] * J_ok) *
  // column_scale[k] when scaled.
  const double* w = weights(i);
  double* j = out.append_uninitialised(std::exp(-d2));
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

// ---- one goal-babbling iteration, matched once ------------------------------------------------

bool Xcsf::step_shares_matching() const {
  // During condensation with closest-classifier matching, learn() and predict() use the closest
  // set and the controller's view may fall back to it: those calls go their own way.
  return !(condensing_ && options_.condensation_closest > 0 && macro_size() > 0);
}

void Xcsf::begin_step(const Eigen::Ref<const Eigen::VectorXd>& x) {
  XCSFARM_CHECK(x.size() == n_, "begin_step: x has the wrong size");
  step_x_ = x;
  step_open_ = true;
  match_.clear();
  step_d2_.clear();
  if (!step_shares_matching()) return;
  for_each_match_tracked(step_x_.data(), step_tracker_, [&](int i, double d) {
    match_.push_back(i);
    step_d2_.push_back(d);
  });
}

void Xcsf::step_local_models(LocalModelSet& out, const double* row_scale,
                             const double* column_scale) const {
  XCSFARM_CHECK(step_open_, "step_local_models: no begin_step()");
  if (!step_shares_matching()) return local_models(step_x_, out, row_scale, column_scale);
  XCSFARM_CHECK(out.task_dim() == m_ && out.dof() == p_, "local_models: set has the wrong shape");
  // As local_models(): outside condensation the fallback to the closest set only with
  // control_fallback_always.
  const std::int64_t experienced = control_experience();
  const auto before = out.size();
  for (std::size_t a = 0; a < match_.size(); ++a) {
    if (stats_[match_[a]].experience >= experienced) {
      copy_model(match_[a], step_d2_[a], out, row_scale, column_scale);
    }
  }
  if (out.size() == before) append_closest_fallback(step_x_.data(), out, row_scale, column_scale);
}

void Xcsf::step_predict(const Eigen::Ref<const Eigen::VectorXd>& phi,
                        Eigen::Ref<Eigen::VectorXd> out) const {
  XCSFARM_CHECK(step_open_, "step_predict: no begin_step()");
  if (!step_shares_matching()) return predict(step_x_, phi, out);
  XCSFARM_CHECK(out.size() == m_, "predict: wrong output size");
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(!separate || phi.size() == p_, "predict: phi has the wrong size");
  const double* px = step_x_.data();
  const double* pphi = separate ? phi.data() : nullptr;
  // accumulate_matching() over the remembered match set (the same fields in the same order).
  predict_threshold(px, pphi, out.data(), [&](bool weighted, double* sum, double& weight_sum) {
    for (int o = 0; o < m_; ++o) sum[o] = 0.0;
    weight_sum = 0.0;
    for (const int i : match_) {
      const double weight = weighted ? stats_[i].fitness : 1.0;
      field_accumulate(i, px, pphi, weight, sum);
      weight_sum += weight;
    }
    return static_cast<int>(match_.size());
  });
}

bool Xcsf::learn_step(const Eigen::Ref<const Eigen::VectorXd>& phi,
                      const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng) {
  XCSFARM_CHECK(step_open_, "learn_step: no begin_step()");
  step_open_ = false;
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(y.size() == m_, "learn: wrong output size");
  XCSFARM_CHECK(!separate || phi.size() == p_, "learn: phi has the wrong size");
  return learn_at(step_x_.data(), separate ? phi.data() : nullptr, y.data(), rng,
                  step_shares_matching());
}

// ---- learning ----------------------------------------------------------------------------------

bool Xcsf::learn(const Eigen::Ref<const Eigen::VectorXd>& x,
                 const Eigen::Ref<const Eigen::VectorXd>& phi,
                 const Eigen::Ref<const Eigen::VectorXd>& y, Rng& rng) {
  const bool separate = dims_.prediction_input == PredictionInput::kSeparate;
  XCSFARM_CHECK(x.size() == n_ && y.size() == m_, "learn: wrong input or output size");
  XCSFARM_CHECK(!separate || phi.size() == p_, "learn: phi has the wrong size");
  step_open_ = false;
  return learn_at(x.data(), separate ? phi.data() : nullptr, y.data(), rng, false);
}

// `matched`: match_ already holds the threshold match set at x (begin_step()), unchanged since.
bool Xcsf::learn_at(const double* px, const double* pphi, const double* y, Rng& rng, bool matched) {
  ++iteration_;
  if (!condensing_ && condensation_iteration_ >= 0 && iteration_ > condensation_iteration_) {
    start_condensation();  // changes gains only: a remembered match set stays valid
  }
  if (condensing_ && options_.condensation_closest > 0 && macro_size() > 0) {
    form_closest_set(px);
  } else {
    if (!matched) form_match_set(px);
    if (match_.empty() && condensing_ && macro_size() > 0) match_.push_back(closest(px));
  }
  if (match_.empty()) cover(px, y, rng);
  events_.match_set_sum += static_cast<std::int64_t>(match_.size());

  system_prediction(px, pphi, system_.data());
  double error = 0.0;
  for (int o = 0; o < m_; ++o) error += std::abs(system_[o] - y[o]);
  error /= m_;
  const bool learned = !options_.learn_only_from_failures || error >= options_.eps0;
  record(error, learned);
  if (!learned) return false;
  ++learning_iterations_;
  update_match_set(px, pphi, y);
  run_ga(px, rng);
  return true;
}

void Xcsf::form_match_set(const double* x) {
  match_.clear();
  for_each_match(x, [&](int i, double) { match_.push_back(i); });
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

void Xcsf::form_closest_set(const double* x) {
  match_.resize(static_cast<std::size_t>(std::min(options_.condensation_closest, macro_size())));
  match_.resize(static_cast<std::size_t>(closest_set(x, match_.data())));
}

// Covering (DESIGN.md section 4): centre x, random stretches and angles, zero slopes and, with the
// offset term, the offset set to the observed y (as the authors' Java XCSF initialises its RLS
// prediction), so that a new field starts by predicting the sample it was made for.
void Xcsf::cover(const double* x, const double* y, Rng& rng) {
  ++events_.covering_events;
  Child& c = children_[0];
  double* stretch = c.genome.data();
  double* angle = stretch + n_;
  for (int j = 0; j < n_; ++j) {
    stretch[j] = uniform(rng, options_.cover_stretch_min, options_.cover_stretch_max);
  }
  for (int a = 0; a < angle_count(n_); ++a) angle[a] = uniform(rng, 0.0, kTwoPi);
  std::copy(x, x + n_, c.geometry.begin());
  shape_from_genome(n_, stretch, angle, c.geometry.data() + 2 * n_, c.geometry.data() + n_,
                    c.rotation.data());
  std::fill(c.weights.begin(), c.weights.end(), 0.0);
  if (options_.offset) std::copy(y, y + m_, c.weights.begin() + p_ * m_);
  reset_gain(c.gain.data());
  FieldStats s;
  s.fitness = kCoverFitness;
  s.time_stamp = iteration_;
  make_room(1, rng);
  append_field(c.geometry.data(), c.genome.data(), c.weights.data(), c.gain.data(), s);
  match_.push_back(macro_size() - 1);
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

void Xcsf::system_prediction(const double* x, const double* phi, double* out) {
  match_predictions_.resize(match_.size() * m_);
  double fitness_sum = 0.0;
  for (int o = 0; o < m_; ++o) out[o] = 0.0;
  for (std::size_t a = 0; a < match_.size(); ++a) {
    const int i = match_[a];
    double* p = match_predictions_.data() + a * m_;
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
  for (std::size_t a = 0; a < match_.size(); ++a) {
    for (int o = 0; o < m_; ++o) out[o] += match_predictions_[a * m_ + o];
  }
  for (int o = 0; o < m_; ++o) out[o] /= static_cast<double>(match_.size());
}

void Xcsf::update_match_set(const double* x, const double* phi, const double* y) {
  // Fixed-size paths for the classic 2-D problems (q = 3 with the offset, m = 1) and the arm's
  // 7-D velocity kinematics (q = 7, m = 3).
  if (q_ == 3 && m_ == 1) return update_fields<3, 1>(x, phi, y);
  if (q_ == 7 && m_ == 3) return update_fields<7, 3>(x, phi, y);
  update_fields<0, 0>(x, phi, y);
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
void Xcsf::update_fields(const double* x, const double* phi, const double* y) {
  const int m = M > 0 ? M : m_;
  double numerosity_sum = 0.0;
  for (const int i : match_) numerosity_sum += static_cast<double>(stats_[i].numerosity);
  scratch_.resize(match_.size());
  double accuracy_sum = 0.0;
  for (std::size_t a = 0; a < match_.size(); ++a) {
    const int i = match_[a];
    FieldStats& s = stats_[i];
    const double* p = match_predictions_.data() + a * m;
    double abs_error = 0.0;
    for (int o = 0; o < m; ++o) {
      error_[o] = y[o] - p[o];
      abs_error += std::abs(error_[o]);
    }
    ++s.experience;
    field_input(i, x, phi, input_.data());
    if constexpr (Q == 7 && M == 3) {
      rls_update_7x3(input_.data(), error_.data(), options_.rls_lambda, weights(i), gain(i),
                     v_phi_.data());
    } else {
      rls_update<Q, M>(q_, m_, input_.data(), error_.data(), options_.rls_lambda, weights(i),
                       gain(i), v_phi_.data());
    }
    if (!options_.a_priori_error) {
      // The a-posteriori error: with the prediction after the update (see XcsfOptions).
      linear_predict<Q, M>(q_, m_, weights(i), input_.data(), error_.data());
      abs_error = 0.0;
      for (int o = 0; o < m; ++o) abs_error += std::abs(y[o] - error_[o]);
    }
    // Moyenne adaptive modifiee: plain averages for the first 1/beta samples.
    abs_error /= m;
    const double rate = std::max(1.0 / static_cast<double>(s.experience), options_.beta);
    s.error += rate * (abs_error - s.error);
    s.set_size += rate * (numerosity_sum - s.set_size);
    const double kappa = accuracy(s.error);
    scratch_[a] = kappa * static_cast<double>(s.numerosity);
    accuracy_sum += scratch_[a];
  }
  if (accuracy_sum <= 0.0) return;
  for (std::size_t a = 0; a < match_.size(); ++a) {
    FieldStats& s = stats_[match_[a]];
    s.fitness += options_.beta * (scratch_[a] / accuracy_sum - s.fitness);
  }
}

// ---- genetic algorithm -------------------------------------------------------------------------

void Xcsf::run_ga(const double* x, Rng& rng) {
  double stamp_sum = 0.0, numerosity_sum = 0.0;
  for (const int i : match_) {
    const auto num = static_cast<double>(stats_[i].numerosity);
    stamp_sum += static_cast<double>(stats_[i].time_stamp) * num;
    numerosity_sum += num;
  }
  if (static_cast<double>(iteration_) - stamp_sum / numerosity_sum <= options_.theta_ga) return;
  for (const int i : match_) stats_[i].time_stamp = iteration_;
  ++events_.ga_events;

  init_child(children_[0], select_parent(rng));
  init_child(children_[1], select_parent(rng));
  if (!condensing_) {
    if (uniform(rng) < options_.chi) crossover(children_[0], children_[1], rng);
    mutate(children_[0], rng);
    mutate(children_[1], rng);
  }
  // As in the authors' implementation, room is made before insertion, so offspring survive it.
  make_room(2, rng);
  for (Child& c : children_) {
    finish_child(c);
    place_child(c, x, rng);
  }
}

// Tournament selection: every micro-classifier enters with probability tau, so a field of
// numerosity k enters with 1 - (1 - tau)^k; the entrant with the highest fitness per
// micro-classifier wins. Repeats when nobody entered.
int Xcsf::select_parent(Rng& rng) const {
  while (true) {
    int best = -1;
    double best_fitness = 0.0;
    for (const int i : match_) {
      const FieldStats& s = stats_[i];
      const double enter = 1.0 - stay_out_[static_cast<std::size_t>(s.numerosity)];
      if (uniform(rng) >= enter) continue;
      const double f = s.fitness / static_cast<double>(s.numerosity);
      if (best < 0 || f > best_fitness) {
        best = i;
        best_fitness = f;
      }
    }
    if (best >= 0) return best;
  }
}

void Xcsf::init_child(Child& child, int parent) {
  child.parent = parent;
  std::copy_n(centre(parent), geo_stride_, child.geometry.begin());
  std::copy_n(stretches(parent), gen_stride_, child.genome.begin());
  std::copy_n(weights(parent), w_stride_, child.weights.begin());
  // A fresh gain matrix V0 (as the authors' Java XCSF reproduces an RLS prediction): the
  // offspring's condition differs from its parent's, so it must be free to re-fit its weights.
  if (options_.offspring_gain_reset) {
    reset_gain(child.gain.data());
  } else {
    std::copy_n(gains_.begin() + static_cast<std::ptrdiff_t>(parent) * v_stride_, v_stride_,
                child.gain.begin());
  }
  shift_offset(child, -1.0);
  const FieldStats& p = stats_[parent];
  child.stats = FieldStats{};
  child.stats.fitness = kOffspringFitness * p.fitness / static_cast<double>(p.numerosity);
  child.stats.error = p.error;
  child.stats.set_size = p.set_size;
  child.stats.time_stamp = iteration_;
}

// Uniform crossover of centre, stretches and angles; both offspring get the parents' mean
// weights, error and fitness.
void Xcsf::crossover(Child& a, Child& b, Rng& rng) {
  for (int j = 0; j < n_; ++j) {
    if (uniform(rng) < 0.5) std::swap(a.geometry[j], b.geometry[j]);
  }
  for (int j = 0; j < gen_stride_; ++j) {
    if (uniform(rng) < 0.5) std::swap(a.genome[j], b.genome[j]);
  }
  for (int j = 0; j < w_stride_; ++j) {
    const double mean = 0.5 * (a.weights[j] + b.weights[j]);
    a.weights[j] = mean;
    b.weights[j] = mean;
  }
  const double error = 0.5 * (a.stats.error + b.stats.error);
  const double fitness = 0.5 * (a.stats.fitness + b.stats.fitness);
  a.stats.error = b.stats.error = error;
  a.stats.fitness = b.stats.fitness = fitness;
}

// Per-allele mutation with probability mu (DESIGN.md section 4): the centre moves by the
// ellipsoid's own transform R S applied to u, u_k ~ U[-1, 1) for each mutated centre allele k
// (else 0), clamped to [0, 1]; a stretch is multiplied by U[1, 2) or U[0.5, 1); an angle moves by
// +-U(0, pi/4), wrapped to [0, 2 pi).
void Xcsf::mutate(Child& child, Rng& rng) {
  double* c = child.geometry.data();
  double* stretch = child.genome.data();
  double* angle = stretch + n_;
  rotation_from_angles(n_, angle, child.rotation.data());
  for (int k = 0; k < n_; ++k) {
    if (uniform(rng) >= options_.mu) continue;
    const double step = uniform(rng, -1.0, 1.0) * stretch[k];
    const double* axis = child.rotation.data() + k * n_;
    for (int j = 0; j < n_; ++j) c[j] += step * axis[j];
  }
  for (int j = 0; j < n_; ++j) c[j] = std::clamp(c[j], 0.0, 1.0);
  for (int k = 0; k < n_; ++k) {
    if (uniform(rng) >= options_.mu) continue;
    stretch[k] *= uniform(rng) < 0.5 ? uniform(rng, 1.0, 2.0) : uniform(rng, 0.5, 1.0);
  }
  for (int a = 0; a < angle_count(n_); ++a) {
    if (uniform(rng) >= options_.mu) continue;
    const double step = uniform(rng, 0.0, kMaxAngleStep);
    angle[a] = wrap_angle(angle[a] + (uniform(rng) < 0.5 ? step : -step));
  }
}

// With centred input and an offset, field i predicts y = W (x - c_i) + b. While the GA moves
// centres, an offspring carries its linear function in absolute form, b - W c, so that crossover
// averages functions and a moved centre keeps its parent's prediction: sign -1 converts to
// absolute form with the current centre, +1 back.
void Xcsf::shift_offset(Child& child, double sign) const {
  if (dims_.prediction_input != PredictionInput::kCentredCondition || !options_.offset) return;
  double* b = child.weights.data() + p_ * m_;
  for (int j = 0; j < p_; ++j) {
    const double* column = child.weights.data() + j * m_;
    for (int o = 0; o < m_; ++o) b[o] += sign * column[o] * child.geometry[j];
  }
}

void Xcsf::finish_child(Child& child) {
  shift_offset(child, 1.0);
  const double* stretch = child.genome.data();
  shape_from_genome(n_, stretch, stretch + n_, child.geometry.data() + 2 * n_,
                    child.geometry.data() + n_, child.rotation.data());
}

bool Xcsf::can_subsume(int i) const {
  const FieldStats& s = stats_[i];
  return static_cast<double>(s.experience) > options_.theta_sub && s.error < options_.eps0;
}

bool Xcsf::subsumes(int i, const Child& child) {
  return can_subsume(i) && contains(n_, centre(i), shape(i), child.geometry.data(),
                                    child.genome.data(), child.rotation.data(), point_.data());
}

int Xcsf::find_identical(const Child& child, bool in_match_set) const {
  const auto identical = [&](int i) {
    return std::equal(child.geometry.begin(), child.geometry.begin() + n_, centre(i)) &&
           std::equal(child.genome.begin(), child.genome.end(), stretches(i));
  };
  if (in_match_set) {
    for (const int i : match_) {
      if (identical(i)) return i;
    }
    return -1;
  }
  // The first centre coordinate from the contiguous structure-of-arrays copy rules most out.
  const double first = child.geometry[0];
  for (int i = 0; i < macro_size(); ++i) {
    if (box_centre_[i] == first && identical(i)) return i;
  }
  return -1;
}

// GA subsumption of an offspring that matches x: by an offspring's parent that can subsume it,
// else by a random match-set field that can. Otherwise insertion: an identical condition (in the
// match set when the offspring matches x, else in the population) gains a micro-classifier, or
// the offspring is added as a new field.
void Xcsf::place_child(const Child& child, const double* x, Rng& rng) {
  const bool matches = match_distance(n_, child.geometry.data(), child.geometry.data() + n_,
                                      child.geometry.data() + 2 * n_, x) < 1.0;
  int host = -1;
  if (matches) {
    for (const Child& c : children_) {
      if (host < 0 && c.parent >= 0 && subsumes(c.parent, child)) host = c.parent;
    }
    if (host < 0) {
      int candidates = 0;
      for (const int i : match_) candidates += subsumes(i, child) ? 1 : 0;
      if (candidates > 0) {
        int pick = static_cast<int>(uniform(rng) * candidates);
        for (const int i : match_) {
          if (subsumes(i, child) && pick-- == 0) {
            host = i;
            break;
          }
        }
      }
    }
  }
  if (host >= 0) {
    ++events_.offspring_subsumed;
  } else {
    host = find_identical(child, matches);
    if (host >= 0) ++events_.offspring_merged;
  }
  if (host >= 0) {
    ++stats_[host].numerosity;
    ++micro_;
    return;
  }
  ++events_.offspring_inserted;
  append_field(child.geometry.data(), child.genome.data(), child.weights.data(), child.gain.data(),
               child.stats);
}

void Xcsf::append_field(const double* geometry, const double* genome, const double* w,
                        const double* v, const FieldStats& stats) {
  XCSFARM_CHECK(macro_size() < capacity_, "population storage overflow");
  geometry_.insert(geometry_.end(), geometry, geometry + geo_stride_);
  genome_.insert(genome_.end(), genome, genome + gen_stride_);
  weights_.insert(weights_.end(), w, w + w_stride_);
  gains_.insert(gains_.end(), v, v + v_stride_);
  stats_.push_back(stats);
  micro_ += stats.numerosity;
  sync_box(macro_size() - 1);
}

// Deletion by vote (roulette over micro-classifiers): vote = set_size * numerosity, times
// mean_fitness / (fitness / numerosity) for experienced fields (experience >= theta_del) whose
// fitness per micro-classifier is below delta * mean_fitness. As in the authors' Java XCSF, one
// roulette wheel serves all the deletions of one call; a field that loses a micro-classifier gets
// its vote recomputed, and fields left empty are removed at the end.
void Xcsf::make_room(int count, Rng& rng) {
  std::int64_t excess = micro_ + count - options_.max_population;
  if (excess <= 0 || micro_ <= 0) return;
  constexpr int kBlock = 64;
  const int fields = macro_size();
  // Four interleaved partial sums (no long dependency chain; fixed order, so deterministic).
  double f0 = 0.0, f1 = 0.0, f2 = 0.0, f3 = 0.0;
  int i = 0;
  for (; i + 4 <= fields; i += 4) {
    f0 += stats_[i].fitness;
    f1 += stats_[i + 1].fitness;
    f2 += stats_[i + 2].fitness;
    f3 += stats_[i + 3].fitness;
  }
  for (; i < fields; ++i) f0 += stats_[i].fitness;
  const double mean_fitness = ((f0 + f1) + (f2 + f3)) / static_cast<double>(micro_);
  const double low_fitness = options_.delta * mean_fitness;
  const auto vote_of = [&](const FieldStats& s) {
    const auto num = static_cast<double>(s.numerosity);
    double vote = s.set_size * num;
    // fitness / num < delta * mean, without a division for the common case.
    if (static_cast<double>(s.experience) >= options_.theta_del && s.fitness < low_fitness * num) {
      vote *= mean_fitness / std::max(s.fitness / num, 1e-300);
    }
    return vote;
  };
  scratch_.resize(stats_.size());
  for (int k = 0; k < fields; ++k) scratch_[k] = vote_of(stats_[k]);
  // The wheel: sums of blocks of kBlock fields.
  const int blocks = (fields + kBlock - 1) / kBlock;
  block_sums_.resize(static_cast<std::size_t>(blocks));
  for (int b = 0; b < blocks; ++b) {
    const int end = std::min(fields, (b + 1) * kBlock);
    const double* v = scratch_.data();
    double q0 = 0.0, q1 = 0.0, q2 = 0.0, q3 = 0.0;
    int k = b * kBlock;
    for (; k + 4 <= end; k += 4) {
      q0 += v[k];
      q1 += v[k + 1];
      q2 += v[k + 2];
      q3 += v[k + 3];
    }
    for (; k < end; ++k) q0 += v[k];
    block_sums_[b] = (q0 + q1) + (q2 + q3);
  }
  bool emptied = false;
  for (; excess > 0 && micro_ > 0; --excess) {
    double vote_sum = 0.0;
    for (int b = 0; b < blocks; ++b) vote_sum += block_sums_[b];
    const double pick = uniform(rng) * vote_sum;
    int block = blocks - 1;
    double running = 0.0;
    for (int b = 0; b < blocks; ++b) {
      if (running + block_sums_[b] > pick) {
        block = b;
        break;
      }
      running += block_sums_[b];
    }
    const int end = std::min(fields, (block + 1) * kBlock);
    int victim = -1;
    for (int k = block * kBlock; k < end; ++k) {
      running += scratch_[k];
      if (running > pick) {
        victim = k;
        break;
      }
    }
    // Rounding may leave the pick just past the block's end: then the last field with a vote.
    for (int k = end - 1; victim < 0 && k >= block * kBlock; --k) {
      if (scratch_[k] > 0.0) victim = k;
    }
    for (int k = fields - 1; victim < 0 && k >= 0; --k) {
      if (stats_[k].numerosity > 0) victim = k;
    }
    --micro_;
    FieldStats& s = stats_[victim];
    const double vote = --s.numerosity > 0 ? vote_of(s) : 0.0;
    emptied = emptied || s.numerosity == 0;
    block_sums_[block] += vote - scratch_[victim];
    scratch_[victim] = vote;
  }
  if (!emptied) return;
  for (int k = fields - 1; k >= 0; --k) {
    if (stats_[k].numerosity == 0) remove_field(k);
  }
}

// Moves the last field into slot i and fixes the match set's indices.
void Xcsf::remove_field(int i) {
  const int last = macro_size() - 1;
  geometry_version_ = next_geometry_version();
  if (step_tracker_.owner_ == this) step_tracker_.version_ = geometry_version_;
  if (i != last) {
    std::copy_n(geometry_.begin() + last * geo_stride_, geo_stride_,
                geometry_.begin() + i * geo_stride_);
    std::copy_n(genome_.begin() + last * gen_stride_, gen_stride_,
                genome_.begin() + i * gen_stride_);
    std::copy_n(weights_.begin() + last * w_stride_, w_stride_, weights_.begin() + i * w_stride_);
    std::copy_n(gains_.begin() + last * v_stride_, v_stride_, gains_.begin() + i * v_stride_);
    stats_[i] = stats_[last];
    sync_box(i);
  }
  geometry_.resize(geometry_.size() - geo_stride_);
  genome_.resize(genome_.size() - gen_stride_);
  weights_.resize(weights_.size() - w_stride_);
  gains_.resize(gains_.size() - v_stride_);
  stats_.pop_back();
  std::erase(match_, i);
  for (int& index : match_) {
    if (index == last) index = i;
  }
  for (Child& c : children_) {
    if (c.parent == i) {
      c.parent = -1;
    } else if (c.parent == last) {
      c.parent = i;
    }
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

// ---- statistics and export ---------------------------------------------------------------------

void Xcsf::record(double error, bool learned) {
  window_error_[window_next_] = error;
  window_learned_[window_next_] = learned ? 1 : 0;
  window_next_ = (window_next_ + 1) % options_.stats_window;
  window_count_ = std::min<std::int64_t>(window_count_ + 1, options_.stats_window);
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
  double error_sum = 0.0, learned_sum = 0.0;
  for (std::int64_t k = 0; k < window_count_; ++k) {
    error_sum += window_error_[k];
    learned_sum += window_learned_[k];
  }
  if (window_count_ > 0) {
    s.recent_mae = error_sum / static_cast<double>(window_count_);
    s.recent_learning_share = learned_sum / static_cast<double>(window_count_);
  }
  s.condensing = condensing_;
  return s;
}

PopulationExport Xcsf::export_population() const {
  PopulationExport e;
  const int k = macro_size();
  e.condition_dim = n_;
  e.prediction_dim = p_;
  e.output_dim = m_;
  e.offset = options_.offset;
  e.centres.resize(k, n_);
  e.stretches.resize(k, n_);
  e.angles.resize(k, angle_count(n_));
  e.shapes.resize(k, n_ * n_);
  e.jacobians.resize(k, m_ * p_);
  e.offsets.resize(k, options_.offset ? m_ : 0);
  for (int i = 0; i < k; ++i) {
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const RowMajor> a(shape(i), n_, n_);
    const Eigen::Map<const Eigen::MatrixXd> w(weights(i), m_, q_);
    e.centres.row(i) = Eigen::Map<const Eigen::RowVectorXd>(centre(i), n_);
    e.stretches.row(i) = Eigen::Map<const Eigen::RowVectorXd>(stretches(i), n_);
    e.angles.row(i) = Eigen::Map<const Eigen::RowVectorXd>(angles(i), angle_count(n_));
    Eigen::Map<RowMajor>(e.shapes.row(i).data(), n_, n_) = a.transpose() * a;
    Eigen::Map<RowMajor>(e.jacobians.row(i).data(), m_, p_) = w.leftCols(p_);
    if (options_.offset) e.offsets.row(i) = w.col(p_).transpose();
    const FieldStats& s = stats_[i];
    e.numerosity.push_back(s.numerosity);
    e.experience.push_back(s.experience);
    e.fitness.push_back(s.fitness);
    e.error.push_back(s.error);
    e.set_size.push_back(s.set_size);
  }
  return e;
}

}  // namespace xcsfarm::learners
