#include "arm/controller.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <random>

#include "arm/kinematics.hpp"
#include "arm/motor.hpp"
#include "arm/task_space.hpp"
#include "tests/arm/test_util.hpp"

namespace xcsfarm::arm {
namespace {

using testing::random_posture;

Jacobian random_jacobian(int n, Rng& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Jacobian j(3, n);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < n; ++c) j(r, c) = g(rng);
  }
  return j;
}

JointVector random_vector(int n, Rng& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  JointVector v(n);
  for (int i = 0; i < n; ++i) v[i] = g(rng);
  return v;
}

// J^T (J J^T + mu^2 I)^-1 v, solved in long double.
// J^T (J J^T + mu^2 I)^-1 v, solved in long double, and the condition number of J J^T + mu^2 I
// restricted to J's column space (of J^T J + mu^2 I).
JointVector damped_reference(const Jacobian& j, const Eigen::Vector3d& v, double damping,
                             double* condition) {
  using Matrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const Matrix jl = j.cast<long double>();
  const long double mu2 = static_cast<long double>(damping) * damping;
  Matrix b = jl * jl.transpose();
  for (int k = 0; k < 3; ++k) b(k, k) += mu2;
  const Eigen::Matrix<long double, Eigen::Dynamic, 1> z = b.ldlt().solve(v.cast<long double>());
  Matrix c = jl.transpose() * jl;
  for (int k = 0; k < c.rows(); ++k) c(k, k) += mu2;
  const auto lambda = Eigen::SelfAdjointEigenSolver<Matrix>(c).eigenvalues();
  *condition = static_cast<double>(lambda.maxCoeff() / lambda.minCoeff());
  return (jl.transpose() * z).cast<double>();
}

// J (I - J^+ J) v = 0: null-space motion leaves the end effector where it is (paper eq. 4).
TEST(Pseudoinverse, NullSpaceIdentity) {
  Rng rng(1);
  for (int n = 3; n <= 7; ++n) {
    for (int k = 0; k < 200; ++k) {
      const Jacobian j = random_jacobian(n, rng);
      const JointVector v = random_vector(n, rng);
      const JacobianInverse p = pseudoinverse(j, {});
      const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(n, n) - p * j;
      EXPECT_LT((j * projector * v).norm(), 1e-9);
    }
  }
}

TEST(Pseudoinverse, EqualsCompleteOrthogonalDecomposition) {
  Rng rng(2);
  for (int n = 3; n <= 7; ++n) {
    for (int k = 0; k < 50; ++k) {
      const Jacobian j = random_jacobian(n, rng);
      const Eigen::MatrixXd reference =
          Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(Eigen::MatrixXd(j))
              .pseudoInverse();
      EXPECT_LT((Eigen::MatrixXd(pseudoinverse(j, {})) - reference).norm(),
                1e-9 * reference.norm());
    }
  }
}

TEST(Pseudoinverse, PenroseConditionsForRankDeficientJacobians) {
  Rng rng(3);
  for (int k = 0; k < 100; ++k) {
    Jacobian j = random_jacobian(7, rng);
    j.row(2) = 0.3 * j.row(0) - 2.0 * j.row(1);  // rank 2
    const JacobianInverse p = pseudoinverse(j, {});
    const Eigen::MatrixXd jd(j), pd(p);
    EXPECT_LT((jd * pd * jd - jd).norm(), 1e-9);
    EXPECT_LT((pd * jd * pd - pd).norm(), 1e-9);
    EXPECT_LT((jd * pd - (jd * pd).transpose()).norm(), 1e-9);
    EXPECT_LT((pd * jd - (pd * jd).transpose()).norm(), 1e-9);
  }
}

TEST(Pseudoinverse, ZeroJacobianInvertsToZero) {
  const Jacobian zero = Jacobian::Zero(3, 7);
  EXPECT_EQ(Eigen::MatrixXd(pseudoinverse(zero, {})), Eigen::MatrixXd::Zero(7, 3));
  EXPECT_EQ(Eigen::MatrixXd(pseudoinverse(zero, {1e-3, 1e-9, 0.1})), Eigen::MatrixXd::Zero(7, 3));
}

