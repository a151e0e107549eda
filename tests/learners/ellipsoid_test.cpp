#include "learners/ellipsoid.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "core/random.hpp"

namespace xcsfarm::learners {
namespace {

struct Ellipsoid {
  int n;
  std::vector<double> centre, stretches, angles, shape, half, rotation;
};

Ellipsoid random_ellipsoid(int n, Rng& rng, RotationOrder order = RotationOrder::kDescending) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Ellipsoid e{n,
              std::vector<double>(n),
              std::vector<double>(n),
              std::vector<double>(angle_count(n)),
              std::vector<double>(n * n),
              std::vector<double>(n),
              std::vector<double>(n * n)};
  for (int j = 0; j < n; ++j) {
    e.centre[j] = u(rng);
    e.stretches[j] = 0.05 + 0.5 * u(rng);
  }
  for (auto& a : e.angles) a = 2.0 * M_PI * u(rng);
  shape_from_genome(n, e.stretches.data(), e.angles.data(), order, e.shape.data(), e.half.data(),
                    e.rotation.data());
  return e;
}

// G(i, j, theta) of learners/ellipsoid.hpp as a dense matrix.
Eigen::MatrixXd givens(int n, int i, int j, double theta) {
  Eigen::MatrixXd g = Eigen::MatrixXd::Identity(n, n);
  g(i, i) = g(j, j) = std::cos(theta);
  g(i, j) = -std::sin(theta);
  g(j, i) = std::sin(theta);
  return g;
}

TEST(Ellipsoid, RotationOrdersMultiplyTheGivensRotationsAsDocumented) {
  Rng rng(2);
  std::uniform_real_distribution<double> u(0.0, 2.0 * M_PI);
  for (int n : {2, 3, 4, 7}) {
    std::vector<double> angles(angle_count(n));
    for (auto& a : angles) a = u(rng);
    Eigen::MatrixXd ascending = Eigen::MatrixXd::Identity(n, n);
    Eigen::MatrixXd descending = Eigen::MatrixXd::Identity(n, n);
    int a = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j, ++a) {
        ascending = ascending * givens(n, i, j, angles[a]);    // G(0,1) leftmost
        descending = givens(n, i, j, angles[a]) * descending;  // G(0,1) rightmost
      }
    }
    std::vector<double> r(n * n);
    rotation_from_angles(n, angles.data(), RotationOrder::kAscending, r.data());
    EXPECT_LT((Eigen::Map<const Eigen::MatrixXd>(r.data(), n, n) - ascending).norm(), 1e-12) << n;
    rotation_from_angles(n, angles.data(), RotationOrder::kDescending, r.data());
    EXPECT_LT((Eigen::Map<const Eigen::MatrixXd>(r.data(), n, n) - descending).norm(), 1e-12) << n;
    // From three dimensions on the orders differ (two planes share an axis).
    if (n >= 3) {
      EXPECT_GT((ascending - descending).norm(), 1e-3) << n;
    }
  }
}

// With only the angles of planes (0,1) and (1,2) set, the descending order (the authors' Java
// XCSF) applies G(0,1) first: e_0 is turned towards e_1, which the second rotation turns further
// towards e_2; the ascending order turns e_0 only towards e_1.
TEST(Ellipsoid, TheDescendingOrderAppliesTheFirstPlaneFirst) {
  const double angles[3] = {M_PI / 2, 0.0, M_PI / 2};  // planes (0,1), (0,2), (1,2)
  double r[9];
  rotation_from_angles(3, angles, RotationOrder::kDescending, r);
  // R e_0 = G(1,2) G(0,1) e_0 = G(1,2) e_1 = e_2 (column 0 of the column-major R).
  EXPECT_NEAR(r[0], 0.0, 1e-15);
  EXPECT_NEAR(r[1], 0.0, 1e-15);
  EXPECT_NEAR(r[2], 1.0, 1e-15);
  rotation_from_angles(3, angles, RotationOrder::kAscending, r);
  // R e_0 = G(0,1) G(1,2) e_0 = G(0,1) e_0 = e_1.
  EXPECT_NEAR(r[0], 0.0, 1e-15);
  EXPECT_NEAR(r[1], 1.0, 1e-15);
  EXPECT_NEAR(r[2], 0.0, 1e-15);
}

TEST(Ellipsoid, RotationIsOrthonormalWithDeterminantOne) {
  Rng rng(3);
  for (const RotationOrder order : {RotationOrder::kDescending, RotationOrder::kAscending}) {
    for (int n : {1, 2, 3, 7}) {
      const Ellipsoid e = random_ellipsoid(n, rng, order);
      const Eigen::Map<const Eigen::MatrixXd> r(e.rotation.data(), n, n);
      EXPECT_LT((r.transpose() * r - Eigen::MatrixXd::Identity(n, n)).norm(), 1e-12) << n;
      EXPECT_NEAR(r.determinant(), 1.0, 1e-12) << n;
    }
  }
}

