#include "engine/control_step.hpp"

namespace xcsfarm::engine {

TestConstants::TestConstants(const KinematicsLearner& learner, const arm::Controller& controller)
    : table_(learner.constant_models()) {
  if (table_) prepared_ = controller.prepare(*table_);
}

Plant TestConstants::plant(const Plant& plant) const {
  return {plant.model, plant.space, plant.controller, prepared_ ? &*prepared_ : nullptr};
}

void control_step(const Plant& plant, const KinematicsLearner& learner, LearnerWorkspace& ws,
                  const arm::SecondaryTask& task, const arm::JointVector& q,
                  const Eigen::Vector3d& xi, const Eigen::Vector3d& goal, arm::MotorNoise* noise,
                  Rng* rng, LocalModelSet& models, arm::MotorStep& out) {
  learner.look_at(q, ws);
  learner.models(ws, models);
  const arm::JointVector command = plant.controller.command(
      models, arm::task_difference(plant.space, goal, xi), q, task, plant.prepared);
  arm::execute(plant.model, q, command, noise, rng, out);
}

}  // namespace xcsfarm::engine
