#include "arm/controller.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/check.hpp"

namespace xcsfarm::arm {

JacobianInverse pseudoinverse(const Jacobian& jacobian, const PseudoinverseOptions& options) {
  const Eigen::Matrix3d jjt = jacobian * jacobian.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(jjt);
  const Eigen::Vector3d lambda = eigen.eigenvalues().cwiseMax(0.0);  // ascending
  const double sigma_max = std::sqrt(lambda[2]);
  const double cutoff = std::max(options.absolute_cutoff, options.relative_cutoff * sigma_max);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const double sigma = std::sqrt(lambda[k]);
    if (options.damping > 0) {
      if (sigma_max > options.absolute_cutoff) {
        w[k] = 1.0 / (lambda[k] + options.damping * options.damping);
      }
    } else if (sigma > cutoff) {
      w[k] = 1.0 / lambda[k];
    }
  }
  const Eigen::Matrix3d& u = eigen.eigenvectors();
  const Eigen::Matrix3d inner = u * w.asDiagonal() * u.transpose();
  return jacobian.transpose() * inner;
}

namespace {

// J^+ v for J (3 x n, column-major at `j`) into `out` (n entries), as pseudoinverse() defines it.
// Closed form where that definition reduces to J^T (J J^T + mu^2 I)^-1 (mu = 0 when truncating),
// i.e. where no singular value is cut: B = J J^T (+ mu^2 I) is inverted through its adjugate,
// which needs B well away from singular. Its smallest eigenvalue is 1 / ||B^-1||_2 >=
// 1 / ||B^-1||_F = det(B) / ||adj(B)||_F, and its largest at most trace(B); the fast path is taken
// only when these bounds decide the cut with a factor of 2 to spare, so the choice never rests on
// rounding. Everything else (near-singular or rank-deficient J, the zero Jacobian of an untrained
// model) goes through the eigen-decomposition. N > 0: the number of joints, fixed at compile time;
// 0: any n.
template <int N>
void apply_pseudoinverse(const double* j, int n_dynamic, const Eigen::Vector3d& v,
                         const PseudoinverseOptions& options, double* out) {
  const int n = N > 0 ? N : n_dynamic;
  double a00 = 0, a01 = 0, a02 = 0, a11 = 0, a12 = 0, a22 = 0;
  for (int k = 0; k < n; ++k) {
    const double j0 = j[3 * k], j1 = j[3 * k + 1], j2 = j[3 * k + 2];
    a00 += j0 * j0;
    a01 += j0 * j1;
    a02 += j0 * j2;
    a11 += j1 * j1;
    a12 += j1 * j2;
    a22 += j2 * j2;
  }
  const double trace_jjt = a00 + a11 + a22;  // >= lambda_max(J J^T) >= trace / 3
  const double abs2 = options.absolute_cutoff * options.absolute_cutoff;
  if (trace_jjt < 0.5 * abs2) {
    // sigma_max <= absolute_cutoff: every singular value is cut (truncated), and the damped
    // inverse is zero by definition.
    for (int k = 0; k < n; ++k) out[k] = 0.0;
    return;
  }
  double threshold = 0.0;  // lambda_min(B) must exceed this (with the factor 2)
  if (options.damping > 0) {
    const double mu2 = options.damping * options.damping;
    a00 += mu2;
    a11 += mu2;
    a22 += mu2;
    // sigma_max > absolute_cutoff must be certain (lambda_max >= trace / 3); the conditioning bound
    // keeps the adjugate accurate.
    threshold = trace_jjt >= 6.0 * abs2 ? 1e-6 * (trace_jjt + 3 * mu2) : -1.0;
  } else {
    // No singular value at or below max(absolute_cutoff, relative_cutoff * sigma_max).
    const double rel2 = options.relative_cutoff * options.relative_cutoff;
    threshold = std::max(abs2, rel2 * trace_jjt);
  }
  const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22,
               c02 = a01 * a12 - a02 * a11, c11 = a00 * a22 - a02 * a02,
               c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
  const double det = a00 * c00 + a01 * c01 + a02 * c02;
  const double adj_f2 = c00 * c00 + c11 * c11 + c22 * c22 + 2 * (c01 * c01 + c02 * c02 + c12 * c12);
  // det / ||adj||_F > 2 threshold, without dividing (det > 0 is implied).
  if (threshold >= 0 && det > 0 && det * det > 4 * threshold * threshold * adj_f2) {
    const double inv = 1.0 / det;
    const double z0 = (c00 * v[0] + c01 * v[1] + c02 * v[2]) * inv;
    const double z1 = (c01 * v[0] + c11 * v[1] + c12 * v[2]) * inv;
    const double z2 = (c02 * v[0] + c12 * v[1] + c22 * v[2]) * inv;
    for (int k = 0; k < n; ++k) out[k] = j[3 * k] * z0 + j[3 * k + 1] * z1 + j[3 * k + 2] * z2;
    return;
  }
  const Jacobian copy = Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(j, 3, n);
  Eigen::Map<Eigen::VectorXd>(out, n) = pseudoinverse(copy, options) * v;
}

}  // namespace

