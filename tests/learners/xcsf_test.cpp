#include "learners/xcsf.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "core/checksum.hpp"
#include "tests/learners/test_problems.hpp"

namespace xcsfarm::learners {
namespace {

using testing::crossed_ridge_dims;
using testing::crossed_ridge_options;
using testing::learn;
using testing::population;
using testing::Population;
using testing::random_vector;
using testing::train_crossed_ridge;
using testing::uniform01;

std::uint64_t population_hash(const Xcsf& x) {
  return fnv1a64(x.save_to_string());
}

// A 7-D velocity-kinematics-like problem whose Jacobian is the same everywhere.
TEST(Xcsf, LearnsAConstantJacobianIn7D) {
  const Eigen::MatrixXd jacobian = Eigen::MatrixXd::Random(3, 7);
  XcsfOptions o;
  o.max_population = 200;
  o.eps0 = 1e-9;
  o.chi = 0.0;  // crossover averages a young parent's weights into a confident gain matrix
  Xcsf learner({7, 7, 3}, o);
  Rng rng(21);
  for (int t = 0; t < 2000; ++t) {
    const Eigen::VectorXd phi = random_vector(7, rng, -1.0, 1.0);
    learn(learner, random_vector(7, rng), phi, jacobian * phi, rng);
  }
  LocalModelSet models(3, 7);
  int seen = 0;
  Eigen::MatrixXd weighted = Eigen::MatrixXd::Zero(3, 7);
  double activity = 0.0;
  for (int k = 0; k < 50; ++k) {
    models.clear();
    learner.local_models(random_vector(7, rng), models);
    for (int i = 0; i < models.size(); ++i, ++seen) {
      EXPECT_GT(models.activity(i), std::exp(-1.0));
      EXPECT_LE(models.activity(i), 1.0);
      // Young fields still carry the RLS prior's bias (about 1 / (rls_init * samples)).
      EXPECT_LT((models.jacobian(i) - jacobian).norm() / jacobian.norm(), 0.2);
      weighted += models.activity(i) * models.jacobian(i);
      activity += models.activity(i);
    }
  }
  EXPECT_GT(seen, 0);
  EXPECT_LT((weighted / activity - jacobian).norm() / jacobian.norm(), 1e-2);
  EXPECT_LE(learner.micro_size(), 200);
}

TEST(Xcsf, CoveredButUntrainedFieldReachesTheControllerOnlyOnceExperienced) {
  XcsfOptions o;
  o.theta_ga = 1e9;  // no GA: one field only
  o.eps0 = 1e-12;    // keeps learning from every sample after the first
  o.cover_stretch_min = 0.2;
  o.cover_stretch_max = 0.3;
  Xcsf learner({2, 2, 1}, o);
  Rng rng(22);
  const Eigen::Vector2d x(0.5, 0.5);
  LocalModelSet models(1, 2);
  // A zero motion is predicted exactly by the zero Jacobian: covering, but no learning.
  EXPECT_FALSE(learn(learner, x, Eigen::Vector2d(0.3, -0.2), Eigen::VectorXd::Zero(1), rng));
  ASSERT_EQ(learner.macro_size(), 1);
  learner.local_models(x, models);
  EXPECT_TRUE(models.empty());
  EXPECT_EQ(learner.predict(x, Eigen::Vector2d(1.0, 1.0))[0], 0.0);
  const Population before = population(learner);
  EXPECT_EQ(before.experience[0], 0);
  EXPECT_EQ(before.jacobians.norm(), 0.0);

  const Eigen::RowVector2d jacobian(0.7, -0.4);
  for (int t = 1; t <= 6; ++t) {
    const Eigen::Vector2d phi = random_vector(2, rng, -1.0, 1.0);
    EXPECT_TRUE(learn(learner, x, phi, jacobian * phi, rng));
    models.clear();
    learner.local_models(x, models);
    EXPECT_EQ(population(learner).experience[0], t);
    EXPECT_EQ(models.size(), t >= learner.control_experience() ? 1 : 0) << t;
  }
  EXPECT_LT((models.jacobian(0) - jacobian).norm(), 1e-3);
  EXPECT_NEAR(models.activity(0), 1.0, 1e-12);  // x is the centre
}

TEST(Xcsf, MicroPopulationNeverExceedsN) {
  XcsfOptions o = crossed_ridge_options(60);
  Xcsf learner(crossed_ridge_dims(), o, 6000);
  Rng rng(23);
  Eigen::VectorXd x(2), y(1), none(0);
  for (int t = 0; t < 6000; ++t) {
    x << uniform01(rng), uniform01(rng);
    y[0] = testing::crossed_ridge(x[0], x[1]);
    learn(learner, x, none, y, rng);
    ASSERT_LE(learner.micro_size(), 60) << t;
  }
  const Population e = population(learner);
  std::int64_t micro = 0;
  for (const auto n : e.numerosity) micro += n;
  EXPECT_EQ(micro, learner.micro_size());
  EXPECT_EQ(learner.micro_size(), 60);
  EXPECT_TRUE(learner.condensing());
}

// On an exactly linear function every field becomes accurate, and accurate experienced fields
// subsume the offspring they contain: far fewer macro-classifiers than without subsumption.
TEST(Xcsf, SubsumptionByAccurateGeneralFieldsCompactsThePopulation) {
  const auto run = [](double theta_sub) {
    XcsfOptions o = crossed_ridge_options(400);
    o.theta_sub = theta_sub;
    o.learn_only_from_failures = false;
    Xcsf learner(crossed_ridge_dims(), o);
    Rng rng(24);
    Eigen::VectorXd x(2), y(1), none(0);
    for (int t = 0; t < 8000; ++t) {
      x << uniform01(rng), uniform01(rng);
      y[0] = 0.3 + 2.0 * x[0] - x[1];
      learn(learner, x, none, y, rng);
    }
    return learner.macro_size();
  };
  const int with = run(20);
  const int without = run(1e12);
  EXPECT_LT(with, without / 2) << "with " << with << " without " << without;
}

TEST(Xcsf, ProducesIdenticalBytesForTheSameSeed) {
  const auto train = [](std::uint64_t seed) {
    Xcsf learner(crossed_ridge_dims(), crossed_ridge_options(300), 4000);
    Rng rng(seed);
    train_crossed_ridge(learner, 4000, rng);
    return learner.save_to_string();
  };
  const std::string a = train(5);
  EXPECT_EQ(a, train(5));
  EXPECT_NE(a, train(6));
}

TEST(Xcsf, SaveRestoreAndContinueEqualsNeverStopping) {
  const XcsfOptions o = crossed_ridge_options(300);
  Xcsf straight(crossed_ridge_dims(), o, 6000);
  Rng rng(7);
  train_crossed_ridge(straight, 3000, rng);
  const std::string checkpoint = straight.save_to_string();
  Rng rng_copy = rng;                        // the caller owns and checkpoints the RNG
  train_crossed_ridge(straight, 3000, rng);  // passes condensation start at 5400

  std::istringstream in(checkpoint);
  Xcsf resumed = Xcsf::restore(in);
  EXPECT_EQ(resumed.save_to_string(), checkpoint);
  train_crossed_ridge(resumed, 3000, rng_copy);
  EXPECT_EQ(resumed.save_to_string(), straight.save_to_string());
  EXPECT_TRUE(resumed.condensing());
}

// Closest-classifier matching (the authors' Java XCSF): during condensation every sample is
// matched by the nearest fields holding condensation_closest micro-classifiers, so nothing is
// covered any more, and prediction uses the same set, also far outside every field.
TEST(Xcsf, CondensationMatchesTheClosestFieldsInsteadOfCovering) {
  const XcsfOptions o = crossed_ridge_options(400);
  Xcsf learner(crossed_ridge_dims(), o);
  Rng rng(11);
  train_crossed_ridge(learner, 3000, rng);
  learner.start_condensation();
  int macro = learner.macro_size();
  Eigen::VectorXd x(2), y(1), none(0);
  for (int t = 0; t < 2000; ++t) {
    x << testing::uniform01(rng), testing::uniform01(rng);
    y[0] = testing::crossed_ridge(x[0], x[1]);
    learn(learner, x, none, y, rng);
    EXPECT_LE(learner.macro_size(), macro) << t;  // no covering
    macro = learner.macro_size();
  }
  x << 40.0, -40.0;  // no ellipsoid reaches this far: the prediction is still finite
  EXPECT_TRUE(std::isfinite(learner.predict(x, none)[0]));
  XcsfOptions bad = o;
  bad.condensation_closest = kMaxCondensationClosest + 1;
  EXPECT_THROW(Xcsf(crossed_ridge_dims(), bad), InputError);
}

TEST(Xcsf, RestoreRejectsCorruptImages) {
  Xcsf learner(crossed_ridge_dims(), crossed_ridge_options(100));
  Rng rng(8);
  train_crossed_ridge(learner, 500, rng);
  const std::string good = learner.save_to_string();
  const auto error_of = [](const std::string& bytes) -> std::string {
    try {
      Xcsf::restore_from_string(bytes, "ckpt.bin");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  EXPECT_NE(error_of(flipped).find("ckpt.bin: checksum mismatch"), std::string::npos);
  EXPECT_NE(error_of(good.substr(0, good.size() - 9)).find("ckpt.bin"), std::string::npos);
  EXPECT_NE(error_of("not a learner at all").find("bad magic"), std::string::npos);
  EXPECT_EQ(error_of(good), "");
}

TEST(Xcsf, PredictionAndControllerViewDoNotChangeTheLearner) {
  Xcsf learner({3, 2, 2}, XcsfOptions{});
  Rng rng(9);
  for (int t = 0; t < 3000; ++t) {
    const Eigen::VectorXd x = random_vector(3, rng);
    const Eigen::VectorXd phi = random_vector(2, rng, -1.0, 1.0);
    const Eigen::Vector2d y(std::sin(3 * x[0]) * phi[0] + phi[1], x[1] * phi[0] - phi[1]);
    learn(learner, x, phi, y, rng);
  }
  const std::uint64_t before = population_hash(learner);
  const Xcsf& view = learner;
  LocalModelSet models(2, 2);
  Eigen::VectorXd out(2);
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd x = random_vector(3, rng);
    view.predict(x, random_vector(2, rng), out);
    view.local_models(x, models);
  }
  (void)view.statistics();
  (void)population(view);
  EXPECT_GT(models.size(), 0);
  EXPECT_EQ(population_hash(learner), before);
}

TEST(Xcsf, ExportAgreesWithMatchingAndTheControllerView) {
  Xcsf learner({2, 3, 2}, XcsfOptions{});
  Rng rng(10);
  for (int t = 0; t < 2000; ++t) {
    const Eigen::VectorXd x = random_vector(2, rng);
    const Eigen::VectorXd phi = random_vector(3, rng, -1.0, 1.0);
    learn(learner, x, phi, Eigen::Vector2d(x[0] * phi[0] + phi[2], phi[1]), rng);
  }
  const Population e = population(learner);
  ASSERT_EQ(e.centres.rows(), learner.macro_size());
  const Eigen::Vector2d x(0.4, 0.6);
  LocalModelSet models(2, 3);
  learner.local_models(x, models);
  int k = 0;
  for (int i = 0; i < e.centres.rows(); ++i) {
    const Eigen::Vector2d d = x - e.centres.row(i).transpose();
    const Eigen::Matrix2d shape =
        Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(e.shapes.row(i).data());
    const double d2 = d.dot(shape * d);
    if (d2 >= 1.0 || e.experience[i] < 4) continue;
    ASSERT_LT(k, models.size());
    EXPECT_NEAR(models.activity(k), std::exp(-d2), 1e-12);
    const Eigen::Matrix<double, 2, 3, Eigen::RowMajor> j =
        Eigen::Map<const Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(e.jacobians.row(i).data());
    EXPECT_EQ((models.jacobian(k) - j).norm(), 0.0);
    ++k;
  }
  EXPECT_EQ(k, models.size());
  EXPECT_EQ(e.offsets.cols(), 0);
}

TEST(Xcsf, StatisticsCountIterationsAndLearning) {
  Xcsf learner(crossed_ridge_dims(), crossed_ridge_options(200));
  Rng rng(12);
  train_crossed_ridge(learner, 3000, rng);
  const XcsfStatistics s = learner.statistics();
  EXPECT_EQ(s.iterations, 3000);
  EXPECT_EQ(s.macro, learner.macro_size());
  EXPECT_EQ(s.micro, learner.micro_size());
  EXPECT_GT(s.learning_iterations, 0);
  EXPECT_LE(s.learning_iterations, 3000);
  EXPECT_DOUBLE_EQ(s.learning_share, static_cast<double>(s.learning_iterations) / 3000.0);
  // The workspace keeps the error of the sample it learnt last: the system prediction's (the
  // same sum as predict()'s, formed in another order).
  XcsfWorkspace ws(learner);
  const Eigen::Vector2d x(0.3, 0.6);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, testing::crossed_ridge(0.3, 0.6));
  Eigen::VectorXd before(1);
  learner.predict(x, Eigen::VectorXd(0), before);
  learner.learn(ws, x, Eigen::VectorXd(0), y, rng);
  EXPECT_NEAR(ws.error(), std::abs(before[0] - y[0]), 1e-12);
}

// The evolutionary event counts add up: every GA event places two offspring (subsumed, merged
// or inserted), every covering event and offspring adds one micro-classifier, every learn() has a
// non-empty match set, and a checkpoint keeps the counts. On an exactly linear function accurate
// fields subsume offspring; on the crossed ridge with eps0 below what the fields reach none can.
TEST(Xcsf, EvolutionEventCountsAddUp) {
  const auto check = [](const XcsfStatistics& s, std::int64_t micro) {
    EXPECT_EQ(s.offspring_subsumed + s.offspring_merged + s.offspring_inserted, 2 * s.ga_events);
    EXPECT_GE(s.covering_events, 1);
    EXPECT_GE(s.covering_events + 2 * s.ga_events, micro);
    EXPECT_GE(s.match_set_sum, s.iterations);
  };
  XcsfOptions o = crossed_ridge_options(300);
  o.learn_only_from_failures = false;
  Xcsf linear(crossed_ridge_dims(), o);
  Rng rng(31);
  Eigen::VectorXd x(2), y(1), none(0);
  for (int t = 0; t < 6000; ++t) {
    x << uniform01(rng), uniform01(rng);
    y[0] = 0.3 + 2.0 * x[0] - x[1];
    learn(linear, x, none, y, rng);
  }
  const XcsfStatistics s = linear.statistics();
  check(s, linear.micro_size());
  EXPECT_GT(s.ga_events, 100);
  EXPECT_GT(s.offspring_subsumed, s.ga_events / 2) << "accurate general fields subsume";

  XcsfOptions strict = crossed_ridge_options(300);
  strict.eps0 = 1e-9;
  Xcsf ridge(crossed_ridge_dims(), strict);
  train_crossed_ridge(ridge, 4000, rng);
  const XcsfStatistics r = ridge.statistics();
  check(r, ridge.micro_size());
  EXPECT_EQ(r.offspring_subsumed, 0);
  EXPECT_GT(r.offspring_inserted, 0);

  std::istringstream in(ridge.save_to_string());
  const XcsfStatistics restored = Xcsf::restore(in).statistics();
  EXPECT_EQ(restored.covering_events, r.covering_events);
  EXPECT_EQ(restored.ga_events, r.ga_events);
  EXPECT_EQ(restored.offspring_merged, r.offspring_merged);
  EXPECT_EQ(restored.offspring_inserted, r.offspring_inserted);
  EXPECT_EQ(restored.match_set_sum, r.match_set_sum);
}

// condensation_gain_boost: with it (the default) condensation's start adds V0 to every gain, so
// the first samples after it move the weights far more than without it. Until condensation the
// two learners are the same, bit for bit; the option survives a checkpoint.
TEST(Xcsf, CondensationGainBoostOnlyActsWhenCondensationStarts) {
  const auto learner = [](bool boost) {
    XcsfOptions o = crossed_ridge_options(300);
    o.condensation_gain_boost = boost;
    return Xcsf(crossed_ridge_dims(), o, 4000);  // condensation after 3,600 learn() calls
  };
  Xcsf with = learner(true), without = learner(false);
  Rng rng_with(41), rng_without(41);
  train_crossed_ridge(with, 3600, rng_with);
  train_crossed_ridge(without, 3600, rng_without);
  ASSERT_FALSE(with.condensing());
  const Population before = population(with);
  EXPECT_EQ(before.jacobians, population(without).jacobians);
  EXPECT_EQ(before.offsets, population(without).offsets);
  train_crossed_ridge(with, 50, rng_with);
  train_crossed_ridge(without, 50, rng_without);
  ASSERT_TRUE(with.condensing());
  EXPECT_NE(population(with).offsets, population(without).offsets);
  std::istringstream in(without.save_to_string());
  EXPECT_FALSE(Xcsf::restore(in).options().condensation_gain_boost);
}

TEST(Xcsf, InvalidDimensionsAndOptionsThrowInputError) {
  XcsfOptions bad;
  bad.beta = 0;
  EXPECT_THROW(Xcsf({2, 2, 1}, bad), InputError);
  EXPECT_THROW(Xcsf({0, 2, 1}, XcsfOptions{}), InputError);
  EXPECT_THROW(Xcsf({2, 3, 1, PredictionInput::kCentredCondition}, XcsfOptions{}), InputError);
}

}  // namespace
}  // namespace xcsfarm::learners

