// XCSF's matching: the vectorised regimes against a field-by-field test, incremental matching
// along a walk against the full pass, and the matched calls against the separate ones.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "learners/xcsf.hpp"
#include "tests/learners/test_problems.hpp"

namespace xcsfarm::learners {
namespace {

using testing::learn;
using testing::population;
using testing::Population;
using testing::random_vector;
using testing::uniform01;

// Matching is vectorised in two regimes per block of fields: sparse (bounding-box candidates, then
// the exact test with early exit) and dense (the exact distance of every field at once, used when
// many fields are candidates). Both must give what a field-by-field test on the exported shapes
// gives: covering with large fields (stretches 1 to 4 in the unit cube) makes most blocks dense,
// small ones (at most 0.05) sparse. A field within 1e-9 of its boundary could go either way in
// rounding and is skipped (its activity is still compared when both sides include it).
TEST(Xcsf, DenseAndSparseMatchingAgreeWithAFieldByFieldTest) {
  for (const int n : {2, 3, 4, 7, 9}) {  // 9: the generic (not fixed-size) path
    for (const double stretch_max : {4.0, 0.05}) {
      XcsfOptions o;
      o.max_population = 1200;
      o.cover_stretch_min = stretch_max / 4;
      o.cover_stretch_max = stretch_max;
      o.eps0 = 1e-6;
      Xcsf learner({n, n, 3}, o);
      Rng rng(static_cast<std::uint64_t>(40 + n));
      for (int t = 0; t < 3000; ++t) {
        const Eigen::VectorXd x = random_vector(n, rng);
        const Eigen::VectorXd phi = random_vector(n, rng, -1.0, 1.0);
        Eigen::Vector3d y(phi.sum(), x[0] * phi[0], std::sin(3 * x[n - 1]) * phi[n - 1]);
        learn(learner, x, phi, y, rng);
      }
      const Population e = population(learner);
      int compared = 0, matched_total = 0;
      for (int probe = 0; probe < 50; ++probe) {
        const Eigen::VectorXd x = random_vector(n, rng);
        LocalModelSet models(3, n);
        learner.local_models(x, models);
        int k = 0;
        bool ambiguous = false;
        for (int i = 0; i < e.centres.rows(); ++i) {
          if (e.experience[i] < 2 * n) continue;
          const Eigen::VectorXd d = x - e.centres.row(i).transpose();
          const Eigen::MatrixXd shape = Eigen::Map<
              const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
              e.shapes.row(i).data(), n, n);
          const double d2 = d.dot(shape * d);
          if (std::abs(d2 - 1.0) < 1e-9) {
            ambiguous = true;
            break;
          }
          if (d2 >= 1.0) continue;
          ASSERT_LT(k, models.size());
          EXPECT_NEAR(models.activity(k), std::exp(-d2), 1e-9);
          ++k;
        }
        if (ambiguous) continue;
        EXPECT_EQ(k, models.size()) << "n " << n << " stretch " << stretch_max;
        ++compared;
        matched_total += k;
      }
      EXPECT_GE(compared, 45);
      // The two regimes really differ: large fields match many at once, small ones few.
      const double mean_matched = static_cast<double>(matched_total) / compared;
      if (stretch_max > 1.0) {
        EXPECT_GT(mean_matched, 0.25 * learner.macro_size()) << "n " << n;
      } else {
        EXPECT_LT(mean_matched, 0.1 * learner.macro_size()) << "n " << n;
      }
    }
  }
}

}  // namespace
}  // namespace xcsfarm::learners

