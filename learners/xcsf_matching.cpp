#include "learners/xcsf_matching.hpp"

#include <atomic>

#include "core/check.hpp"
#include "core/target_clones.hpp"

namespace xcsfarm::learners {
namespace {

// A geometry version no index has used before (MatchTracker's staleness check).
std::uint64_t next_version() {
  static std::atomic<std::uint64_t> counter{0};
  return counter.fetch_add(1, std::memory_order_relaxed) + 1;
}

// Vectorised across fields, the kernels are built for AVX-512, AVX2 and the x86-64 baseline and
// chosen at load time by the CPU (target_clones). None may contract a * b + c into a fused
// multiply-add (the build passes -ffp-contract=off), so every variant computes the same bits.

// Bounding box: worst[t] = max_j |x_j - c_tj| - h_tj; with kSphere also radial[t] = |x - c_t|^2.
template <int N, bool kSphere>
[[gnu::always_inline]] inline void box_test_impl(const double* x, const double* centre,
                                                 const double* half, std::size_t stride, int len,
                                                 double* worst, double* radial) {
  {
    const double xj = x[0];
    for (int t = 0; t < len; ++t) {
      const double d = xj - centre[t];
      worst[t] = std::abs(d) - half[t];
      if constexpr (kSphere) radial[t] = d * d;
    }
  }
  for (int j = 1; j < N; ++j) {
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

using BoxTest = void (*)(const double*, const double*, const double*, std::size_t, int, double*,
                         double*);
using DenseDistances = void (*)(const double*, const double*, const double*, std::size_t, int,
                                double*);
constexpr BoxTest kBoxTests[] = {box_test_1, box_test_2, box_test_3, box_test_4,
                                 box_test_5, box_test_6, box_test_7};
constexpr DenseDistances kDenseDistances[] = {
    dense_distances_1, dense_distances_2, dense_distances_3, dense_distances_4,
    dense_distances_5, dense_distances_6, dense_distances_7};

}  // namespace

namespace kernels {

void box_test(int n, const double* x, const double* centre, const double* half, std::size_t stride,
              int len, double* worst, double* radial) {
  kBoxTests[n - 1](x, centre, half, stride, len, worst, radial);
}

void dense_distances(int n, const double* x, const double* centre, const double* shape,
                     std::size_t stride, int len, double* sum) {
  kDenseDistances[n - 1](x, centre, shape, stride, len, sum);
}

}  // namespace kernels

void MatchIndex::reset(int n, std::int64_t capacity) {
  n_ = n;
  capacity_ = capacity;
  const auto cap = static_cast<std::size_t>(capacity);
  const auto dim = static_cast<std::size_t>(n);
  // Padded by one register of eight lanes: the dense kernel reads whole registers.
  box_centre_.assign(cap * dim + 8, 0.0);
  box_half_.assign(cap * dim, 0.0);
  box_radius2_.assign(cap, 0.0);
  box_lipschitz_.assign(cap, 0.0);
  box_shape_.assign(cap * dim * dim + 8, 0.0);
  version_ = next_version();
}

void MatchIndex::update(int i, const double* centre, const double* half_widths, const double* shape,
                        const double* stretches, MatchTracker* keep) {
  XCSFARM_CHECK(i >= 0 && i < capacity_, "match index: field out of range");
  const auto cap = static_cast<std::size_t>(capacity_);
  const auto field = static_cast<std::size_t>(i);
  for (int j = 0; j < n_; ++j) {
    box_centre_[j * cap + field] = centre[j];
    box_half_[j * cap + field] = half_widths[j];
  }
  for (int e = 0; e < n_ * n_; ++e) box_shape_[e * cap + field] = shape[e];
  // The ellipsoid lies in the ball of its longest semi-axis; the margin keeps rounding from
  // rejecting a point the exact test accepts.
  const double longest = *std::max_element(stretches, stretches + n_);
  box_radius2_[field] = longest * longest * (1.0 + 1e-9);
  const double shortest = *std::min_element(stretches, stretches + n_);
  box_lipschitz_[field] = (1.0 + 1e-9) / shortest;
  touch(keep);
  if (keep != nullptr && keep->owner_ == this) {
    keep->clear_[field] = -HUGE_VAL;
    if (keep->slot_[field] >= 0) keep->evict(i, n_);  // its copy is of the old geometry
  }
}

void MatchIndex::touch(MatchTracker* keep) {
  version_ = next_version();
  if (keep != nullptr && keep->owner_ == this) keep->version_ = version_;
}

// Binds `t` to this index's current fields (every field to be examined) unless it is bound
// already, and advances its path to x.
void MatchIndex::bind(const double* x, MatchTracker& t) const {
  const auto cap = static_cast<std::size_t>(capacity_);
  if (t.owner_ == this && t.version_ == version_ && t.clear_.size() == cap) {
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
  t.version_ = version_;
  t.path_ = 0.0;
  t.x_.assign(x, x + n_);
  t.clear_.assign(cap, -HUGE_VAL);
  t.slot_.assign(cap, -1);
  t.cached_ = 0;
  if (n_ <= 7) {
    // The copy holds at most every field; allocated once for the index's capacity.
    const auto rows = static_cast<std::size_t>(2 * n_ + n_ * n_);
    t.stride_ = cap + 8;
    t.copy_.resize(rows * t.stride_ + 8);
    t.field_.resize(cap);
    t.worst_.resize(cap);
    t.radial_.resize(cap);
    t.sum_.resize(cap + 8);
    t.enter_.reserve(cap);
    t.leave_.reserve(cap);
  }
}

void MatchTracker::evict(int i, int n) {
  const int s = slot_[static_cast<std::size_t>(i)];
  const int last = --cached_;
  slot_[static_cast<std::size_t>(i)] = -1;
  if (s == last) return;
  // The last slot moves into the hole.
  const int moved = field_[static_cast<std::size_t>(last)];
  const auto rows = static_cast<std::size_t>(2 * n + n * n);
  for (std::size_t e = 0; e < rows; ++e) copy_[e * stride_ + s] = copy_[e * stride_ + last];
  field_[static_cast<std::size_t>(s)] = moved;
  slot_[static_cast<std::size_t>(moved)] = s;
}

void MatchTracker::drop_leavers(int n) {
  for (const int i : leave_) slot_[static_cast<std::size_t>(i)] = -2;
  const auto rows = static_cast<std::size_t>(2 * n + n * n);
  int kept = 0;
  for (int s = 0; s < cached_; ++s) {
    const int i = field_[static_cast<std::size_t>(s)];
    if (slot_[static_cast<std::size_t>(i)] == -2) {
      slot_[static_cast<std::size_t>(i)] = -1;
      continue;
    }
    if (kept != s) {
      for (std::size_t e = 0; e < rows; ++e) copy_[e * stride_ + kept] = copy_[e * stride_ + s];
    }
    field_[static_cast<std::size_t>(kept)] = i;
    slot_[static_cast<std::size_t>(i)] = kept;
    ++kept;
  }
  cached_ = kept;
}

void MatchTracker::add(int i, int n, const double* geometry) {
  const int s = cached_++;
  const auto rows = static_cast<std::size_t>(2 * n + n * n);
  for (std::size_t e = 0; e < rows; ++e) copy_[e * stride_ + s] = geometry[e];
  field_[static_cast<std::size_t>(s)] = i;
  slot_[static_cast<std::size_t>(i)] = s;
}

}  // namespace xcsfarm::learners
