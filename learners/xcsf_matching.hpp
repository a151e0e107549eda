#pragma once
// XCSF's matching engine: which receptive fields contain an input x, and their d^2, in index
// order, fast (docs/DESIGN.md section 4). Used by learners/xcsf.cpp only.
//
// MatchIndex keeps structure-of-arrays copies of every field's centre, bounding-box half-widths
// and shape A, plus each field's bounding-sphere radius and a Lipschitz bound of d; blocks of 256
// fields pass a branch-free box (and, from 4-D on, sphere) test before the exact d^2 with early
// exit, or, where many survive, the exact d^2 of the whole block vectorised across fields. The
// kernels are built for AVX-512, AVX2 and the x86-64 baseline (core/target_clones.hpp) and give
// the same bits as the scalar code of learners/ellipsoid.hpp.
//
// Along a path of nearby inputs a MatchTracker makes matching incremental (see below); the
// matches, their d^2 and their order are exactly those of a full pass.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "learners/ellipsoid.hpp"

namespace xcsfarm::learners {

class MatchIndex;

// Incremental matching along a path of nearby inputs, such as the postures of one movement: for
// each field the tracker remembers how far (Euclidean, in the condition space) x may travel from
// where the field was last examined before it could match. A later pass examines only the fields
// whose distance the path has used up; every other field is proven not to match, by the bounding
// box (the box lies around the ellipsoid) and by |A (x' - c)| >= |A (x - c)| - ||A||_2 |x' - x|
// with ||A||_2 = 1 / (shortest semi-axis), with margins far above rounding. A tracker belongs to
// its caller (one per thread); it rebinds itself to an index whose fields changed since its last
// use, so it is never stale, only slower for the one pass that rebinds. Inputs that jump far on
// every call (a data set in random order) gain nothing.
//
// A field that matches is examined again at the next pass, and along a path most of the fields
// examined are those that matched before. The tracker keeps a compact structure-of-arrays copy of
// their geometry (up to 7-D), so that the next pass finds their d^2 in one vectorised sweep over
// the copy instead of over the blocks of the whole population (the same kernels, the same bits).
class MatchTracker {
 public:
  // Forgets everything: the next pass examines every field.
  void reset() { owner_ = nullptr; }
  // Fields the last pass examined (the others were proven not to match).
  int examined() const { return examined_; }
  // Fields in the compact copy (those that matched at the last pass).
  int cached() const { return cached_; }

 private:
  friend class MatchIndex;
  // Field i's slot in the copy, or -1; entry e (centre: 0..n-1, half-widths: n..2n-1, shape A
  // row-major: 2n..) of slot s at copy_[e * stride_ + s].
  void evict(int i, int n);
  void add(int i, int n, const double* geometry);
  // Removes the fields of leave_ from the copy, the others keeping their order: one sweep, for a
  // pass after which many fields leave (a jump), where evicting them one by one would move a
  // slot's column per field.
  void drop_leavers(int n);

