#pragma once
// What the trial loop needs of a learner of velocity kinematics, in the arm's own units: local
// models at a posture (Jacobians in task units per radian), learning from one sample, statistics,
// and a checkpoint image. Two implementations: XCSF (learners/xcsf.hpp, adapted to the arm's
// units here) and the oracle (the arm's analytic Jacobian as one local model of weight 1).

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

#include "arm/arm_model.hpp"
#include "arm/task_space.hpp"
#include "core/local_models.hpp"
#include "core/random.hpp"
#include "engine/trial_config.hpp"
#include "learners/xcsf.hpp"

namespace xcsfarm::engine {

struct LearnerStatistics {
  int macro = 0;           // receptive fields (macro-classifiers); 1 for the oracle
  std::int64_t micro = 0;  // numerosity sum; 1 for the oracle
};

class KinematicsLearner {
 public:
  virtual ~KinematicsLearner() = default;

  // The local models active at posture `q` (rad, dof entries): Jacobians 3 x dof, task units per
  // rad. Replaces the contents of `out`. Never changes the learner.
  virtual void local_models(const arm::JointVector& q, LocalModelSet& out) const = 0;
  // The same models (bit for bit) for a caller that moves along a path of nearby postures, such
  // as the offline test's movements: `cache` comes from make_path_cache() and belongs to the
  // caller (one per thread); a learner may keep work in it from one posture to the next (XCSF
  // matches incrementally). A null cache means none.
  class PathCache {
   public:
    virtual ~PathCache() = default;
  };
  virtual std::unique_ptr<PathCache> make_path_cache() const { return nullptr; }
  virtual void local_models_along_path(const arm::JointVector& q, LocalModelSet& out,
                                       PathCache* /*cache*/) const {
    local_models(q, out);
  }
  // The predicted task-space motion (3 entries, task units per step) of joint motion `q_dot` at
  // `q`.
  virtual Eigen::Vector3d predict(const arm::JointVector& q,
                                  const arm::JointVector& q_dot) const = 0;
  // Learns from the sample (q, q_dot executed, xi_dot observed); returns whether it triggered
  // learning (XCSF learns only from failures).
  virtual bool learn(const arm::JointVector& q, const arm::JointVector& q_dot,
                     const Eigen::Vector3d& xi_dot, Rng& rng) = 0;
  virtual LearnerStatistics statistics() const = 0;

  // One goal-babbling iteration at posture q: begin_step(q), step_local_models(out),
  // step_predict(q_dot), step_learn(q_dot, xi_dot, rng), in that order, give exactly what
  // local_models(q, out), predict(q, q_dot) and learn(q, q_dot, xi_dot, rng) give; a learner may
  // share work between them (XCSF matches once instead of three times). The defaults call those.
  virtual void begin_step(const arm::JointVector& q) { step_q_ = q; }
  virtual void step_local_models(LocalModelSet& out) const { local_models(step_q_, out); }
  virtual Eigen::Vector3d step_predict(const arm::JointVector& q_dot) const {
    return predict(step_q_, q_dot);
  }
  virtual bool step_learn(const arm::JointVector& q_dot, const Eigen::Vector3d& xi_dot, Rng& rng) {
    return learn(step_q_, q_dot, xi_dot, rng);
  }

  // XCSF's learner, or null for the oracle.
  virtual const learners::Xcsf* xcsf() const { return nullptr; }

 protected:
  arm::JointVector step_q_;  // the posture of the open step
};

// The arm's true Jacobian in the trial's task space. learn() changes nothing.
class OracleLearner : public KinematicsLearner {
 public:
  OracleLearner(const arm::ArmModel& model, arm::TaskSpace space) : model_(model), space_(space) {}

  void local_models(const arm::JointVector& q, LocalModelSet& out) const override;
  Eigen::Vector3d predict(const arm::JointVector& q, const arm::JointVector& q_dot) const override;
  bool learn(const arm::JointVector&, const arm::JointVector&, const Eigen::Vector3d&,
             Rng&) override {
    return false;
  }
  LearnerStatistics statistics() const override { return {1, 1}; }

 private:
  const arm::ArmModel& model_;
  arm::TaskSpace space_;
};

// XCSF on the arm (paper section 3.2): the condition input is the posture normalised to [0, 1]^n
// by the joint ranges, the prediction input the executed joint motion divided by each joint's
// velocity limit (so that it is of order 1, DESIGN.md section 4), the output the observed
// task-space motion. The learnt weights W (3 x n) map the scaled input, so the Jacobian in task
// units per rad is J = W diag(1 / v_max).
class XcsfLearner : public KinematicsLearner {
 public:
  // `output_scale`: u above (3 entries).
  XcsfLearner(const arm::ArmModel& model, const learners::XcsfOptions& options,
              std::int64_t total_iterations, const Eigen::Vector3d& output_scale);
  XcsfLearner(const arm::ArmModel& model, learners::Xcsf xcsf, const Eigen::Vector3d& output_scale);

  void local_models(const arm::JointVector& q, LocalModelSet& out) const override;
  std::unique_ptr<PathCache> make_path_cache() const override;
  void local_models_along_path(const arm::JointVector& q, LocalModelSet& out,
                               PathCache* cache) const override;
  Eigen::Vector3d predict(const arm::JointVector& q, const arm::JointVector& q_dot) const override;
  bool learn(const arm::JointVector& q, const arm::JointVector& q_dot,
             const Eigen::Vector3d& xi_dot, Rng& rng) override;
  LearnerStatistics statistics() const override;
  void begin_step(const arm::JointVector& q) override;
  void step_local_models(LocalModelSet& out) const override;
  Eigen::Vector3d step_predict(const arm::JointVector& q_dot) const override;
  bool step_learn(const arm::JointVector& q_dot, const Eigen::Vector3d& xi_dot, Rng& rng) override;
  const learners::Xcsf* xcsf() const override { return &xcsf_; }

 private:
  const arm::ArmModel& model_;
  learners::Xcsf xcsf_;
  Eigen::Vector3d output_scale_;
  // From the learner's units to the arm's: J_arm = diag(row_scale_) J diag(column_scale_).
  Eigen::Vector3d row_scale_;      // 1 / output_scale_
  arm::JointVector column_scale_;  // 1 / max_velocity
};

// u for the trial's task space and learner length unit: lengths scaled, angles not.
Eigen::Vector3d learner_output_scale(const TrialConfig& config);

std::unique_ptr<KinematicsLearner> make_learner(const arm::ArmModel& model,
                                                const TrialConfig& config);

}  // namespace xcsfarm::engine