JointVector apply_pseudoinverse(const Jacobian& jacobian, const Eigen::Vector3d& v,
                                const PseudoinverseOptions& options) {
  JointVector out(jacobian.cols());
  apply_pseudoinverse<0>(jacobian.data(), static_cast<int>(jacobian.cols()), v, options,
                         out.data());
  return out;
}

SecondaryTask SecondaryTask::centre(const ArmModel& model, double gain) {
  SecondaryTask task;
  task.gain = gain;
  task.target = model.centre();
  return task;
}

SecondaryTask& SecondaryTask::prefer(const ArmModel& model, const std::string& joint_name,
                                     double angle, const std::string& where) {
  const int i = model.active_index(joint_name);
  if (i < 0) throw InputError(where, "names no active joint of the arm: \"" + joint_name + "\"");
  if (!std::isfinite(angle)) throw InputError(where, "the preferred angle must be finite");
  target[i] = std::clamp(angle, model.lower()[i], model.upper()[i]);
  return *this;
}

Controller::Controller(const ArmModel& model, ControllerOptions options)
    : model_(model), options_(options) {}

JointVector Controller::solve(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                              const JointVector& q0, const JointVector& frozen) const {
  switch (model_.dof()) {
    case 7:
      return solve_fixed<7>(models, xi_dot, q0, frozen);
    default:
      return solve_fixed<0>(models, xi_dot, q0, frozen);
  }
}

template <int N>
JointVector Controller::solve_fixed(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                                    const JointVector& q0, const JointVector& frozen) const {
  const int n = N > 0 ? N : model_.dof();
  double total = 0.0;
  bool weights_ok = true;
  for (int i = 0; i < models.size(); ++i) {
    const double a = models.activity(i);
    weights_ok = weights_ok && std::isfinite(a) && a > 0;
    total += a;
  }
  weights_ok = weights_ok && std::isfinite(total) && total > 0;
  const bool any_frozen = (frozen.array() != 0).any();

  const JointVector free_q0 = q0.cwiseProduct(JointVector::Ones(n) - frozen);
  JointVector out = JointVector::Zero(n);
  Jacobian copy(3, n);
  double qi[kMaxJoints];
  for (int i = 0; i < models.size(); ++i) {
    const double* j = models.jacobian(i).data();  // 3 x n, column-major
    if (any_frozen || !models.jacobian(i).allFinite()) {
      // Rare paths: a copy with the frozen joints' columns (or everything non-finite) zeroed.
      copy = models.jacobian(i);
      if (!copy.allFinite()) copy.setZero();
      for (int k = 0; k < n; ++k) {
        if (frozen[k] != 0) copy.col(k).setZero();
      }
      j = copy.data();
    }
    // J^+ xi_dot + (I - J^+ J) q0 = q0 + J^+ (xi_dot - J q0).
    Eigen::Vector3d residual = xi_dot;
    for (int k = 0; k < n; ++k) {
      residual[0] -= j[3 * k] * free_q0[k];
      residual[1] -= j[3 * k + 1] * free_q0[k];
      residual[2] -= j[3 * k + 2] * free_q0[k];
    }
    apply_pseudoinverse<N>(j, n, residual, options_.inverse, qi);
    const double weight = weights_ok ? models.activity(i) / total : 1.0 / models.size();
    for (int k = 0; k < n; ++k) out[k] += weight * (free_q0[k] + qi[k]);
  }
  return out;
}

JointVector Controller::command(const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                                const JointVector& q, const SecondaryTask& task) const {
  const int n = model_.dof();
  XCSFARM_CHECK(q.size() == n && task.target.size() == n, "posture or task has the wrong size");
  if (models.empty()) return JointVector::Zero(n);
  XCSFARM_CHECK(models.task_dim() == 3 && models.dof() == n, "local models have the wrong shape");
  const Eigen::Vector3d goal = xi_dot.allFinite() ? xi_dot : Eigen::Vector3d::Zero();
  const JointVector posture = model_.clamp(q);
  const JointVector q0 = task.velocity(posture);
  JointVector frozen = JointVector::Zero(n);
  JointVector out = solve(models, goal, q0, frozen);
  if (!options_.limit_aware) return out;
  // Freeze joints pushed into a limit they sit at, until no further joint is; at most n passes.
  for (int pass = 0; pass < n; ++pass) {
    bool changed = false;
    for (int k = 0; k < n; ++k) {
      const bool at_lower = posture[k] <= model_.lower()[k] && out[k] < 0;
      const bool at_upper = posture[k] >= model_.upper()[k] && out[k] > 0;
      if (frozen[k] == 0 && (at_lower || at_upper)) {
        frozen[k] = 1;
        changed = true;
      }
    }
    if (!changed) break;
    out = solve(models, goal, q0, frozen);
    for (int k = 0; k < n; ++k) {
      if (frozen[k] != 0) out[k] = 0.0;
    }
  }
  return out;
}

}  // namespace xcsfarm::arm
