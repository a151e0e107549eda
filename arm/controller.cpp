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
  const int n = model_.dof();
  double total = 0.0;
  bool weights_ok = true;
  for (int i = 0; i < models.size(); ++i) {
    const double a = models.activity(i);
    weights_ok = weights_ok && std::isfinite(a) && a > 0;
    total += a;
  }
  weights_ok = weights_ok && std::isfinite(total) && total > 0;

  const JointVector free_q0 = q0.cwiseProduct(JointVector::Ones(n) - frozen);
  JointVector out = JointVector::Zero(n);
  Jacobian jacobian(3, n);
  for (int i = 0; i < models.size(); ++i) {
    jacobian = models.jacobian(i);
    if (!jacobian.allFinite()) jacobian.setZero();
    for (int k = 0; k < n; ++k) {
      if (frozen[k] != 0) jacobian.col(k).setZero();
    }
    // J^+ xi_dot + (I - J^+ J) q0 = q0 + J^+ (xi_dot - J q0).
    const Eigen::Vector3d residual = xi_dot - jacobian * free_q0;
    const JointVector qi = free_q0 + pseudoinverse(jacobian, options_.inverse) * residual;
    const double weight = weights_ok ? models.activity(i) / total : 1.0 / models.size();
    out += weight * qi;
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
