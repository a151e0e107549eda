#include "learners/ellipsoid.hpp"

#include <cmath>
#include <initializer_list>

namespace xcsfarm::learners {

namespace {

// R <- R G(i, j, theta): only columns i and j change.
void right_multiply_givens(int n, int i, int j, double theta, double* rotation) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  double* col_i = rotation + i * n;
  double* col_j = rotation + j * n;
  for (int r = 0; r < n; ++r) {
    const double ri = col_i[r];
    const double rj = col_j[r];
    col_i[r] = c * ri + s * rj;
    col_j[r] = -s * ri + c * rj;
  }
}

}  // namespace

void rotation_from_angles(int n, const double* angles, RotationOrder order, double* rotation) {
  for (int i = 0; i < n * n; ++i) rotation[i] = 0.0;
  for (int i = 0; i < n; ++i) rotation[i * n + i] = 1.0;
  if (order == RotationOrder::kAscending) {
    int a = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j, ++a) right_multiply_givens(n, i, j, angles[a], rotation);
    }
    return;
  }
  // Descending: from the last plane to the first, so that G(0,1) ends up rightmost.
  int a = angle_count(n) - 1;
  for (int i = n - 1; i >= 0; --i) {
    for (int j = n - 1; j > i; --j, --a) right_multiply_givens(n, i, j, angles[a], rotation);
  }
}

void shape_from_genome(int n, const double* stretches, const double* angles, RotationOrder order,
                       double* shape, double* half_widths, double* rotation) {
  rotation_from_angles(n, angles, order, rotation);
  for (int k = 0; k < n; ++k) {
    // Rows ordered by stretch, shortest axis first (ties by index), so that a partial sum of
    // squares rules a point out as early as possible.
    int rank = 0;
    for (int l = 0; l < n; ++l) {
      rank += stretches[l] < stretches[k] || (stretches[l] == stretches[k] && l < k) ? 1 : 0;
    }
    const double inv = 1.0 / stretches[k];
    for (int j = 0; j < n; ++j) shape[rank * n + j] = rotation[k * n + j] * inv;  // R e_k / s_k
  }
  for (int r = 0; r < n; ++r) {
    double sum = 0.0;
    for (int k = 0; k < n; ++k) {
      const double v = rotation[k * n + r] * stretches[k];
      sum += v * v;
    }
    half_widths[r] = std::sqrt(sum);
  }
}

bool contains(int n, const double* outer_centre, const double* outer_shape,
              const double* inner_centre, const double* inner_stretches,
              const double* inner_rotation, double tolerance, double* scratch) {
  for (int k = 0; k < n; ++k) {
    const double* axis = inner_rotation + k * n;
    for (const double sign : {1.0, -1.0}) {
      for (int j = 0; j < n; ++j)
        scratch[j] = inner_centre[j] + sign * inner_stretches[k] * axis[j];
      if (squared_distance(n, outer_centre, outer_shape, scratch) > 1.0 + tolerance) return false;
    }
  }
  return true;
}

}  // namespace xcsfarm::learners
