#include "arm/kinematics.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "core/check.hpp"

namespace xcsfarm::arm {
namespace {

Eigen::Vector3d unit(Axis axis) {
  switch (axis) {
    case Axis::kX:
      return Eigen::Vector3d::UnitX();
    case Axis::kY:
      return Eigen::Vector3d::UnitY();
    case Axis::kZ:
      return Eigen::Vector3d::UnitZ();
  }
  return Eigen::Vector3d::UnitZ();
}

}  // namespace

Eigen::Matrix3d axis_rotation(Axis axis, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  Eigen::Matrix3d r;
  switch (axis) {
    case Axis::kX:
      r << 1, 0, 0, 0, c, -s, 0, s, c;
      break;
    case Axis::kY:
      r << c, 0, s, 0, 1, 0, -s, 0, c;
      break;
    case Axis::kZ:
      r << c, -s, 0, s, c, 0, 0, 0, 1;
      break;
  }
  return r;
}

void forward_kinematics(const ArmModel& model, const JointVector& q, Eigen::Vector3d& position,
                        Jacobian* jacobian) {
  XCSFARM_CHECK(q.size() == model.dof(), "posture has the wrong number of angles");
  const int n = model.joint_count();
  // Joint origins and world axes of the active joints, for the Jacobian columns.
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, kMaxJoints> origins(3, model.dof());
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::ColMajor, 3, kMaxJoints> axes(3, model.dof());
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  int active = 0;
  for (int i = 0; i < n; ++i) {
    const JointSpec& joint = model.spec().joints[static_cast<std::size_t>(i)];
    if (joint.active) {
      origins.col(active) = p;
      axes.col(active) = rotation * unit(joint.axis);  // unchanged by the joint's own rotation
      ++active;
    }
    rotation = rotation * axis_rotation(joint.axis, model.full_angle(i, q));
    p += rotation.col(0) * joint.length;
  }
  // The tool moves the end effector, so it enters every column w_i x (p - o_i) below.
  if (model.spec().tool) p += rotation * *model.spec().tool;
  position = p;
  if (jacobian == nullptr) return;
  jacobian->resize(3, model.dof());
  for (int a = 0; a < model.dof(); ++a) {
    jacobian->col(a) = axes.col(a).cross(p - origins.col(a));
  }
}

Eigen::Vector3d end_effector(const ArmModel& model, const JointVector& q) {
  Eigen::Vector3d p;
  forward_kinematics(model, q, p, nullptr);
  return p;
}

}  // namespace xcsfarm::arm