  const MatchIndex* owner_ = nullptr;
  std::uint64_t version_ = 0;  // the owner's geometry version this tracker is valid for
  double path_ = 0.0;          // path length so far (sum of the steps between passes)
  std::vector<double> x_;      // the input of the last pass
  std::vector<double> clear_;  // field i cannot match while path_ < clear_[i]
  int examined_ = 0;
  // The compact copy of the fields that matched at the last pass.
  std::vector<int> slot_;     // per field
  std::vector<int> field_;    // per slot
  std::vector<double> copy_;  // (2n + n^2) rows of stride_ entries, and a register of padding
  std::size_t stride_ = 0;
  int cached_ = 0;  // slots in use
  // The copy's box excess, radial distance and d^2 at this pass, per slot; and the fields to add
  // and to evict after it.
  std::vector<double> worst_, radial_, sum_;  // sum_ padded by a register
  std::vector<int> enter_, leave_;
};

// The matching kernels on the structure-of-arrays copies of a block of `len` fields (coordinate j
// of field t's centre at centre[j * stride + t], likewise its half-widths; entry e of its A,
// row-major, at shape[e * stride + t]), for n = 1..7 (xcsf_matching.cpp).
namespace kernels {
// worst[t] = max_j |x_j - c_tj| - h_tj and, from 4-D on, radial[t] = |x - c_t|^2.
void box_test(int n, const double* x, const double* centre, const double* half, std::size_t stride,
              int len, double* worst, double* radial);
// sum[t] = |A_t (x - c_t)|^2, summed as bounded_distance() does; reads len rounded up to 8.
void dense_distances(int n, const double* x, const double* centre, const double* shape,
                     std::size_t stride, int len, double* sum);

// The box test for any n (not vectorised by variant), with the bounding sphere.
inline void box_test_any(int n, const double* x, const double* centre, const double* half,
                         std::size_t stride, int len, double* worst, double* radial) {
  for (int t = 0; t < len; ++t) {
    const double d = x[0] - centre[t];
    worst[t] = std::abs(d) - half[t];
    radial[t] = d * d;
  }
  for (int j = 1; j < n; ++j) {
    const double* c = centre + j * stride;
    const double* h = half + j * stride;
    for (int t = 0; t < len; ++t) {
      const double d = x[j] - c[t];
      worst[t] = std::max(worst[t], std::abs(d) - h[t]);
      radial[t] += d * d;
    }
  }
}
}  // namespace kernels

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

// Where the fields' own geometry lives: field i's centre (n), half-widths (n) and shape A (n x n,
// row-major) at data + i * stride.
struct FieldGeometry {
  const double* data = nullptr;
  int stride = 0;
  int count = 0;  // fields
  const double* centre(int i) const { return data + static_cast<std::ptrdiff_t>(i) * stride; }
};

class MatchIndex {
 public:
  // Room for `capacity` fields of dimension n; every field must be set with update() again.
  void reset(int n, std::int64_t capacity);

  // Field i's geometry was set (a new or moved field): its copies follow, and so does `keep`, a
  // tracker bound to this index (may be null), which examines field i afresh at its next pass.
  void update(int i, const double* centre, const double* half_widths, const double* shape,
              const double* stretches, MatchTracker* keep);
  // The fields changed in a way that update() did not announce (a field removed): every tracker
  // but `keep` (may be null) rebinds at its next pass.
  void touch(MatchTracker* keep);

  // The first centre coordinate of field i, from the contiguous copy (a quick inequality test).
  double first_centre(int i) const { return box_centre_[static_cast<std::size_t>(i)]; }

  // Calls f(i, d2) for every field i of `g` whose ellipsoid contains x (d2 = d^2 < 1), in index
  // order.
  template <typename F>
  void for_each_match(const double* x, const FieldGeometry& g, F&& f) const;
  // The same fields, d^2 and order, through `tracker`.
  template <typename F>
  void for_each_match_tracked(const double* x, const FieldGeometry& g, MatchTracker& tracker,
                              F&& f) const;

 private:
  template <int N, typename F>
  void match_fixed(const double* x, const FieldGeometry& g, F&& f) const;
  template <int N, typename F>
  void match_tracked_fixed(const double* x, const FieldGeometry& g, MatchTracker& tracker,
                           F&& f) const;
  void bind(const double* x, MatchTracker& tracker) const;

