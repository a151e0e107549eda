#pragma once
// One control step (paper section 3.2), the loop body of goal babbling, the offline test, the
// single movement and `xcsf-arm reach`: the learner's local models at posture q, the controller's
// command for the task-space motion xi_dot = goal - xi (rho wrapped in the egocentric space) under
// a secondary task, and its execution with motor noise.

#include <Eigen/Core>
#include <memory>
#include <optional>

#include "arm/arm_model.hpp"
#include "arm/controller.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "core/local_models.hpp"
#include "engine/learner.hpp"

namespace xcsfarm::engine {

// What a control step drives: the arm, the task space and the controller, and the controller's
// constants of the learner's models while the learner does not change (TestConstants; null: none).
struct Plant {
  const arm::ArmModel& model;
  arm::TaskSpace space;
  const arm::Controller& controller;
  const arm::PreparedModels* prepared = nullptr;
};

// The constants of a run that does not change its learner (an offline test, the single movement):
// the learner's constant models and the controller's analysis of them, made once and shared by
// every step and thread of the run. Empty for a learner without constant models (the oracle). The
// steps compute the same bits with them as without.
class TestConstants {
 public:
  TestConstants(const KinematicsLearner& learner, const arm::Controller& controller);
  // `plant` (of `controller`) using the constants.
  Plant plant(const Plant& plant) const;
  // Makes `models` receive the constant models by reference (LocalModelSet::use_table).
  void bind(LocalModelSet& models) const { models.use_table(table_.get()); }
  // The constant models (null: none).
  const ModelTable* table() const { return table_.get(); }

 private:
  std::shared_ptr<const ModelTable> table_;
  std::optional<arm::PreparedModels> prepared_;
};

// The step from posture `q`, whose end effector in the task space is `xi`, toward `goal` (task
// space) under `task`: looks the learner at q through `ws`, fills `models` with its local models
// there, and executes the command with `noise` (null: none; `rng` is used only with noise). The
// learner is left looking at q, so that the caller may predict and learn the sample next.
void control_step(const Plant& plant, const KinematicsLearner& learner, LearnerWorkspace& ws,
                  const arm::SecondaryTask& task, const arm::JointVector& q,
                  const Eigen::Vector3d& xi, const Eigen::Vector3d& goal, arm::MotorNoise* noise,
                  Rng* rng, LocalModelSet& models, arm::MotorStep& out);

}  // namespace xcsfarm::engine
