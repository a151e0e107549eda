#pragma once
// The controller's view of a learnt velocity-kinematics model (paper section 3.2): the local
// linear models active at one posture, each an activity weight a_i and a Jacobian J_i
// (task_dim x dof, task-space units per radian). XCSF fills it with its experienced matching
// receptive fields, the analytic oracle with the arm's true Jacobian at weight 1; the controller in
// arm/ consumes it. It lives in core/ so that neither arm/ nor learners/ depends on the other.
//
// The set owns its storage and keeps its capacity across clear(), so a control loop that reuses one
// set allocates only while it grows to the largest match set it sees (reserve() avoids even that).
//
// While a learner does not change (an offline test, the single movement) its models are constants:
// a ModelTable holds them once, and a set that uses the table refers to its models by key instead
// of copying them at every step (append_constant). The controller derives its own per-model
// constants from a table once (arm::Controller::prepare).

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/check.hpp"

namespace xcsfarm {

// The local models of a learner that does not change, by key (for XCSF the field's index): key k's
// Jacobian is task_dim x dof, column-major, at jacobian_data(k). `owner` and `version` name the
// learner and its state: the learner accepts a table only while both are its own.
class ModelTable {
 public:
  ModelTable(int task_dim, int dof, int count, const void* owner, std::uint64_t version)
      : task_dim_(task_dim),
        dof_(dof),
        count_(count),
        owner_(owner),
        version_(version),
        jacobians_(static_cast<std::size_t>(count) * static_cast<std::size_t>(task_dim * dof)) {
    XCSFARM_CHECK(task_dim > 0 && dof > 0 && count >= 0, "model table shape must be positive");
  }

  int size() const { return count_; }
  int task_dim() const { return task_dim_; }
  int dof() const { return dof_; }
  const void* owner() const { return owner_; }
  std::uint64_t version() const { return version_; }
  double* jacobian_data(int key) { return jacobians_.data() + offset(key); }
  const double* jacobian_data(int key) const { return jacobians_.data() + offset(key); }

 private:
  std::size_t offset(int key) const {
    return static_cast<std::size_t>(key) * static_cast<std::size_t>(task_dim_ * dof_);
  }

  int task_dim_, dof_, count_;
  const void* owner_;
  std::uint64_t version_;
  std::vector<double> jacobians_;
};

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
      keys_.resize(models);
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
    keys_[count_] = -1;
    return jacobians_.data() + count_++ * block();
  }

  // The table whose models append_constant() refers to (null: none); kept across reset() and
  // clear(). The table must outlive its use and have this set's shape.
  void use_table(const ModelTable* table) {
    XCSFARM_CHECK(table == nullptr || (table->task_dim() == task_dim_ && table->dof() == dof_),
                  "model table has the wrong shape");
    table_ = table;
  }
  const ModelTable* table() const { return table_; }

  // Appends the table's model `key` with the given activity, without copying it.
  void append_constant(double activity, int key) {
    if (count_ == activities_.size()) reserve(std::max<std::size_t>(16, 2 * count_));
    activities_[count_] = activity;
    keys_[count_++] = key;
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
  // Model i's Jacobian storage: task_dim x dof, column-major (the table's for a constant model).
  const double* jacobian_data(int i) const {
    const int k = key(i);
    if (k >= 0) return table_->jacobian_data(k);
    return jacobians_.data() + static_cast<std::size_t>(i) * block();
  }
  // Model i's key in table() (append_constant), or -1 for a model of the set's own storage.
  int key(int i) const { return keys_[static_cast<std::size_t>(i)]; }

 private:
  std::size_t block() const { return static_cast<std::size_t>(task_dim_ * dof_); }

  int task_dim_ = 0;
  int dof_ = 0;
  std::size_t count_ = 0;           // models in the set
  std::vector<double> activities_;  // capacity entries, the first count_ in use
  std::vector<int> keys_;           // capacity entries: a model's key in table_, or -1
  const ModelTable* table_ = nullptr;
  std::vector<double> jacobians_;  // column-major task_dim x dof blocks, one per model
};

}  // namespace xcsfarm
