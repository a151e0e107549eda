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

Ellipsoid random_ellipsoid(int n, Rng& rng) {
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
  shape_from_genome(n, e.stretches.data(), e.angles.data(), e.shape.data(), e.half.data(),
                    e.rotation.data());
  return e;
}

TEST(Ellipsoid, RotationIsOrthonormalWithDeterminantOne) {
  Rng rng(3);
  for (int n : {1, 2, 3, 7}) {
    const Ellipsoid e = random_ellipsoid(n, rng);
    const Eigen::Map<const Eigen::MatrixXd> r(e.rotation.data(), n, n);
    EXPECT_LT((r.transpose() * r - Eigen::MatrixXd::Identity(n, n)).norm(), 1e-12) << n;
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12) << n;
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
    EXPECT_TRUE(contains(n, c, sh, c, outer.stretches.data(), rot, scratch.data())) << n;
    EXPECT_TRUE(contains(n, c, sh, c, shrunk.data(), rot, scratch.data())) << n;
    EXPECT_FALSE(contains(n, c, sh, c, grown.data(), rot, scratch.data())) << n;
    // Shift the shrunken copy by half its largest semi-axis along that axis: it pokes out.
    int k = 0;
    for (int j = 1; j < n; ++j) {
      if (shrunk[j] > shrunk[k]) k = j;
    }
    for (int j = 0; j < n; ++j) shifted[j] += 0.5 * shrunk[k] * rot[k * n + j];
    EXPECT_FALSE(contains(n, c, sh, shifted.data(), shrunk.data(), rot, scratch.data())) << n;
  }
}

}  // namespace
}  // namespace xcsfarm::learners
