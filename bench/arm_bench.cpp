// Google Benchmark: the arm's per-step costs (forward kinematics with the Jacobian in both task
// spaces, the pseudoinverse as a matrix and applied to a vector, a controller step over a set of
// local models).

#include <benchmark/benchmark.h>

#include "arm/controller.hpp"
#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"

namespace xcsfarm::arm {
namespace {

void BM_ForwardKinematicsJacobian(benchmark::State& state) {
  const ArmModel model(paper7_spec());
  const TaskSpace space = state.range(0) == 0 ? TaskSpace::kCartesian : TaskSpace::kEgocentric;
  JointVector q = model.centre();
  Eigen::Vector3d xi;
  Jacobian j;
  for (auto _ : state) {
    task_kinematics(model, space, q, xi, &j);
    benchmark::DoNotOptimize(j.data());
    q[0] += 1e-9;
  }
  state.SetLabel(task_space_name(space));
}
BENCHMARK(BM_ForwardKinematicsJacobian)->Arg(0)->Arg(1);

void BM_Pseudoinverse(benchmark::State& state) {
  const ArmModel model(paper7_spec());
  Eigen::Vector3d xi;
  Jacobian j;
  task_kinematics(model, TaskSpace::kCartesian, model.centre(), xi, &j);
  for (auto _ : state) {
    JacobianInverse p = pseudoinverse(j, {});
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_Pseudoinverse);

// What the controller does per local model: J^+ applied to one vector (closed form).
void BM_ApplyPseudoinverse(benchmark::State& state) {
  const ArmModel model(paper7_spec());
  Eigen::Vector3d xi;
  Jacobian j;
  task_kinematics(model, TaskSpace::kCartesian, model.centre(), xi, &j);
  Eigen::Vector3d v(0.01, 0.0, -0.01);
  for (auto _ : state) {
    JointVector q = apply_pseudoinverse(j, v, {});
    benchmark::DoNotOptimize(q.data());
    v[0] += 1e-12;
  }
}
BENCHMARK(BM_ApplyPseudoinverse);

void BM_ControllerStep(benchmark::State& state) {
  const ArmModel model(paper7_spec());
  const Controller controller(model);
  const int count = static_cast<int>(state.range(0));
  Eigen::Vector3d xi;
  Jacobian j;
  task_kinematics(model, TaskSpace::kCartesian, model.centre(), xi, &j);
  LocalModelSet models(3, 7);
  for (int m = 0; m < count; ++m) models.add(0.5, j);
  const SecondaryTask task = SecondaryTask::centre(model);
  for (auto _ : state) {
    JointVector c = controller.command(models, {0.01, 0.0, -0.01}, model.centre(), task);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["models"] = count;
}
BENCHMARK(BM_ControllerStep)->Arg(1)->Arg(10)->Arg(30);

}  // namespace
}  // namespace xcsfarm::arm

BENCHMARK_MAIN();