namespace xcsfarm::learners {
namespace {

using testing::learn;
using testing::population;
using testing::Population;

// Every field's d^2 from x, with its index (2-D conditions).
std::vector<std::pair<double, int>> field_distances(const Population& e, const Eigen::Vector2d& x) {
  std::vector<std::pair<double, int>> by_distance;
  for (int i = 0; i < e.centres.rows(); ++i) {
    const Eigen::Vector2d d = x - e.centres.row(i).transpose();
    const Eigen::Matrix2d shape =
        Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>>(e.shapes.row(i).data());
    by_distance.push_back({d.dot(shape * d), i});
  }
  return by_distance;
}

// The learner's models at x are the experienced matching fields, in index order.
void expect_experienced_matching_fields(const Xcsf& learner, const Eigen::Vector2d& x) {
  const Population e = population(learner);
  LocalModelSet models(1, 2);
  learner.local_models(x, models);
  int k = 0;
  for (const auto& [d2, i] : field_distances(e, x)) {
    if (d2 >= 1.0 || e.experience[i] < learner.control_experience()) continue;
    ASSERT_LT(k, models.size());
    EXPECT_NEAR(models.activity(k), std::exp(-d2), 1e-12);
    EXPECT_EQ(models.jacobian(k)(0, 0), e.jacobians(i, 0));
    ++k;
  }
  EXPECT_GT(k, 0);
  EXPECT_EQ(k, models.size());
}

// The learner's models at x are the experienced fields among the closest by d^2 until their
// numerosities reach `closest`, nearest first; returns the fitness-weighted mean prediction of the
// whole closest set for phi. `outside`: x lies outside every field.
double expect_closest_set_fields(const Xcsf& learner, const Eigen::Vector2d& x,
                                 const Eigen::Vector2d& phi, int closest, bool outside = true) {
  const Population e = population(learner);
  std::vector<std::pair<double, int>> by_distance = field_distances(e, x);
  std::sort(by_distance.begin(), by_distance.end());
  LocalModelSet models(1, 2);
  learner.local_models(x, models);
  double fitness_sum = 0.0, prediction = 0.0;
  int numerosity = 0, k = 0;
  for (std::size_t r = 0; r < by_distance.size() && numerosity < closest; ++r) {
    const auto [d2, i] = by_distance[r];
    if (outside) {
      EXPECT_GE(d2, 1.0);
    }
    numerosity += static_cast<int>(e.numerosity[i]);
    const Eigen::RowVector2d j(e.jacobians(i, 0), e.jacobians(i, 1));
    fitness_sum += e.fitness[i];
    prediction += e.fitness[i] * j.dot(phi);
    if (e.experience[i] < learner.control_experience()) continue;
    if (k >= models.size()) {
      ADD_FAILURE() << "fewer models than experienced closest fields";
      return 0.0;
    }
    EXPECT_NEAR(models.activity(k), std::exp(-d2), 1e-12 * std::max(1.0, std::exp(-d2)));
    EXPECT_EQ(models.jacobian(k)(0, 0), j[0]);
    ++k;
  }
  EXPECT_EQ(k, models.size());
  EXPECT_GT(models.size(), 0);
  return prediction / fitness_sum;
}

void train_bilinear(Xcsf& learner, int samples, Rng& rng) {
  for (int t = 0; t < samples; ++t) {
    const Eigen::VectorXd x = random_vector(2, rng);
    const Eigen::VectorXd phi = random_vector(2, rng, -1.0, 1.0);
    learn(learner, x, phi, Eigen::VectorXd::Constant(1, x[0] * phi[0] - phi[1]), rng);
  }
}

// During condensation (closest-classifier matching, no covering) the controller's view is the
// experienced matching fields, as the paper's section 3.2 says, and only where none matches the
// experienced fields of the closest-classifier set that learn() and predict() use, with activity
// exp(-d^2) (below exp(-1) outside the ellipsoids): no posture is left without local models, and
// there predict() is the fitness-weighted mean of exactly those fields' predictions.
TEST(Xcsf, CondensationControllerViewFallsBackToTheClosestSet) {
  XcsfOptions o;
  o.max_population = 300;
  o.eps0 = 1e-9;
  o.condensation_closest = 5;
  Xcsf learner({2, 2, 1}, o);
  Rng rng(31);
  train_bilinear(learner, 4000, rng);
  const Eigen::Vector2d x(9.0, -9.0), phi(0.4, -0.8);
  LocalModelSet before(1, 2);
  learner.local_models(x, before);
  EXPECT_EQ(before.size(), 0);  // outside condensation (by default) no fallback
  learner.start_condensation();
  expect_experienced_matching_fields(learner, Eigen::Vector2d(0.3, 0.7));
  const double prediction = expect_closest_set_fields(learner, x, phi, 5);
  EXPECT_NEAR(learner.predict(x, phi)[0], prediction, 1e-12);
}

// control_fallback_always: the same fallback before condensation, far outside the population and
// where only inexperienced fields match. learn() and predict() ignore the option (in a trial the
// samples still change, because goal babbling follows the controller's commands). The option
// survives a checkpoint and needs a closest-classifier set.
TEST(Xcsf, ControlFallbackAlwaysFallsBackBeforeCondensation) {
  XcsfOptions o;
  o.max_population = 300;
  o.eps0 = 1e-9;
  o.condensation_closest = 5;
  XcsfOptions always = o;
  always.control_fallback_always = true;
  Xcsf with({2, 2, 1}, always), without({2, 2, 1}, o);
  Rng rng_with(31), rng_without(31);
  train_bilinear(with, 4000, rng_with);
  train_bilinear(without, 4000, rng_without);
  ASSERT_FALSE(with.condensing());
  const Population e = population(with);
  EXPECT_EQ(e.centres, population(without).centres);
  EXPECT_EQ(e.jacobians, population(without).jacobians);
  expect_experienced_matching_fields(with, Eigen::Vector2d(0.3, 0.7));
  const Eigen::Vector2d x(9.0, -9.0), phi(0.4, -0.8);
  LocalModelSet none(1, 2);
  without.local_models(x, none);
  EXPECT_EQ(none.size(), 0);
  expect_closest_set_fields(with, x, phi, 5);
  // Before condensation predict() still uses the single closest field, with or without.
  EXPECT_EQ(with.predict(x, phi), without.predict(x, phi));
  // A posture far outside: covering adds a field there, which matches but has one sample.
  const Eigen::Vector2d fresh(3.0, 3.0);
  Rng once_with(77), once_without(77);
  learn(with, fresh, phi, Eigen::VectorXd::Constant(1, 0.3), once_with);
  learn(without, fresh, phi, Eigen::VectorXd::Constant(1, 0.3), once_without);
  const Population after = population(with);
  int young_matching = 0, old_matching = 0;
  for (const auto& [d2, i] : field_distances(after, fresh)) {
    if (d2 >= 1.0) continue;
    (after.experience[i] < with.control_experience() ? young_matching : old_matching) += 1;
  }
  if (old_matching == 0 && young_matching > 0) {
    LocalModelSet young(1, 2);
    without.local_models(fresh, young);
    EXPECT_EQ(young.size(), 0);
    expect_closest_set_fields(with, fresh, phi, 5, false);
  } else {
    ADD_FAILURE() << "the set-up gave " << old_matching << " experienced and " << young_matching
                  << " inexperienced fields matching (3, 3)";
  }
  std::istringstream in(with.save_to_string());
  EXPECT_EQ(to_json(Xcsf::restore(in).options()), to_json(always));
  always.condensation_closest = 0;
  EXPECT_THROW(Xcsf({2, 2, 1}, always), InputError);
}

}  // namespace
}  // namespace xcsfarm::learners