namespace xcsfarm::learners {
namespace {

// The goal-babbling step API (one matching pass) against the separate calls, bit for bit: the
// controller's view, the prediction and the learning outcome of every iteration, and the whole
// learner at the end. 7-D velocity kinematics with N = 400 through covering, the GA, deletion and
// condensation (from 2,700 of 3,000 iterations), once with closest-classifier matching during
// condensation and once with threshold matching.
// Two model sets hold the same models, bit for bit and in the same order.
void expect_same_models(const LocalModelSet& a, const LocalModelSet& b, int step) {
  ASSERT_EQ(a.size(), b.size()) << "step " << step;
  for (int k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.activity(k), b.activity(k)) << "step " << step;
    ASSERT_EQ(a.jacobian(k), b.jacobian(k)) << "step " << step;
  }
}

// A learner of n-D inputs with fields of every size and orientation (random data).
Xcsf varied_population(int n, int samples, std::uint64_t seed, bool fallback_always = false) {
  XcsfOptions o;
  o.max_population = 300;
  o.eps0 = 1e-4;
  o.theta_ga = 20;
  o.control_fallback_always = fallback_always;
  Xcsf learner({n, n, 3}, o);
  Rng rng(seed);
  for (int t = 0; t < samples; ++t) {
    const Eigen::VectorXd x = random_vector(n, rng);
    const Eigen::VectorXd phi = random_vector(n, rng, -1.0, 1.0);
    const Eigen::Vector3d y(phi.sum() * x[0], phi[1] * x[n - 1], std::cos(3 * x[0]) * phi[0]);
    learn(learner, x, phi, y, rng);
  }
  return learner;
}

// The next input of a walk: mostly small steps in a random direction (the test's movements are
// about 0.01 per step), sometimes none, sometimes a jump anywhere, sometimes out of [0, 1]^n.
Eigen::VectorXd walk_step(const Eigen::VectorXd& x, Rng& rng) {
  const double r = uniform01(rng);
  if (r < 0.02) return random_vector(static_cast<int>(x.size()), rng, -0.2, 1.2);
  if (r < 0.05) return x;
  Eigen::VectorXd u = random_vector(static_cast<int>(x.size()), rng, -1.0, 1.0);
  const double length = r < 0.5 ? 0.001 + 0.01 * uniform01(rng) : 0.05 * uniform01(rng);
  return x + length * u.normalized();
}

// Incremental matching along a walk gives the full pass's models bit for bit, in 2-D and 3-D
// (bounding box only), 7-D (box and sphere) and 9-D (the dynamic-size kernel), and skips most
// fields on small steps.
TEST(Xcsf, TrackedLocalModelsEqualTheFullPassAlongAWalk) {
  for (const int n : {2, 3, 7, 9}) {
    const Xcsf learner = varied_population(n, 4000, 40 + n);
    ASSERT_GT(learner.macro_size(), 100) << n;
    const double rows[3] = {0.5, 2.0, 1.0};
    std::vector<double> columns(static_cast<std::size_t>(n), 1.5);
    LocalModelSet full(3, n), tracked(3, n);
    XcsfWorkspace ws(learner);
    Rng rng(5);
    Eigen::VectorXd x = random_vector(n, rng);
    double examined = 0.0;
    int matched = 0;
    const int steps = 4000;
    for (int t = 0; t < steps; ++t) {
      x = walk_step(x, rng);
      full.clear();
      tracked.clear();
      learner.local_models(x, full, rows, columns.data());
      learner.match(x, ws);
      learner.local_models(ws, tracked, rows, columns.data());
      expect_same_models(full, tracked, t);
      if (HasFatalFailure()) return;
      examined += ws.tracker().examined();
      matched += full.size() > 0 ? 1 : 0;
    }
    EXPECT_GT(matched, steps / 4) << "the walk must meet fields, n = " << n;
    EXPECT_LT(examined / steps, 0.5 * learner.macro_size()) << "n = " << n;
  }
}

// The same with control_fallback_always (the offline test's path): where no experienced field
// matches, both passes fall back to the same closest-set fields.
TEST(Xcsf, TrackedLocalModelsWithTheFallbackEqualTheFullPass) {
  const Xcsf learner = varied_population(7, 4000, 47, true);
  LocalModelSet full(3, 7), tracked(3, 7);
  XcsfWorkspace ws(learner);
  Rng rng(6);
  Eigen::VectorXd x = random_vector(7, rng);
  int fallbacks = 0;
  for (int t = 0; t < 3000; ++t) {
    x = walk_step(x, rng);
    full.clear();
    tracked.clear();
    learner.local_models(x, full, nullptr, nullptr);
    learner.match(x, ws);
    learner.local_models(ws, tracked, nullptr, nullptr);
    expect_same_models(full, tracked, t);
    if (HasFatalFailure()) return;
    if (full.size() > 0 && full.activity(0) <= std::exp(-1.0)) ++fallbacks;
  }
  EXPECT_GT(fallbacks, 100);
}

// A tracker stays exact when its learner changes between passes (it rebinds), when it moves to
// another learner or a copy, and through non-finite inputs.
TEST(Xcsf, TrackerFollowsChangesOfItsLearner) {
  Xcsf learner = varied_population(7, 2000, 3);
  XcsfWorkspace ws(learner);
  LocalModelSet full(3, 7), tracked(3, 7);
  Rng rng(8), data(9);
  Eigen::VectorXd x = random_vector(7, rng);
  const auto compare = [&](const Xcsf& l, int t) {
    full.clear();
    tracked.clear();
    l.local_models(x, full, nullptr, nullptr);
    l.match(x, ws);
    l.local_models(ws, tracked, nullptr, nullptr);
    expect_same_models(full, tracked, t);
  };
  for (int t = 0; t < 3000; ++t) {
    x = walk_step(x, rng);
    compare(learner, t);
    if (HasFatalFailure()) return;
    if (t % 7 == 0) {
      // Learning near the walk: covering, offspring and deletions change the fields.
      const Eigen::VectorXd phi = random_vector(7, data, -1.0, 1.0);
      learn(learner, x, phi, Eigen::Vector3d(phi[0], -phi[1], x[2] * phi[3]), data);
    }
  }
  const Xcsf copy = learner;
  compare(copy, -1);
  compare(learner, -2);
  x.setConstant(std::nan(""));
  compare(learner, -3);
  x = random_vector(7, rng);
  compare(learner, -4);
  ws.forget_path();
  compare(learner, -5);
  EXPECT_EQ(ws.tracker().examined(), learner.macro_size());
}

// The tracker keeps a compact copy of the fields that matched (up to 7-D) and takes their d^2
// from it; learning through the tracker's own workspace changes fields under it (updates keep the
// tracker, covering, offspring and deletions move and remove fields), so its copy must follow
// every change: at every pass the full pass's models, bit for bit, and most matches found in the
// copy.
TEST(Xcsf, TheTrackersCopyFollowsItsOwnLearning) {
  for (const int n : {3, 7}) {
    Xcsf learner = varied_population(n, 2000, 11 + n);
    XcsfWorkspace ws(learner);
    LocalModelSet full(3, n), tracked(3, n);
    Rng rng(12), data(13);
    Eigen::VectorXd x = random_vector(n, rng);
    double cached = 0.0;
    const std::int64_t ga_before = learner.statistics().ga_events;
    for (int t = 0; t < 3000; ++t) {
      x = walk_step(x, rng);
      full.clear();
      tracked.clear();
      learner.local_models(x, full, nullptr, nullptr);
      learner.match(x, ws);
      learner.local_models(ws, tracked, nullptr, nullptr);
      expect_same_models(full, tracked, t);
      if (HasFatalFailure()) return;
      // The copy holds every matching field (the models are the experienced ones among them).
      ASSERT_GE(ws.tracker().cached(), full.size()) << "step " << t;
      cached += ws.tracker().cached();
      const Eigen::VectorXd phi = random_vector(n, data, -1.0, 1.0);
      learner.learn(ws, phi, Eigen::Vector3d(phi[0], -phi[1], x[0] * phi[n - 1]), data);
    }
    EXPECT_GT(cached, 3000.0) << "n = " << n;
    // A full population (every insertion deletes) that evolved under the tracker.
    EXPECT_GT(learner.statistics().ga_events, ga_before + 50) << "n = " << n;
    EXPECT_EQ(learner.micro_size(), 300) << "n = " << n;
  }
}

TEST(Xcsf, MatchedCallsEqualLocalModelsPredictAndLearn) {
  // Random inputs, and a walk of small steps (match() matches incrementally).
  // With control_fallback_always the controller's view falls back before condensation too.
  struct Case {
    int closest;
    bool walk;
    bool fallback_always;
  };
  for (const Case c : {Case{20, false, false}, Case{0, false, false}, Case{20, true, false},
                       Case{0, true, false}, Case{20, false, true}, Case{20, true, true}}) {
    const bool walk = c.walk;
    XcsfOptions o;
    o.max_population = 400;
    o.eps0 = 1e-4;
    o.theta_ga = 20;
    o.condensation_closest = c.closest;
    o.control_fallback_always = c.fallback_always;
    // Along the walk, small fields leave postures between experienced ones; random inputs need
    // the usual large fields to give any field enough samples.
    if (c.fallback_always && c.walk) o.cover_stretch_max = 0.3;
    Xcsf separate({7, 7, 3}, o, 3000), stepped({7, 7, 3}, o, 3000);
    XcsfWorkspace ws(stepped);
    int fallbacks_before_condensation = 0;  // views whose models all lie outside their fields
    Rng rng_a(11), rng_b(11), data(12);
    const double rows[3] = {0.5, 2.0, 1.0};
    const double columns[7] = {1.0, 0.5, 2.0, 1.0, 1.5, 1.0, 0.25};
    LocalModelSet a(3, 7), b(3, 7);
    Eigen::Vector3d pa, pb;
    Eigen::VectorXd x = random_vector(7, data);
    for (int t = 0; t < 3000; ++t) {
      x = walk ? walk_step(x, data) : random_vector(7, data);
      const Eigen::VectorXd phi = random_vector(7, data, -1.0, 1.0);
      const Eigen::Vector3d y(phi.sum() * x[0], phi[1] - phi[2] * x[3], std::cos(x[6]) * phi[6]);
      a.clear();
      separate.local_models(x, a, rows, columns);
      if (!separate.condensing() && a.size() > 0 && a.activity(0) <= std::exp(-1.0)) {
        ++fallbacks_before_condensation;
      }
      separate.predict(x, phi, pa);
      const bool la = learn(separate, x, phi, y, rng_a);
      b.clear();
      stepped.match(x, ws);
      stepped.local_models(ws, b, rows, columns);
      stepped.predict(ws, phi, pb);
      const bool lb = stepped.learn(ws, phi, y, rng_b);
      ASSERT_EQ(a.size(), b.size()) << "iteration " << t;
      for (int k = 0; k < a.size(); ++k) {
        ASSERT_EQ(a.activity(k), b.activity(k));
        ASSERT_EQ(a.jacobian(k), b.jacobian(k));
      }
      ASSERT_EQ(pa, pb) << "iteration " << t;
      ASSERT_EQ(la, lb);
    }
    EXPECT_TRUE(stepped.condensing());
    EXPECT_EQ(separate.save_to_string(), stepped.save_to_string());
    EXPECT_GT(stepped.macro_size(), 20);
    if (c.fallback_always) {
      EXPECT_GT(fallbacks_before_condensation, 100) << "walk " << c.walk;
    } else {
      EXPECT_EQ(fallbacks_before_condensation, 0) << c.walk << " " << c.closest;
    }
  }
  // Out of order is a programming error, caught.
  Xcsf learner({2, 2, 1}, XcsfOptions{});
  XcsfWorkspace unmatched(learner);
  Rng rng(1);
  LocalModelSet models(1, 2);
  EXPECT_THROW(learner.local_models(unmatched, models), std::logic_error);
  learner.match(Eigen::Vector2d(0.5, 0.5), unmatched);
  learner.learn(unmatched, Eigen::Vector2d(0.1, 0.2), Eigen::VectorXd::Constant(1, 0.3), rng);
  EXPECT_THROW(
      learner.learn(unmatched, Eigen::Vector2d(0.1, 0.2), Eigen::VectorXd::Constant(1, 0.3), rng),
      std::logic_error);
}

}  // namespace
}  // namespace xcsfarm::learners
