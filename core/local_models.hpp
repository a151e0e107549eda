#pragma once
// The controller's view of a learnt velocity-kinematics model (paper section 3.2): the local
// linear models active at one posture, each an activity weight a_i and a Jacobian J_i
// (task_dim x dof, task-space units per radian). XCSF fills it with its experienced matching
// receptive fields, the analytic oracle with the arm's true Jacobian at weight 1; the controller in
// arm/ consumes it. It lives in core/ so that neither arm/ nor learners/ depends on the other.
//
// The set owns its storage and keeps its capacity across clear(), so a control loop that reuses one
// set allocates only while it grows to the largest match set it sees (reserve() avoids even that).

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <vector>

#include "core/check.hpp"

namespace xcsfarm {

class LocalModelSet {
 public:
  LocalModelSet() = default;
  LocalModelSet(int task_dim, int dof) { reset(task_dim, dof); }

  // Empties the set and fixes the Jacobians' shape (task_dim x dof) for the models that follow.
  void reset(int task_dim, int dof) {
    XCSFARM_CHECK(task_dim > 0 && dof > 0, "local model shape must be positive");
    task_dim_ = task_dim;
    dof_ = dof;
    clear();
    if (jacobians_.size() < activities_.size() * block()) {
      jacobians_.resize(activities_.size() * block());
    }
  }

  // Empties the set, keeping shape and capacity.
  void clear() { count_ = 0; }

  // Makes room for `models` models without further allocation.
  void reserve(std::size_t models) {
    if (models > activities_.size()) {
      activities_.resize(models);
      jacobians_.resize(models * block());
    }
  }

  // Appends a model with the given activity and returns its Jacobian (task_dim x dof,
  // zero-initialised) for the caller to fill.
  Eigen::Map<Eigen::MatrixXd> append(double activity) {
    double* j = append_uninitialised(activity);
    std::fill(j, j + block(), 0.0);
    return Eigen::Map<Eigen::MatrixXd>(j, task_dim_, dof_);
  }

  // Appends a model with the given activity and returns its Jacobian's storage (task_dim x dof,
  // column-major, unspecified contents) for the caller to overwrite entirely. The fast path of a
  // learner that copies its models out.
  double* append_uninitialised(double activity) {
    if (count_ == activities_.size()) reserve(std::max<std::size_t>(16, 2 * count_));
    activities_[count_] = activity;
    return jacobians_.data() + count_++ * block();
  }

  // Appends a copy of `jacobian` (task_dim x dof) with the given activity.
  template <typename Derived>
  void add(double activity, const Eigen::MatrixBase<Derived>& jacobian) {
    XCSFARM_CHECK(jacobian.rows() == task_dim_ && jacobian.cols() == dof_,
                  "local model Jacobian has the wrong shape");
    append(activity) = jacobian;
  }

  int size() const { return static_cast<int>(count_); }
  bool empty() const { return count_ == 0; }
  int task_dim() const { return task_dim_; }
  int dof() const { return dof_; }
  double activity(int i) const { return activities_[static_cast<std::size_t>(i)]; }
  Eigen::Map<const Eigen::MatrixXd> jacobian(int i) const {
    return Eigen::Map<const Eigen::MatrixXd>(jacobian_data(i), task_dim_, dof_);
  }
  // Model i's Jacobian storage: task_dim x dof, column-major.
  const double* jacobian_data(int i) const {
    return jacobians_.data() + static_cast<std::size_t>(i) * block();
  }

 private:
  std::size_t block() const { return static_cast<std::size_t>(task_dim_ * dof_); }

  int task_dim_ = 0;
  int dof_ = 0;
  std::size_t count_ = 0;           // models in the set
  std::vector<double> activities_;  // capacity entries, the first count_ in use
  std::vector<double> jacobians_;   // column-major task_dim x dof blocks, one per model
};

}  // namespace xcsfarm
