#pragma once
// Rotating hyperellipsoid conditions (Butz et al. 2008, ref. [8] of the paper; docs/DESIGN.md
// section 4) in an n-dimensional condition space. The genotype is a centre c (n), stretches s (n,
// the semi-axis lengths) and n(n-1)/2 rotation angles, theta_a for the a-th coordinate plane
// (i, j), i < j, in lexicographic order (0,1), (0,2), ..., (n-2,n-1). G(i,j,theta) is the
// identity but for cos theta at (i,i) and (j,j), -sin theta at (i,j) and sin theta at (j,i). The
// rotation multiplies them in one of two orders (RotationOrder):
//
//   descending  R = G(n-2,n-1,theta_k-1) ... G(0,2,theta_1) G(0,1,theta_0)   (the authors' Java
//               XCSF: its setTransform)
//   ascending   R = G(0,1,theta_0) G(0,2,theta_1) ... G(n-2,n-1,theta_k-1)
//
// The order decides which axes the same angles tilt, so a population is read back only under the
// order it was learnt with.
//
// The matching shape is stored precomputed as A = S^-1 R^T (n x n, row-major), so that
//
//   d^2(x) = |A (x - c)|^2 = (x - c)^T D (x - c),  D = A^T A      (paper eq. 5's D_i)
//
// x matches when d^2 < 1 and the activity is exp(-d^2). The rows of A are the principal axes
// R e_k divided by s_k, ordered by s_k, shortest first (the order leaves D unchanged; the most
// restrictive axis first lets match_distance() stop early). For a cheap rejection, the half-width
// of the ellipsoid's bounding box along each coordinate, h_r = |row r of R S|, is stored too. All
// functions work on raw contiguous storage and never allocate.

#include <limits>

namespace xcsfarm::learners {

// Number of rotation angles of an n-dimensional ellipsoid: n (n - 1) / 2.
constexpr int angle_count(int n) {
  return n * (n - 1) / 2;
}

enum class RotationOrder { kDescending, kAscending };

// R (n x n, column-major) from the angles (radians) as described above.
void rotation_from_angles(int n, const double* angles, RotationOrder order, double* rotation);

// From a genotype (stretches s, angles) computes the shape A = S^-1 R^T (n x n, row-major) and
// the bounding-box half-widths h (n). `rotation` receives R (n x n, column-major).
void shape_from_genome(int n, const double* stretches, const double* angles, RotationOrder order,
                       double* shape, double* half_widths, double* rotation);

// |A (x - c)|^2 summed row by row, stopping once the partial sum reaches `bound` (then some value
// >= bound is returned). The one place that defines the summation order of every distance below.
inline double bounded_distance(int n, const double* centre, const double* shape, const double* x,
                               double bound) {
  double sum = 0.0;
  for (int k = 0; k < n; ++k) {
    const double* row = shape + k * n;
    double dot = 0.0;
    for (int j = 0; j < n; ++j) dot += row[j] * (x[j] - centre[j]);
    sum += dot * dot;
    if (sum >= bound) return sum;
  }
  return sum;
}

// |A (x - c)|^2, the squared Mahalanobis-like distance of x from the centre c.
inline double squared_distance(int n, const double* centre, const double* shape, const double* x) {
  return bounded_distance(n, centre, shape, x, std::numeric_limits<double>::infinity());
}

// d^2(x) when it is below 1 (x matches), else any value >= 1: stops at the first bounding-box
// coordinate or partial sum that rules matching out.
inline double match_distance(int n, const double* centre, const double* half_widths,
                             const double* shape, const double* x) {
  for (int j = 0; j < n; ++j) {
    const double d = x[j] - centre[j];
    if (d > half_widths[j] || d < -half_widths[j]) return 1.0;
  }
  return bounded_distance(n, centre, shape, x, 1.0);
}

// The approximate containment test of docs/DESIGN.md section 4 (the authors' Java XCSF's
// isMoreGeneral): true when all 2n axis end points c_inner +- s_k R_inner e_k of the inner
// ellipsoid lie inside the outer one, d^2 <= 1 + tolerance (0 in Java, where rounding may leave a
// copy just outside; a tolerance of 1e-12 lets an exact copy count). `inner_rotation` is R_inner
// (n x n, column-major); `scratch` holds n doubles.
bool contains(int n, const double* outer_centre, const double* outer_shape,
              const double* inner_centre, const double* inner_stretches,
              const double* inner_rotation, double tolerance, double* scratch);

}  // namespace xcsfarm::learners
