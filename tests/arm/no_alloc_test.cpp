// Proves that a control step (kinematics, Jacobians in both task spaces, the controller over a
// reused local-model set, and executing the command with noise) allocates nothing on the heap: both
// Eigen's own guard (EIGEN_RUNTIME_NO_MALLOC) and a count of every global operator new.

#include <gtest/gtest.h>

#include "arm/controller.hpp"
#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "tests/support/counting_new.hpp"

namespace xcsfarm::arm {
namespace {

TEST(NoAllocation, ControlStep) {
  for (const std::string& arm : {std::string("paper7"), std::string("paper3dof")}) {
    ArmSpec spec = paper7_spec();
    if (arm == "paper3dof") spec = with_active_joints(spec, {"q1", "q2", "q4"});
    const ArmModel model(spec);
    ControllerOptions aware;
    aware.limit_aware = true;
    const Controller controller(model), limit_aware(model, aware);
    MotorNoise noise(model, {});
    Rng rng(1);
    LocalModelSet models(3, model.dof());
    models.reserve(64);
    SecondaryTask task = SecondaryTask::centre(model);
    MotorStep step;
    JointVector q = model.upper();  // at the limits, so limit awareness has work to do
    Eigen::Vector3d xi;
    Jacobian j;
    const Eigen::Vector3d goal(0.3, 0.1, -0.6);

    const long before = xcsfarm::testing::heap_allocations();
    Eigen::internal::set_is_malloc_allowed(false);
    for (int t = 0; t < 200; ++t) {
      for (const TaskSpace space : {TaskSpace::kCartesian, TaskSpace::kEgocentric}) {
        task_kinematics(model, space, q, xi, &j);
        models.clear();
        for (int m = 0; m < 10; ++m) models.add(0.5 + 0.01 * m, j);
        const Eigen::Vector3d xi_dot = task_difference(space, to_task(model, space, goal), xi);
        const JointVector c =
            (t % 2 == 0 ? controller : limit_aware).command(models, xi_dot, q, task);
        execute(model, q, c, &noise, &rng, step);
        q = step.posture;
      }
    }
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(xcsfarm::testing::heap_allocations() - before, 0) << arm;
  }
}

}  // namespace
}  // namespace xcsfarm::arm