  int n_ = 0;
  std::int64_t capacity_ = 0;
  // Entry j * capacity_ + i is coordinate j of field i's centre and half-width.
  std::vector<double> box_centre_, box_half_;
  // box_radius2_[i]: the squared longest semi-axis of field i (bounding sphere, with a margin).
  std::vector<double> box_radius2_;
  // box_shape_[e * capacity_ + i]: entry e of field i's A (row-major), for the dense exact test.
  std::vector<double> box_shape_;
  // box_lipschitz_[i]: an upper bound of ||A_i||_2 (1 / the shortest semi-axis, with a margin):
  // how fast d grows with the distance x moves (MatchTracker).
  std::vector<double> box_lipschitz_;
  // Changes (to a value never used before, by any index) whenever a field's geometry does.
  std::uint64_t version_ = 0;
};

// ---- the matching passes ------------------------------------------------------------------

// Blocks of fields first pass the bounding-box (and, from 4-D on, bounding-sphere) test on the
// structure-of-arrays copies (branch-free, vectorised: the largest |x_j - c_j| - h_j over j must
// be <= 0, exactly the per-coordinate test of match_distance()), then the exact distance with
// early exit.
template <int N, typename F>
void MatchIndex::match_fixed(const double* x, const FieldGeometry& g, F&& f) const {
  constexpr int kBlock = 256;
  // From 4-D on, the bounding sphere (radius = the longest semi-axis) cuts most of the box's
  // corners; in 2-D it would cost more than it saves.
  constexpr bool kSphere = N == 0 || N >= 4;
  alignas(64) double worst[kBlock];
  alignas(64) double radial[kBlock];
  const int n = N > 0 ? N : n_;
  const auto cap = static_cast<std::size_t>(capacity_);
  for (int b = 0; b < g.count; b += kBlock) {
    const int len = std::min(kBlock, g.count - b);
    if constexpr (N > 0) {
      kernels::box_test(N, x, box_centre_.data() + b, box_half_.data() + b, cap, len, worst,
                        radial);
    } else {
      kernels::box_test_any(n, x, box_centre_.data() + b, box_half_.data() + b, cap, len, worst,
                            radial);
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
        // the exact distance of every field of the block, vectorised across fields. Each sum is
        // formed in partial_distance()'s order (which stops early only once it is >= 1, and the
        // sum only grows), and the predicate is the same, so the fields and distances are too.
        alignas(64) double sum[kBlock];
        kernels::dense_distances(N, x, box_centre_.data() + b, box_shape_.data() + b, cap, len,
                                 sum);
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
        const double* ce = g.centre(i);
        const double* row = ce + 2 * n;
        double dot = 0.0;
        for (int j = 0; j < n; ++j) dot += row[j] * (x[j] - ce[j]);
        candidates[kept] = candidates[c];
        kept += dot * dot < 1.0 ? 1 : 0;
      }
      count = kept;
    }
    for (int c = 0; c < count; ++c) {
      const int i = b + candidates[c];
      const double* ce = g.centre(i);
      const double d = partial_distance<N>(n, ce, ce + 2 * n, x);
      if (d < 1.0) f(i, d);
    }
  }
}

template <typename F>
void MatchIndex::for_each_match(const double* x, const FieldGeometry& g, F&& f) const {
  switch (n_) {
    case 1:
      return match_fixed<1>(x, g, f);
    case 2:
      return match_fixed<2>(x, g, f);
    case 3:
      return match_fixed<3>(x, g, f);
    case 4:
      return match_fixed<4>(x, g, f);
    case 5:
      return match_fixed<5>(x, g, f);
    case 6:
      return match_fixed<6>(x, g, f);
    case 7:
      return match_fixed<7>(x, g, f);
    default:
      return match_fixed<0>(x, g, f);
  }
}

