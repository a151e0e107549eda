#include "arm/task_space.hpp"

#include <cmath>
#include <numbers>

#include "arm/kinematics.hpp"

namespace xcsfarm::arm {

std::string task_space_name(TaskSpace space) {
  return enum_name(space);
}

TaskSpace parse_task_space(const std::string& name, const std::string& where) {
  if (const auto space = enum_from_name<TaskSpace>(name)) return *space;
  throw InputError(where,
                   "must be one of " + enum_name_list<TaskSpace>() + " (got \"" + name + "\")");
}

double wrap_angle(double angle) {
  constexpr double kPi = std::numbers::pi;
  if (!std::isfinite(angle)) return 0.0;
  double a = std::remainder(angle, 2.0 * kPi);  // in [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

Eigen::Vector3d egocentric_from_view(const Eigen::Vector3d& p) {
  constexpr double kHalfPi = std::numbers::pi / 2.0;
  const double x = p.x(), y = p.y(), z = p.z();
  const double d = p.norm();
  const double r = std::hypot(x, z);
  if (d == 0.0) return Eigen::Vector3d::Zero();
  if (r == 0.0) {
    const double s = y > 0 ? 1.0 : -1.0;
    return {d, s * kHalfPi, s * kHalfPi};
  }
  return {d, std::atan2(x, -z), std::atan2(y, r)};
}

Eigen::Matrix3d egocentric_derivative(const Eigen::Vector3d& p) {
  const double x = p.x(), y = p.y(), z = p.z();
  const double d2 = p.squaredNorm();
  const double r2 = x * x + z * z;
  Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
  if (d2 == 0.0) return g;
  const double d = std::sqrt(d2);
  g.row(0) = p.transpose() / d;
  if (r2 == 0.0) return g;
  const double r = std::sqrt(r2);
  // rho = atan2(x, -z): d rho = (-z dx + x dz) / r^2.
  g(1, 0) = -z / r2;
  g(1, 2) = x / r2;
  // psi = atan2(y, r): d psi = (r dy - y dr) / d^2 with dr = (x dx + z dz) / r.
  g(2, 0) = -y * x / (r * d2);
  g(2, 1) = r / d2;
  g(2, 2) = -y * z / (r * d2);
  return g;
}

namespace {

// A Cartesian position in the frame of `space` (the shoulder frame, or the view frame), as the
// sensor reads it when `sensed` and the body has a changed sensor: R p + offset.
Eigen::Vector3d in_frame(const ArmModel& model, TaskSpace space, const Eigen::Vector3d& cartesian,
                         bool sensed) {
  Eigen::Vector3d frame =
      space == TaskSpace::kCartesian ? cartesian : cartesian + model.spec().shoulder_in_view;
  if (sensed && model.has_sensor_change()) {
    frame = model.sensor_rotation() * frame + model.sensor_offset();
  }
  return frame;
}

Eigen::Vector3d from_frame(TaskSpace space, const Eigen::Vector3d& frame) {
  return space == TaskSpace::kCartesian ? frame : egocentric_from_view(frame);
}

}  // namespace

Eigen::Vector3d true_task(const ArmModel& model, TaskSpace space,
                          const Eigen::Vector3d& cartesian) {
  return from_frame(space, in_frame(model, space, cartesian, false));
}

Eigen::Vector3d to_task(const ArmModel& model, TaskSpace space, const Eigen::Vector3d& cartesian) {
  return from_frame(space, in_frame(model, space, cartesian, true));
}

Eigen::Vector3d task_difference(TaskSpace space, const Eigen::Vector3d& to,
                                const Eigen::Vector3d& from) {
  Eigen::Vector3d diff = to - from;
  if (space == TaskSpace::kEgocentric) diff[1] = wrap_angle(diff[1]);
  return diff;
}

void task_kinematics(const ArmModel& model, TaskSpace space, const JointVector& q,
                     Eigen::Vector3d& xi, Jacobian* jacobian, Eigen::Vector3d* cartesian) {
  Eigen::Vector3d p;
  forward_kinematics(model, q, p, jacobian);
  if (cartesian != nullptr) *cartesian = p;
  const Eigen::Vector3d frame = in_frame(model, space, p, true);
  // The reading of R frame + offset has the Jacobian R J, before eq. 6's derivative.
  if (jacobian != nullptr && model.has_sensor_change()) {
    *jacobian = model.sensor_rotation() * (*jacobian);
  }
  xi = from_frame(space, frame);
  if (jacobian != nullptr && space == TaskSpace::kEgocentric) {
    *jacobian = egocentric_derivative(frame) * (*jacobian);
  }
}

}  // namespace xcsfarm::arm