namespace xcsfarm::learners {
namespace {

// The error estimate's two readings on a field's first sample (rate 1 under the moyenne adaptive
// modifiee): a-priori it is the zero model's error mean |y|; a-posteriori the error left after the
// RLS step, |y| / (1 + phi^T V0 phi) per output for one sample.
TEST(Xcsf, APrioriAndAPosterioriErrorOnTheFirstSample) {
  const Eigen::Vector2d x(0.5, 0.5), phi(0.3, -0.4);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 0.8);
  for (const bool a_priori : {false, true}) {
    XcsfOptions o;
    o.theta_ga = 1e9;
    o.eps0 = 1e-12;
    o.a_priori_error = a_priori;
    Xcsf learner({2, 2, 1}, o);
    Rng rng(41);
    ASSERT_TRUE(learn(learner, x, phi, y, rng));
    const double expected = a_priori ? 0.8 : 0.8 / (1.0 + o.rls_init * phi.squaredNorm());
    EXPECT_NEAR(population(learner).error[0], expected, 1e-12) << a_priori;
  }
}

// With the young-field gate a field takes no part in fitness sharing until it has 1 / beta = 10
// updates: the covered field of one repeated sample keeps its covering fitness 0.01 for its first
// nine updates and then moves toward its relative accuracy 1 at rate beta; without the gate it
// moves from the first update on.
TEST(Xcsf, YoungFieldGateKeepsYoungFieldsOutOfFitnessSharing) {
  const Eigen::Vector2d x(0.5, 0.5), phi(0.3, -0.4);
  const Eigen::VectorXd y = Eigen::VectorXd::Constant(1, 0.8);
  for (const bool gate : {false, true}) {
    XcsfOptions o;
    o.theta_ga = 1e9;  // no GA: one field
    o.learn_only_from_failures = false;
    o.young_field_gate = gate;
    Xcsf learner({2, 2, 1}, o);
    Rng rng(43);
    double fitness = 0.01;
    for (int update = 1; update <= 12; ++update) {
      learn(learner, x, phi, y, rng);
      ASSERT_EQ(learner.macro_size(), 1);
      if (!gate || update >= 10) fitness += o.beta * (1.0 - fitness);
      EXPECT_DOUBLE_EQ(population(learner).fitness[0], fitness) << gate << " " << update;
    }
  }
}

}  // namespace
}  // namespace xcsfarm::learners
