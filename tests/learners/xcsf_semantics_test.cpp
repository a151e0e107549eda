// The authors' Java XCSF's semantics (the defaults) and the earlier readings kept as options
// (learners/xcsf_options.hpp; docs/DESIGN.md section 4), each pinned where it acts; and the
// learner rebuilt from an exported population (Xcsf::from_population).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "learners/ellipsoid.hpp"
#include "learners/xcsf.hpp"
#include "tests/learners/test_problems.hpp"

namespace xcsfarm::learners {
namespace {

using testing::learn;
using testing::random_vector;
using testing::uniform01;

// One sample on an empty learner: covering, then one update of the new field.
struct OneSample {
  double system_error;
  double field_error;
};

OneSample one_sample(OutputError mode) {
  XcsfOptions o;
  o.error_over_outputs = mode;
  o.theta_ga = 1e9;
  Xcsf learner({2, 2, 3}, o);
  XcsfWorkspace w;
  Rng rng(5);
  const Eigen::Vector2d x(0.4, 0.6), phi(0.7, -0.2);
  const Eigen::Vector3d y(1.0, -2.0, 0.5);
  learner.learn(w, x, phi, y, rng);
  return {w.error(), learner.export_population().column("error")->reals.at(0)};
}

TEST(XcsfSemantics, TheErrorIsSummedOverTheOutputsByDefault) {
  const OneSample sum = one_sample(OutputError::kSum);
  const OneSample mean = one_sample(OutputError::kMean);
  // The untrained system prediction is 0: its error is sum |y| = 3.5, or the mean 3.5 / 3.
  EXPECT_EQ(sum.system_error, 3.5);
  EXPECT_EQ(mean.system_error, 3.5 / 3.0);
  // The field's first error is its a-posteriori absolute error, summed or averaged.
  EXPECT_GT(sum.field_error, 0.0);
  EXPECT_NEAR(sum.field_error, 3.0 * mean.field_error, 1e-15);
  EXPECT_EQ(XcsfOptions{}.error_over_outputs, OutputError::kSum);
}

TEST(XcsfSemantics, CoveredFieldsUseTheConfiguredRotationOrder) {
  for (const RotationOrder order : {RotationOrder::kDescending, RotationOrder::kAscending}) {
    XcsfOptions o;
    o.rotation_order = order;
    o.theta_ga = 1e9;
    Xcsf learner({3, 3, 1}, o);
    Rng rng(9);
    learn(learner, Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(1, 0, 0),
          Eigen::VectorXd::Ones(1), rng);
    const ReceptiveFields p = learner.export_population();
    const double* s = p.column("stretches")->reals.data();
    const double* a = p.column("angles")->reals.data();
    for (const RotationOrder other : {RotationOrder::kDescending, RotationOrder::kAscending}) {
      double shape[9], half[3], rotation[9];
      shape_from_genome(3, s, a, other, shape, half, rotation);
      const Eigen::Map<const Eigen::Matrix3d> at(shape);  // A^T (A is row-major)
      const Eigen::Matrix3d d = at * at.transpose();
      const Eigen::Map<const testing::Rows> stored(p.column("shapes")->reals.data(), 3, 3);
      if (other == order) {
        EXPECT_LT((d - stored).norm(), 1e-12);
      } else {
        EXPECT_GT((d - stored).norm(), 1e-6);
      }
    }
  }
  EXPECT_EQ(XcsfOptions{}.rotation_order, RotationOrder::kDescending);
}

// A learner after GA events from one fixed stream.
ReceptiveFields evolved(XcsfOptions o) {
  o.max_population = 60;
  o.theta_ga = 2;
  o.mu = 0.3;
  o.eps0 = 1e-9;
  Xcsf learner({3, 3, 3}, o);
  Rng rng(17);
  Rng data(18);
  for (int t = 0; t < 1500; ++t) {
    const Eigen::VectorXd x = random_vector(3, data), phi = random_vector(3, data, -1, 1);
    const Eigen::Vector3d y(x[0] * phi[0], x[1] * phi[1] + phi[2], x[2] - phi[0]);
    learn(learner, x, phi, y, rng);
  }
  EXPECT_GT(learner.statistics().ga_events, 100);
  return learner.export_population();
}

// Without crossover the parent's shape is the offspring's before mutation, so the two readings
// learn the same bits; with crossover the offspring's own shape is a mix, and they differ.
TEST(XcsfSemantics, MutationUsesTheParentsShapeFromBeforeCrossover) {
  XcsfOptions parent, offspring;
  offspring.mutation_shape = MutationShape::kOffspring;
  parent.chi = offspring.chi = 0.0;
  EXPECT_EQ(evolved(parent), evolved(offspring));
  parent.chi = offspring.chi = 1.0;
  EXPECT_NE(evolved(parent), evolved(offspring));
  EXPECT_EQ(XcsfOptions{}.mutation_shape, MutationShape::kParent);
}

// The GA in a match set whose fields were all covered at iteration 1 runs at iteration 1 +
// theta_GA when the trigger is `at_least`, one iteration later when it is `exceeds`.
TEST(XcsfSemantics, TheGaRunsOnceTheTimeSinceItsLastRunReachesThetaGa) {
  for (const GaTrigger trigger : {GaTrigger::kAtLeast, GaTrigger::kExceeds}) {
    XcsfOptions o;
    o.ga_trigger = trigger;
    o.theta_ga = 3;
    o.learn_only_from_failures = false;
    o.cover_stretch_min = o.cover_stretch_max = 0.5;
    Xcsf learner({2, 2, 1}, o);
    Rng rng(4);
    const Eigen::Vector2d x(0.5, 0.5), phi(1.0, 0.0);
    std::vector<std::int64_t> events;
    for (int t = 1; t <= 5; ++t) {
      learn(learner, x, phi, Eigen::VectorXd::Ones(1), rng);
      events.push_back(learner.statistics().ga_events);
    }
    const std::vector<std::int64_t> at_least = {0, 0, 0, 1, 1}, exceeds = {0, 0, 0, 0, 1};
    EXPECT_EQ(events, trigger == GaTrigger::kAtLeast ? at_least : exceeds);
  }
  EXPECT_EQ(XcsfOptions{}.ga_trigger, GaTrigger::kAtLeast);
}

// A population of two 1-D fields away from x = 0.9, A (numerosity 4, set size 3) and B
// (numerosity 4, set size 1), with N = 5: covering at x deletes 4 micro-classifiers in one call.
ReceptiveFields two_fields() {
  ReceptiveFields p;
  p.count = 2;
  p.attributes = {{"condition_dim", 1}, {"prediction_dim", 1}, {"output_dim", 1}, {"offset", 0}};
  p.add_reals("centres", {1}).reals = {0.1, 0.3};
  p.add_reals("stretches", {1}).reals = {0.05, 0.05};
  p.add_reals("angles", {0});
  p.add_reals("shapes", {1, 1}).reals = {(1 / 0.05) * (1 / 0.05), (1 / 0.05) * (1 / 0.05)};
  p.add_reals("jacobians", {1, 1}).reals = {0.0, 0.0};
  p.add_reals("offsets", {0});
  p.add_integers("numerosity").integers = {4, 4};
  p.add_integers("experience").integers = {0, 0};
  p.add_reals("fitness", {}).reals = {0.5, 0.5};
  p.add_reals("error", {}).reals = {0.0, 0.0};
  p.add_reals("set_size", {}).reals = {3.0, 1.0};
  return p;
}

// The numerosities of A and B after the deletions, by a replay of the roulette wheel on the same
// stream: covering draws one stretch, then every spin one number; votes set_size x numerosity
// (experience 0: no fitness factor).
std::vector<std::int64_t> replay(DeletionVotes mode, std::uint64_t seed) {
  Rng rng(seed);
  uniform01(rng);  // the covered field's stretch
  std::vector<std::int64_t> num = {4, 4};
  const double set_size[2] = {3.0, 1.0};
  double vote[2] = {12.0, 4.0};
  for (int deleted = 0; deleted < 4;) {
    const double pick = uniform01(rng) * (vote[0] + vote[1]);
    const int victim = pick < vote[0] ? 0 : 1;
    if (num[victim] == 0) continue;  // fixed votes only: spin again
    --num[victim];
    ++deleted;
    if (mode == DeletionVotes::kUpdated) vote[victim] = set_size[victim] * num[victim];
  }
  return num;
}

TEST(XcsfSemantics, DeletionKeepsTheVotesOfItsCallFixed) {
  int differ = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    for (const DeletionVotes mode : {DeletionVotes::kFixed, DeletionVotes::kUpdated}) {
      XcsfOptions o;
      o.max_population = 5;
      o.deletion_votes = mode;
      o.theta_ga = 1e9;
      Xcsf learner = Xcsf::from_population({1, 1, 1}, o, 0, two_fields(), "two fields");
      Rng rng(seed);
      learn(learner, Eigen::VectorXd::Constant(1, 0.9), Eigen::VectorXd::Ones(1),
            Eigen::VectorXd::Ones(1), rng);
      const ReceptiveFields p = learner.export_population();
      // Survivors keep their order; the covered field comes last.
      std::vector<std::int64_t> got = {0, 0};
      for (std::int64_t i = 0; i + 1 < p.count; ++i) {
        got[p.column("centres")->reals[i] == 0.1 ? 0 : 1] = p.column("numerosity")->integers[i];
      }
      EXPECT_EQ(got, replay(mode, seed)) << seed;
    }
    differ += replay(DeletionVotes::kFixed, seed) != replay(DeletionVotes::kUpdated, seed) ? 1 : 0;
  }
  EXPECT_GT(differ, 0);  // the replays tell the two readings apart
  EXPECT_EQ(XcsfOptions{}.deletion_votes, DeletionVotes::kFixed);
}

TEST(XcsfSemantics, AStoredConfigurationWithoutTheKeysKeepsTheEarlierReading) {
  const nlohmann::json old = with_stored_defaults({{"max_population", 60}});
  const XcsfOptions o = xcsf_options_from_json(old);
  EXPECT_EQ(o.error_over_outputs, OutputError::kMean);
  EXPECT_EQ(o.rotation_order, RotationOrder::kAscending);
  EXPECT_EQ(o.mutation_shape, MutationShape::kOffspring);
  EXPECT_EQ(o.ga_trigger, GaTrigger::kExceeds);
  EXPECT_EQ(o.deletion_votes, DeletionVotes::kUpdated);
  EXPECT_EQ(o.containment_tolerance, 1e-12);
  // A key that is present is kept; a configuration given today reads the defaults.
  EXPECT_EQ(with_stored_defaults({{"ga_trigger", "at_least"}})["ga_trigger"], "at_least");
  EXPECT_EQ(xcsf_options_from_json({{"max_population", 60}}).rotation_order,
            RotationOrder::kDescending);
}

// ---- from_population ------------------------------------------------------------------------

Xcsf trained(const XcsfOptions& o, std::int64_t iterations) {
  Xcsf learner({3, 3, 3}, o, iterations);
  Rng rng(31), data(32);
  for (std::int64_t t = 0; t < iterations; ++t) {
    const Eigen::VectorXd x = random_vector(3, data), phi = random_vector(3, data, -1, 1);
    learn(learner, x, phi, Eigen::Vector3d(phi[0] + x[1], phi[1] * x[0], phi[2]), rng);
  }
  return learner;
}

TEST(XcsfFromPopulation, AnswersAsTheLearnerThatExportedIt) {
  XcsfOptions o;
  o.max_population = 80;
  o.eps0 = 1e-4;
  for (const double start : {1.0, 0.5}) {  // without and with condensation at the end
    o.condensation_start = start;
    const Xcsf original = trained(o, 3000);
    const Xcsf copy =
        Xcsf::from_population(original.dims(), o, 3000, original.export_population(), "test");
    EXPECT_EQ(copy.condensing(), original.condensing());
    EXPECT_EQ(copy.export_population(), original.export_population());
    Rng rng(40);
    XcsfWorkspace a, b;
    for (int k = 0; k < 200; ++k) {
      const Eigen::VectorXd x = random_vector(3, rng), phi = random_vector(3, rng, -1, 1);
      original.match(x, a);
      copy.match(x, b);
      LocalModelSet ma(3, 3), mb(3, 3);
      original.local_models(a, ma);
      copy.local_models(b, mb);
      ASSERT_EQ(ma.size(), mb.size());
      for (int i = 0; i < ma.size(); ++i) {
        EXPECT_EQ(ma.activity(i), mb.activity(i));
        EXPECT_EQ(ma.jacobian(i), mb.jacobian(i));
      }
      Eigen::VectorXd pa(3), pb(3);
      original.predict(a, phi, pa);
      copy.predict(b, phi, pb);
      EXPECT_EQ(pa, pb);
    }
  }
}

TEST(XcsfFromPopulation, RefusesAPopulationOfAnotherConfiguration) {
  XcsfOptions o;
  o.max_population = 40;
  const Xcsf original = trained(o, 500);
  const ReceptiveFields p = original.export_population();
  XcsfOptions ascending = o;
  ascending.rotation_order = RotationOrder::kAscending;
  EXPECT_THROW(Xcsf::from_population(original.dims(), ascending, 500, p, "p"), InputError);
  EXPECT_THROW(Xcsf::from_population({4, 4, 3}, o, 500, p, "p"), InputError);
  ReceptiveFields empty_field = p;
  for (FieldColumn& c : empty_field.columns) {
    if (c.name == "numerosity") c.integers[0] = 0;
  }
  try {
    Xcsf::from_population(original.dims(), o, 500, empty_field, "pop.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.problems().at(0).where, "pop.h5/numerosity");
  }
}

}  // namespace
}  // namespace xcsfarm::learners