TEST(Pseudoinverse, NearSingularIsBounded) {
  Rng rng(4);
  for (const double tiny : {1e-5, 1e-8, 1e-12, 1e-15, 0.0}) {
    Jacobian j = random_jacobian(7, rng);
    j.row(2) = j.row(0) + tiny * j.row(1);
    const PseudoinverseOptions truncated{};
    const PseudoinverseOptions damped{1e-3, 1e-9, 0.01};
    const double sigma_max =
        Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(j)).singularValues()[0];
    for (const auto& options : {truncated, damped}) {
      const JacobianInverse p = pseudoinverse(j, options);
      ASSERT_TRUE(p.allFinite());
      // Spectral norm of J^+ at most 1 / cutoff (truncated) or 1 / (2 mu) (damped).
      const double bound = options.damping > 0 ? 1.0 / (2 * options.damping)
                                               : 1.0 / (options.relative_cutoff * sigma_max);
      const double norm = Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(p)).singularValues()[0];
      EXPECT_LE(norm, bound * (1 + 1e-9)) << "tiny " << tiny;
    }
  }
}

// The controller's closed form (apply_pseudoinverse) against the eigen-decomposition it shortcuts:
// well-conditioned, near-singular (both sides of the cut), rank-deficient and zero Jacobians,
// scaled from 1e-6 to 1e3, truncated and damped, 2 to 7 joints.
TEST(Pseudoinverse, AppliedEqualsTheMatrixTimesTheVector) {
  Rng rng(7);
  const PseudoinverseOptions truncated{};
  const PseudoinverseOptions damped{1e-3, 1e-9, 0.01};
  const PseudoinverseOptions coarse{0.1, 1e-4, 0.0};
  int cases = 0;
  for (int n = 2; n <= 7; ++n) {
    for (const double tiny : {1.0, 1e-2, 1e-3, 1.5e-3, 5e-4, 1e-5, 1e-9, 0.0}) {
      for (const double scale : {1e-6, 1e-3, 1.0, 1e3}) {
        Jacobian j = random_jacobian(n, rng);
        // tiny = 1: generic; 0: rank 2 (rank 1 for two joints, whose columns are made close)
        if (n == 2) {
          j.col(1) = j.col(0) + tiny * j.col(1);
        } else {
          j.row(2) = j.row(0) + tiny * j.row(2);
        }
        j *= scale;
        const Eigen::Vector3d v = random_vector(3, rng).head<3>();
        for (const auto& options : {truncated, damped, coarse}) {
          // Two joints, damped: J J^T is singular and the eigen path gives its zero eigenvalue
          // the weight 1 / mu^2, which amplifies rounding in J^T u (u its null vector) to about
          // 1e-5 of the result. There the reference is the definition J^T (J J^T + mu^2 I)^-1 v
          // in long double, met to what double precision allows for a system of that
          // conditioning (rounding J^T J alone moves the solution by about eps * condition).
          double condition = 1.0;
          const bool exact_reference = n == 2 && options.damping > 0;
          const JointVector expected = exact_reference
                                           ? damped_reference(j, v, options.damping, &condition)
                                           : JointVector(pseudoinverse(j, options) * v);
          const double relative = 1e-9 + (exact_reference ? 1e-14 * condition : 0.0);
          const JointVector got = apply_pseudoinverse(j, v, options);
          ASSERT_EQ(got.size(), n);
          EXPECT_LE((got - expected).norm(), relative * expected.norm() + 1e-300)
              << "n " << n << " tiny " << tiny << " scale " << scale << " damping "
              << options.damping << " cutoff " << options.relative_cutoff;
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 6 * 8 * 4 * 3);
  // The zero Jacobian (an untrained model) and one below the absolute cutoff give zero.
  for (const auto& options : {truncated, damped}) {
    EXPECT_EQ(apply_pseudoinverse(Jacobian::Zero(3, 7), {1, 2, 3}, options), JointVector::Zero(7));
    EXPECT_EQ(apply_pseudoinverse(1e-12 * Jacobian::Ones(3, 7), {1, 2, 3}, options),
              JointVector::Zero(7));
  }
}

class ControllerTest : public ::testing::Test {
 protected:
  ArmModel model{paper7_spec()};
  Controller controller{model};
};

TEST_F(ControllerTest, SingleModelIsPseudoinverseControl) {
  Rng rng(5);
  const JointVector q = random_posture(model, rng);
  const Jacobian j = random_jacobian(7, rng);
  const Eigen::Vector3d xi_dot(0.01, -0.02, 0.005);
  const SecondaryTask task = SecondaryTask::centre(model, 0.5);
  LocalModelSet models(3, 7);
  models.add(1.0, j);
  const JacobianInverse p = pseudoinverse(j, {});
  const Eigen::MatrixXd n = Eigen::MatrixXd::Identity(7, 7) - p * j;
  const JointVector expected = p * xi_dot + n * task.velocity(q);
  EXPECT_LT((controller.command(models, xi_dot, q, task) - expected).norm(), 1e-12);
}

TEST_F(ControllerTest, ActivityWeightedAverage) {
  Rng rng(6);
  const JointVector q = random_posture(model, rng);
  const Eigen::Vector3d xi_dot(0.01, 0.0, -0.01);
  const SecondaryTask task = SecondaryTask::centre(model);
  const Jacobian a = random_jacobian(7, rng), b = random_jacobian(7, rng);
  LocalModelSet only_a(3, 7), only_b(3, 7), both(3, 7);
  only_a.add(1.0, a);
  only_b.add(1.0, b);
  both.add(0.8, a);
  both.add(0.2, b);
  const JointVector expected = 0.8 * controller.command(only_a, xi_dot, q, task) +
                               0.2 * controller.command(only_b, xi_dot, q, task);
  EXPECT_LT((controller.command(both, xi_dot, q, task) - expected).norm(), 1e-12);
  // Bad weights fall back to equal ones.
  LocalModelSet bad(3, 7);
  bad.add(std::nan(""), a);
  bad.add(0.0, b);
  const JointVector equal = 0.5 * controller.command(only_a, xi_dot, q, task) +
                            0.5 * controller.command(only_b, xi_dot, q, task);
  EXPECT_LT((controller.command(bad, xi_dot, q, task) - equal).norm(), 1e-12);
}

// The command model by model, in solve()'s order of operations, through the public closed form
// (apply_pseudoinverse()): what the 7-joint controller's eight-lane path must give bit for bit.
JointVector reference_command(const ArmModel& model, const PseudoinverseOptions& inverse,
                              const LocalModelSet& models, const Eigen::Vector3d& xi_dot,
                              const JointVector& q, const SecondaryTask& task) {
  const int n = model.dof();
  const JointVector q0 = task.velocity(model.clamp(q));
  double total = 0.0;
  bool weights_ok = true;
  for (int i = 0; i < models.size(); ++i) {
    weights_ok = weights_ok && std::isfinite(models.activity(i)) && models.activity(i) > 0;
    total += models.activity(i);
  }
  weights_ok = weights_ok && std::isfinite(total) && total > 0;
  JointVector out = JointVector::Zero(n);
  for (int i = 0; i < models.size(); ++i) {
    Jacobian j = models.jacobian(i);
    if (!j.allFinite()) j.setZero();
    Eigen::Vector3d residual = xi_dot;
    for (int k = 0; k < n; ++k) {
      for (int o = 0; o < 3; ++o) residual[o] -= j(o, k) * q0[k];
    }
    const JointVector qi = apply_pseudoinverse(j, residual, inverse);
    const double weight = weights_ok ? models.activity(i) / total : 1.0 / models.size();
    for (int k = 0; k < n; ++k) out[k] += weight * (q0[k] + qi[k]);
  }
  return out;
}

// The 7-joint controller solves eight models at a time; it must give the model-by-model bits for
// sets of every size (whole groups and a rest) mixing generic, near-singular (the eigen path),
// rank-deficient, tiny (all cut), near the absolute cutoff and non-finite Jacobians, truncated
// and damped.
TEST_F(ControllerTest, EightLanePathEqualsTheModelByModelSum) {
  Rng rng(9);
  std::uniform_real_distribution<double> activity(0.05, 1.0);
  std::uniform_int_distribution<int> kind(0, 9);
  int eigen_cases = 0;
  for (const PseudoinverseOptions inverse :
       {PseudoinverseOptions{}, PseudoinverseOptions{1e-3, 1e-9, 0.01}}) {
    ControllerOptions options;
    options.inverse = inverse;
    const Controller lanes(model, options);
    for (const int size : {1, 7, 8, 9, 16, 23, 40, 64, 259}) {
      for (int repeat = 0; repeat < 4; ++repeat) {
        LocalModelSet models(3, 7);
        for (int i = 0; i < size; ++i) {
          Jacobian j = random_jacobian(7, rng);
          switch (kind(rng)) {
            case 0:
              j.row(2) = j.row(0) + 1.2e-3 * j.row(2);  // near the relative cut: eigen path
              ++eigen_cases;
              break;
            case 1:
              j.row(2) = j.row(0);  // rank 2
              break;
            case 2:
              j *= 1e-12;  // below the absolute cutoff
              break;
            case 3:
              if (repeat == 3) j(1, 4) = std::nan("");  // the scalar path zeroes it
              break;
            case 4:
              j *= 1e-9 * (0.5 + activity(rng));  // near the absolute cutoff
              break;
            default:
              j *= 0.1 + activity(rng);
          }
          models.add(repeat == 2 && i == 0 ? 0.0 : activity(rng), j);  // 0: equal weights
        }
        const JointVector q = random_posture(model, rng);
        const Eigen::Vector3d xi_dot = random_vector(3, rng).head<3>();
        const SecondaryTask task = SecondaryTask::centre(model, 0.3);
        const JointVector got = lanes.command(models, xi_dot, q, task);
        const JointVector expected = reference_command(model, inverse, models, xi_dot, q, task);
        for (int k = 0; k < 7; ++k) {
          ASSERT_EQ(got[k], expected[k]) << "size " << size << " repeat " << repeat << " joint "
                                         << k << " damping " << inverse.damping;
        }
      }
    }
  }
  EXPECT_GT(eigen_cases, 50);
}

// A test's controller analyses its constant models once (Controller::prepare); a command over
// them must give the bits of the per-step path, for every joint count's path (two joints' 2 x 2
// form, three, the paper's seven, generated chains of 10 and 14), truncated, damped and
// limit-aware (frozen joints take the per-step path), and for models of every kind: generic,
// near-singular (the eigen path), rank-deficient, below the absolute cutoff, non-finite.
TEST(PreparedModels, GiveTheCommandOfThePerStepPathBitForBit) {
  Rng rng(21);
  std::uniform_real_distribution<double> activity(0.05, 1.0);
  std::uniform_int_distribution<int> kind(0, 9);
  int eigen_cases = 0, frozen_cases = 0, commands = 0;
  std::vector<ArmSpec> arms = {paper7_spec(), chain_spec(10), chain_spec(14)};
  arms.push_back(with_active_joints(paper7_spec(), {"q1", "q4"}));
  arms.push_back(with_active_joints(paper7_spec(), {"q1", "q2", "q4"}));
  for (const ArmSpec& spec : arms) {
    const ArmModel model(spec);
    const int n = model.dof();
    for (const ControllerOptions options :
         {ControllerOptions{}, ControllerOptions{PseudoinverseOptions{1e-3, 1e-9, 0.01}, false},
          ControllerOptions{PseudoinverseOptions{}, true}}) {
      const Controller controller(model, options);
      ModelTable table(3, n, 120, nullptr, 1);
      for (int key = 0; key < table.size(); ++key) {
        Jacobian j = random_jacobian(n, rng);
        switch (kind(rng)) {
          case 0:
            j.row(2) = j.row(0) + 1.2e-3 * j.row(2);  // near the relative cut: eigen path
            break;
          case 1:
            j.row(2) = j.row(0);  // rank 2
            break;
          case 2:
            j *= 1e-12;  // below the absolute cutoff
            break;
          case 3:
            if (key % 3 == 0) j(1, n - 1) = std::nan("");  // the per-step path zeroes it
            break;
          default:
            j *= 0.1 + activity(rng);
        }
        std::copy(j.data(), j.data() + 3 * n, table.jacobian_data(key));
      }
      const PreparedModels prepared = controller.prepare(table);
      std::uniform_int_distribution<int> any_key(0, table.size() - 1);
      for (const int size : {1, 2, 8, 9, 40, 120}) {
        for (int repeat = 0; repeat < 3; ++repeat) {
          LocalModelSet keyed(3, n), copied(3, n);
          keyed.use_table(&table);
          for (int i = 0; i < size; ++i) {
            const int key = any_key(rng);
            const double a = repeat == 1 && i == 0 ? 0.0 : activity(rng);  // 0: equal weights
            keyed.append_constant(a, key);
            copied.add(a, Eigen::Map<const Jacobian>(table.jacobian_data(key), 3, n));
          }
          // At the limits (limit_aware freezes joints there) or inside them.
          JointVector q = random_posture(model, rng);
          if (repeat == 2) q = model.lower();
          const Eigen::Vector3d xi_dot = random_vector(3, rng).head<3>();
          const SecondaryTask task = SecondaryTask::centre(model, 0.3);
          const JointVector expected = controller.command(copied, xi_dot, q, task);
          const JointVector fast = controller.command(keyed, xi_dot, q, task, &prepared);
          const JointVector keyed_only = controller.command(keyed, xi_dot, q, task);
          for (int k = 0; k < n; ++k) {
            ASSERT_EQ(fast[k], expected[k]) << spec.name << " n " << n << " size " << size
                                            << " repeat " << repeat << " joint " << k;
            ASSERT_EQ(keyed_only[k], expected[k]);
          }
          ++commands;
          frozen_cases += options.limit_aware && repeat == 2 ? 1 : 0;
        }
      }
      for (int key = 0; key < table.size(); ++key) {
        eigen_cases += prepared.form(key).path == InverseForm::kEigen ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(commands, 5 * 3 * 6 * 3);
  EXPECT_GT(eigen_cases, 50);
  EXPECT_GT(frozen_cases, 10);
}

// A table of another shape, or prepared constants of another controller's options, are refused;
// constants of another table are not used.
TEST(PreparedModels, BelongToTheirTableAndOptions) {
  const ArmModel model(paper7_spec());
  const Controller controller(model);
  ModelTable wrong(3, 6, 4, nullptr, 1);
  EXPECT_THROW(controller.prepare(wrong), std::logic_error);
  Rng rng(3);
  ModelTable table(3, 7, 4, nullptr, 1), other(3, 7, 4, nullptr, 2);
  for (int key = 0; key < 4; ++key) {
    const Jacobian j = random_jacobian(7, rng);
    std::copy(j.data(), j.data() + 21, table.jacobian_data(key));
    const Jacobian k = random_jacobian(7, rng);
    std::copy(k.data(), k.data() + 21, other.jacobian_data(key));
  }
  LocalModelSet models(3, 7);
  models.use_table(&table);
  models.append_constant(1.0, 2);
  const JointVector q = random_posture(model, rng);
  const SecondaryTask task = SecondaryTask::centre(model);
  const PreparedModels of_other = controller.prepare(other);
  EXPECT_EQ(controller.command(models, {0.01, 0, 0}, q, task, &of_other),
            controller.command(models, {0.01, 0, 0}, q, task));
  ControllerOptions damped;
  damped.inverse.damping = 0.1;
  const Controller another(model, damped);
  const PreparedModels wrong_options = another.prepare(table);
  EXPECT_THROW(controller.command(models, {0.01, 0, 0}, q, task, &wrong_options), std::logic_error);
}

TEST_F(ControllerTest, EmptySetCommandsNothing) {
  const LocalModelSet none(3, 7);
  EXPECT_EQ(controller.command(none, {0.1, 0, 0}, model.centre(), SecondaryTask::centre(model)),
            JointVector::Zero(7));
}

TEST_F(ControllerTest, UntrainedModelGivesOnlyTheSecondaryTask) {
  LocalModelSet models(3, 7);
  models.append(1.0);  // a zero Jacobian
  const JointVector q = model.lower();
  const SecondaryTask task = SecondaryTask::centre(model, 0.1);
  const JointVector c = controller.command(models, {0.3, 0.1, 0.0}, q, task);
  EXPECT_TRUE(c.allFinite());
  EXPECT_LT((c - task.velocity(q)).norm(), 1e-15);
}

TEST_F(ControllerTest, NonFiniteInputsGiveFiniteCommands) {
  Rng rng(7);
  LocalModelSet models(3, 7);
  Jacobian j = random_jacobian(7, rng);
  j(1, 2) = std::numeric_limits<double>::infinity();
  models.add(1.0, j);
  models.add(1.0, random_jacobian(7, rng));
  const double nan = std::nan("");
  const JointVector c =
      controller.command(models, {nan, 0, 0}, model.centre(), SecondaryTask::centre(model));
  EXPECT_TRUE(c.allFinite());
}

// With the arm's own Jacobian as the single model, repeated control steps from postures in the
// inner 80 % of the joint ranges toward the end effector of a posture up to 0.3 rad away per joint;
// never exceeding the velocity limit or the joint limits. Returns the share within `tolerance` (m).
double share_reached(const ArmModel& model, TaskSpace space, const ControllerOptions& options,
                     double gain, double tolerance) {
  const Controller controller(model, options);
  Rng rng(12);
  std::uniform_real_distribution<double> offset(-0.3, 0.3);
  std::uniform_real_distribution<double> inner(0.1, 0.9);
  LocalModelSet models(3, model.dof());
  MotorStep step;
  int reached = 0;
  constexpr int kTasks = 200;
  for (int task = 0; task < kTasks; ++task) {
    JointVector x(model.dof());
    for (int i = 0; i < model.dof(); ++i) x[i] = inner(rng);
    JointVector q = model.denormalise(x);
    JointVector target = q;
    for (int i = 0; i < model.dof(); ++i) target[i] += offset(rng);
    const Eigen::Vector3d goal_cartesian = end_effector(model, model.clamp(target));
    const Eigen::Vector3d goal = to_task(model, space, goal_cartesian);
    const SecondaryTask centre = SecondaryTask::centre(model, gain);
    for (int t = 0; t < 3000; ++t) {
      Eigen::Vector3d xi;
      Jacobian j;
      task_kinematics(model, space, q, xi, &j);
      if ((end_effector(model, q) - goal_cartesian).norm() < 1e-4) break;  // converged
      models.clear();
      models.add(1.0, j);
      const JointVector c = controller.command(models, task_difference(space, goal, xi), q, centre);
      execute(model, q, c, nullptr, nullptr, step);
      EXPECT_LE(step.executed.cwiseAbs().maxCoeff(), 0.01 + 1e-15);
      EXPECT_TRUE(((step.posture - model.lower()).array() >= 0).all());
      EXPECT_TRUE(((model.upper() - step.posture).array() >= 0).all());
      q = step.posture;
    }
    reached += (end_effector(model, q) - goal_cartesian).norm() < tolerance ? 1 : 0;
  }
  return static_cast<double>(reached) / kTasks;
}

// Plain pseudoinverse control (no secondary task) reaches every nearby goal to 1 mm.
TEST(Reaching, PseudoinverseReachesWithinOneMillimetre) {
  const ArmModel model(paper7_spec());
  for (const TaskSpace space : {TaskSpace::kCartesian, TaskSpace::kEgocentric}) {
    EXPECT_EQ(share_reached(model, space, {}, 0.0, 1e-3), 1.0) << task_space_name(space);
  }
}

// With the centre constraint, the paper's controller (no limit awareness) can stall a few
// millimetres short when a joint at its limit is pushed further and clamping cancels the task
// motion (measured: 188 of these 200 tasks within 1 mm, all within 3 cm). It still meets the
// paper's success criterion of 5 % arm length on every task; the limit-aware option reaches all
// of them to 1 mm.
TEST(Reaching, CentreConstraintMeetsThePapersCriterion) {
  const ArmModel model(paper7_spec());
  for (const TaskSpace space : {TaskSpace::kCartesian, TaskSpace::kEgocentric}) {
    EXPECT_EQ(share_reached(model, space, {}, 0.1, 0.05), 1.0) << task_space_name(space);
    EXPECT_GE(share_reached(model, space, {}, 0.1, 1e-3), 0.9) << task_space_name(space);
  }
}

TEST(Reaching, LimitAwareCentreConstraintReachesWithinOneMillimetre) {
  const ArmModel model(paper7_spec());
  ControllerOptions options;
  options.limit_aware = true;
  for (const TaskSpace space : {TaskSpace::kCartesian, TaskSpace::kEgocentric}) {
    EXPECT_EQ(share_reached(model, space, options, 0.1, 1e-3), 1.0) << task_space_name(space);
  }
}

TEST(SecondaryTaskTest, PreferredAngleIsReachedInTheNullSpace) {
  const ArmModel model(paper7_spec());
  const Controller controller(model);
  const Eigen::Vector3d goal(0.25, 0.0, -0.70);
  JointVector q = JointVector::Zero(7);
  const SecondaryTask centre = SecondaryTask::centre(model);
  SecondaryTask wrist = centre;
  wrist.prefer(model, "q6", -1.4);
  LocalModelSet models(3, 7);
  MotorStep step;
  double worst_after_switch = 0.0;
  for (int t = 0; t < 1500; ++t) {
    Eigen::Vector3d xi;
    Jacobian j;
    task_kinematics(model, TaskSpace::kCartesian, q, xi, &j);
    models.clear();
    models.add(1.0, j);
    const JointVector c = controller.command(models, goal - xi, q, t < 500 ? centre : wrist);
    execute(model, q, c, nullptr, nullptr, step);
    q = step.posture;
    const double distance = (end_effector(model, q) - goal).norm();
    if (t >= 500) worst_after_switch = std::max(worst_after_switch, distance);
    if (t == 499) {
      EXPECT_LT(distance, 1e-3);
    }
  }
  // q6 settles near the preferred angle: not exactly at it, because the other joints' centre
  // preferences compete for the same null space. At the equilibrium the secondary velocity has no
  // null-space component left: (I - J^+ J) q_dot_0 = 0.
  EXPECT_LT(q[5], -1.2);
  Eigen::Vector3d xi;
  Jacobian j;
  task_kinematics(model, TaskSpace::kCartesian, q, xi, &j);
  const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(7, 7) - pseudoinverse(j, {}) * j;
  EXPECT_LT((projector * wrist.velocity(q)).norm(), 1e-6);
  EXPECT_LT(worst_after_switch, 0.05);
  EXPECT_LT((end_effector(model, q) - goal).norm(), 1e-3);
}

TEST(SecondaryTaskTest, RejectsUnknownOrInactiveJoints) {
  const ArmModel reduced(with_active_joints(paper7_spec(), {"q1", "q4"}));
  SecondaryTask task = SecondaryTask::centre(reduced);
  EXPECT_THROW(task.prefer(reduced, "q6", 0.0), InputError);
  EXPECT_THROW(task.prefer(reduced, "nope", 0.0), InputError);
  EXPECT_NO_THROW(task.prefer(reduced, "q4", 2.0));
  EXPECT_DOUBLE_EQ(task.target[1], 2.0);
  task.prefer(reduced, "q4", 99.0);  // clamped to the limit
  EXPECT_DOUBLE_EQ(task.target[1], 2.8);
}

}  // namespace
}  // namespace xcsfarm::arm
