#pragma once
// Linear recursive least squares (Lanzi et al. 2006, ref. [17] of the paper; docs/DESIGN.md section
// 4) for a linear model with q inputs and m outputs that share one gain matrix (the gain depends
// only on the input phi, so every output row uses the same V):
//
//   k = V phi / (lambda + phi^T V phi)
//   W <- W + (y - W phi) k^T             with the a-priori prediction W phi
//   V <- (V - k phi^T V) / lambda
//
// Started from W = 0 and V0 = delta I, after the samples Phi, Y this gives the ridge solution
// W = Y Phi^T (Phi Phi^T + I / delta)^-1 (for lambda = 1). Raw storage, no allocation. Q and M,
// when positive, fix q and m at compile time (fast paths; the same operations in the same order).

namespace xcsfarm::learners {

// The a-priori prediction W phi (m entries) of the m x q column-major weights W.
template <int Q = 0, int M = 0>
inline void linear_predict(int q_dynamic, int m_dynamic, const double* weights, const double* phi,
                           double* out) {
  const int q = Q > 0 ? Q : q_dynamic;
  const int m = M > 0 ? M : m_dynamic;
  for (int o = 0; o < m; ++o) out[o] = 0.0;
  for (int c = 0; c < q; ++c) {
    const double* column = weights + c * m;
    for (int o = 0; o < m; ++o) out[o] += column[o] * phi[c];
  }
}

// One RLS step given the a-priori error e = y - W phi (m entries). W is m x q and V q x q, both
// column-major; V stays exactly symmetric. `v_phi` is q entries of scratch space.
template <int Q = 0, int M = 0>
[[gnu::always_inline]] inline void rls_update(int q_dynamic, int m_dynamic, const double* phi,
                                              const double* error, double lambda, double* weights,
                                              double* gain, double* v_phi) {
  const int q = Q > 0 ? Q : q_dynamic;
  const int m = M > 0 ? M : m_dynamic;
  double denominator = lambda;
  for (int r = 0; r < q; ++r) {
    double sum = 0.0;
    for (int c = 0; c < q; ++c) sum += gain[c * q + r] * phi[c];
    v_phi[r] = sum;
    denominator += phi[r] * sum;
  }
  const double inverse = 1.0 / denominator;
  for (int c = 0; c < q; ++c) {
    const double k = v_phi[c] * inverse;
    double* column = weights + c * m;
    for (int o = 0; o < m; ++o) column[o] += error[o] * k;
  }
  const double forget = 1.0 / lambda;
  for (int c = 0; c < q; ++c) {
    for (int r = 0; r < q; ++r) {
      gain[c * q + r] = (gain[c * q + r] - v_phi[r] * v_phi[c] * inverse) * forget;
    }
  }
}

}  // namespace xcsfarm::learners