TEST(Ellipsoid, SquaredDistanceIsTheQuadraticFormOfD) {
  Rng rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n : {2, 3, 7}) {
    const Ellipsoid e = random_ellipsoid(n, rng);
    const Eigen::Map<const Eigen::MatrixXd> r(e.rotation.data(), n, n);
    const Eigen::Map<const Eigen::VectorXd> s(e.stretches.data(), n);
    // D = R S^-2 R^T
    const Eigen::MatrixXd d = r * s.array().pow(-2).matrix().asDiagonal() * r.transpose();
    for (int k = 0; k < 20; ++k) {
      Eigen::VectorXd x(n);
      for (int j = 0; j < n; ++j) x[j] = u(rng);
      const Eigen::VectorXd diff = x - Eigen::Map<const Eigen::VectorXd>(e.centre.data(), n);
      const double expected = diff.dot(d * diff);
      const double got = squared_distance(n, e.centre.data(), e.shape.data(), x.data());
      EXPECT_NEAR(got, expected, 1e-10 * (1.0 + expected));
      const double m = match_distance(n, e.centre.data(), e.half.data(), e.shape.data(), x.data());
      if (expected < 1.0 - 1e-12) {
        EXPECT_NEAR(m, expected, 1e-10);
      } else if (expected > 1.0 + 1e-12) {
        EXPECT_GE(m, 1.0);
      }
    }
  }
}

TEST(Ellipsoid, AxisEndPointsLieOnTheSurfaceAndInsideTheBoundingBox) {
  Rng rng(5);
  for (int n : {2, 7}) {
    const Ellipsoid e = random_ellipsoid(n, rng);
    std::vector<double> p(n);
    for (int k = 0; k < n; ++k) {
      for (int j = 0; j < n; ++j) p[j] = e.centre[j] + e.stretches[k] * e.rotation[k * n + j];
      EXPECT_NEAR(squared_distance(n, e.centre.data(), e.shape.data(), p.data()), 1.0, 1e-12);
      for (int j = 0; j < n; ++j) EXPECT_LE(std::abs(p[j] - e.centre[j]), e.half[j] + 1e-12);
    }
    // The box is tight: the surface point extreme along coordinate r, c + R S (R S)^T e_r / h_r.
    const Eigen::Map<const Eigen::MatrixXd> r(e.rotation.data(), n, n);
    const Eigen::MatrixXd rs =
        r * Eigen::Map<const Eigen::VectorXd>(e.stretches.data(), n).asDiagonal();
    for (int row = 0; row < n; ++row) {
      const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(e.centre.data(), n) +
                                rs * rs.row(row).transpose() / e.half[row];
      EXPECT_NEAR(squared_distance(n, e.centre.data(), e.shape.data(), q.data()), 1.0, 1e-10);
      EXPECT_NEAR(q[row] - e.centre[row], e.half[row], 1e-12);
    }
  }
}

TEST(Ellipsoid, ContainsAShrunkenCopyButNotAShiftedOne) {
  Rng rng(6);
  for (int n : {2, 3, 7}) {
    const Ellipsoid outer = random_ellipsoid(n, rng);
    std::vector<double> scratch(n), shrunk(outer.stretches), shifted(outer.centre),
        grown(outer.stretches);
    for (auto& s : shrunk) s *= 0.9;
    for (auto& s : grown) s *= 1.1;
    const double* c = outer.centre.data();
    const double* sh = outer.shape.data();
    const double* rot = outer.rotation.data();
    constexpr double kTolerance = 1e-12;
    EXPECT_TRUE(contains(n, c, sh, c, outer.stretches.data(), rot, kTolerance, scratch.data()))
        << n;
    EXPECT_TRUE(contains(n, c, sh, c, shrunk.data(), rot, 0.0, scratch.data())) << n;
    EXPECT_FALSE(contains(n, c, sh, c, grown.data(), rot, kTolerance, scratch.data())) << n;
    // Shift the shrunken copy by half its largest semi-axis along that axis: it pokes out.
    int k = 0;
    for (int j = 1; j < n; ++j) {
      if (shrunk[j] > shrunk[k]) k = j;
    }
    for (int j = 0; j < n; ++j) shifted[j] += 0.5 * shrunk[k] * rot[k * n + j];
    EXPECT_FALSE(contains(n, c, sh, shifted.data(), shrunk.data(), rot, kTolerance, scratch.data()))
        << n;
  }
}

// The tolerance decides a copy a hair larger than the subsumer: its axis end points lie at
// d^2 = (1 + 1e-14)^2, outside without a tolerance (the authors' Java XCSF), inside with 1e-12.
TEST(Ellipsoid, TheContainmentToleranceDecidesNearCopies) {
  Rng rng(7);
  for (int n : {2, 7}) {
    const Ellipsoid outer = random_ellipsoid(n, rng);
    std::vector<double> scratch(n), larger(outer.stretches);
    for (auto& s : larger) s *= 1.0 + 1e-14;
    const double* c = outer.centre.data();
    EXPECT_FALSE(contains(n, c, outer.shape.data(), c, larger.data(), outer.rotation.data(), 0.0,
                          scratch.data()))
        << n;
    EXPECT_TRUE(contains(n, c, outer.shape.data(), c, larger.data(), outer.rotation.data(), 1e-12,
                         scratch.data()))
        << n;
  }
}

}  // namespace
}  // namespace xcsfarm::learners