// The fields whose clearance the path has used up are examined in full (box, bounding sphere,
// d^2 in bounded_distance()'s order) and called with match_fixed()'s predicate; each field that
// does not match gets a new clearance: how far x can move before the field could match, the
// larger of the distance to its bounding box and (d - 1) / ||A||_2, shrunk by margins far above
// rounding. A matching field is examined again at the next pass.
template <int N, typename F>
void MatchIndex::match_tracked_fixed(const double* x, const FieldGeometry& g, MatchTracker& t,
                                     F&& f) const {
  constexpr bool kSphere = N == 0 || N >= 4;
  const int n = N > 0 ? N : n_;
  bind(x, t);
  const double path = t.path_;
  const double* clear = t.clear_.data();
  const double slack = 1e-12 * (1.0 + path);
  const auto cap = static_cast<std::size_t>(capacity_);
  const int* slot = t.slot_.data();
  // The copy's fields (those that matched at the last pass and still exist): their verdicts'
  // numbers in one sweep, by the block kernels on the copy.
  for (int s = t.cached_ - 1; s >= 0; --s) {
    if (t.field_[static_cast<std::size_t>(s)] >= g.count) t.evict(t.field_[s], n);
  }
  if constexpr (N > 0) {
    if (t.cached_ > 0) {
      const double* copy = t.copy_.data();
      kernels::box_test(N, x, copy, copy + N * t.stride_, t.stride_, t.cached_, t.worst_.data(),
                        t.radial_.data());
      kernels::dense_distances(N, x, copy, copy + 2 * N * t.stride_, t.stride_, t.cached_,
                               t.sum_.data());
    }
  }
  t.enter_.clear();
  t.leave_.clear();
  // Field i's verdict from its box excess, radial distance and d^2 (as computed by
  // match_fixed()'s kernels or its scalar code, which agree bit for bit).
  const auto settle = [&](int i, double worst, double radial, double d2) {
    const bool inside_sphere = !kSphere || radial <= box_radius2_[static_cast<std::size_t>(i)];
    const bool in_copy = slot[i] >= 0;
    if (worst <= 0.0 && inside_sphere && d2 < 1.0) {
      t.clear_[static_cast<std::size_t>(i)] = path;
      if (N > 0 && !in_copy) t.enter_.push_back(i);
      f(i, d2);
      return;
    }
    if (in_copy) t.leave_.push_back(i);
    double room = std::max(worst, (std::sqrt(d2) - 1.0) / box_lipschitz_[i]);
    room = room * (1.0 - 1e-9) - slack;
    t.clear_[static_cast<std::size_t>(i)] = room > 0.0 ? path + room : path;
  };
  constexpr int kBlock = 256;
  int examined = 0;
  for (int b = 0; b < g.count; b += kBlock) {
    const int len = std::min(kBlock, g.count - b);
    int candidates[kBlock];
    int count = 0;
    for (int u = 0; u < len; ++u) {
      candidates[count] = u;
      count += clear[b + u] <= path ? 1 : 0;
    }
    examined += count;
    int fresh = 0;  // candidates outside the copy
    for (int c = 0; c < count; ++c) fresh += slot[b + candidates[c]] < 0 ? 1 : 0;
    if constexpr (N > 0) {
      if (4 * fresh > len) {
        // Many fields to examine (overgeneral populations, a jump): the block's kernels,
        // vectorised across fields, as in match_fixed().
        alignas(64) double worst[kBlock], radial[kBlock], sum[kBlock];
        kernels::box_test(N, x, box_centre_.data() + b, box_half_.data() + b, cap, len, worst,
                          radial);
        kernels::dense_distances(N, x, box_centre_.data() + b, box_shape_.data() + b, cap, len,
                                 sum);
        for (int c = 0; c < count; ++c) {
          const int u = candidates[c];
          settle(b + u, worst[u], kSphere ? radial[u] : 0.0, sum[u]);
        }
        continue;
      }
    }
    for (int c = 0; c < count; ++c) {
      const int i = b + candidates[c];
      const int s = slot[i];
      if (s >= 0) {
        const auto k = static_cast<std::size_t>(s);
        settle(i, t.worst_[k], kSphere ? t.radial_[k] : 0.0, t.sum_[k]);
        continue;
      }
      const double* ce = g.centre(i);
      const double* h = ce + n;
      double worst = -HUGE_VAL, radial = 0.0;
      for (int j = 0; j < n; ++j) {
        const double d = x[j] - ce[j];
        worst = std::max(worst, std::abs(d) - h[j]);
        radial += d * d;
      }
      settle(i, worst, radial, squared_distance(n, ce, ce + 2 * n, x));
    }
  }
  t.examined_ = examined;
  if (4 * t.leave_.size() > static_cast<std::size_t>(t.cached_)) {
    t.drop_leavers(n);
  } else {
    for (const int i : t.leave_) t.evict(i, n);
  }
  for (const int i : t.enter_) t.add(i, n, g.centre(i));
}

template <typename F>
void MatchIndex::for_each_match_tracked(const double* x, const FieldGeometry& g, MatchTracker& t,
                                        F&& f) const {
  switch (n_) {
    case 1:
      return match_tracked_fixed<1>(x, g, t, f);
    case 2:
      return match_tracked_fixed<2>(x, g, t, f);
    case 3:
      return match_tracked_fixed<3>(x, g, t, f);
    case 4:
      return match_tracked_fixed<4>(x, g, t, f);
    case 5:
      return match_tracked_fixed<5>(x, g, t, f);
    case 6:
      return match_tracked_fixed<6>(x, g, t, f);
    case 7:
      return match_tracked_fixed<7>(x, g, t, f);
    default:
      return match_tracked_fixed<0>(x, g, t, f);
  }
}

}  // namespace xcsfarm::learners
