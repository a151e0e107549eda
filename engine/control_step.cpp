#include "engine/control_step.hpp"

namespace xcsfarm::engine {

void control_step(const Plant& plant, const KinematicsLearner& learner, LearnerWorkspace& ws,
                  const arm::SecondaryTask& task, const arm::JointVector& q,
                  const Eigen::Vector3d& xi, const Eigen::Vector3d& goal, arm::MotorNoise* noise,
                  Rng* rng, LocalModelSet& models, arm::MotorStep& out) {
  learner.look_at(q, ws);
  learner.models(ws, models);
  const arm::JointVector command =
      plant.controller.command(models, arm::task_difference(plant.space, goal, xi), q, task);
  arm::execute(plant.model, q, command, noise, rng, out);
}

}  // namespace xcsfarm::engine
