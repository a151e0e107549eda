#pragma once
// The two task spaces of the paper: Cartesian (shoulder frame, metres) and egocentric (paper
// section 4.2, eq. 6: distance d, horizontal angle rho, vertical angle psi, seen from a centre of
// view at the egocentric origin; the shoulder sits at ArmSpec::shoulder_in_view there).
//
// Egocentric coordinates, from p = [x, y, z] in the view frame:
//   d   = |p|
//   rho = atan2(x, -z)                        in (-pi, pi]; 0 straight ahead (-z)
//   psi = sign(y) acos(sqrt(x^2 + z^2) / d)   in [-pi/2, pi/2], computed as atan2(y, sqrt(x^2+z^2))
// with the paper's special cases: x = z = 0, y != 0 gives rho = sign(y) pi/2; the origin gives
// rho = psi = 0. The paper prints the goal [25, 0, -70] cm as [0.812, -0.519, -0.123]; formula (6)
// as printed gives rho = +0.519 there (d and psi agree). We follow the formula.
//
// Differences of rho wrap to (-pi, pi]; task_difference() is the one place that knows this.

#include <Eigen/Core>
#include <string>

#include "arm/arm_model.hpp"
#include "core/fields.hpp"

namespace xcsfarm::arm {

enum class TaskSpace { kCartesian, kEgocentric };

// "cartesian" / "egocentric".
std::string task_space_name(TaskSpace space);
// Inverse of task_space_name(); throws InputError naming `where` for any other string.
TaskSpace parse_task_space(const std::string& name, const std::string& where);

// Wraps an angle to (-pi, pi].
double wrap_angle(double angle);

// Eq. 6 for a point `p` in the egocentric (view) frame.
Eigen::Vector3d egocentric_from_view(const Eigen::Vector3d& p);
// d [d, rho, psi] / d p at `p` (3 x 3). Where rho or psi are not differentiable (x = z = 0) their
// rows are zero, so the controller sees no usable direction in those coordinates there.
Eigen::Matrix3d egocentric_derivative(const Eigen::Vector3d& p);

// A Cartesian position (shoulder frame) in `space` as the arm's sensor reads it: through
// ArmSpec::sensor_offset and sensor_rotation when the body has them, else true_task(). What the
// controller is given as a goal and sees as the end effector.
Eigen::Vector3d to_task(const ArmModel& model, TaskSpace space, const Eigen::Vector3d& cartesian);
// The same position's true coordinates in `space`, whatever the sensor.
Eigen::Vector3d true_task(const ArmModel& model, TaskSpace space, const Eigen::Vector3d& cartesian);

// `to - from` in `space`, with rho's difference wrapped in the egocentric space.
Eigen::Vector3d task_difference(TaskSpace space, const Eigen::Vector3d& to,
                                const Eigen::Vector3d& from);

// End effector in `space` as the sensor reads it (to_task()), and when `jacobian` is given the
// Jacobian of that reading d xi / d q (3 x dof). Returns the true Cartesian position in
// `cartesian` as well, when given.
void task_kinematics(const ArmModel& model, TaskSpace space, const JointVector& q,
                     Eigen::Vector3d& xi, Jacobian* jacobian, Eigen::Vector3d* cartesian = nullptr);

}  // namespace xcsfarm::arm

template <>
struct xcsfarm::EnumNames<xcsfarm::arm::TaskSpace> {
  static constexpr std::array<std::pair<std::string_view, arm::TaskSpace>, 2> kNames = {
      {{"cartesian", arm::TaskSpace::kCartesian}, {"egocentric", arm::TaskSpace::kEgocentric}}};
};
