#pragma once
// Forward kinematics and the analytic Cartesian Jacobian of an ArmModel (paper eqs. 1 and 2).
// Cartesian coordinates are in the shoulder frame (docs/DESIGN.md section 3): x lateral (the
// extended arm at q = 0 points along +x), y up, z backward (-z is the front). Metres and radians.
// Nothing here allocates on the heap.

#include <Eigen/Core>

#include "arm/arm_model.hpp"

namespace xcsfarm::arm {

// End-effector position xi = f(q), m, shoulder frame. `q` has dof() entries.
Eigen::Vector3d end_effector(const ArmModel& model, const JointVector& q);

// End-effector position and, when `jacobian` is given, J(q) = d f / d q (3 x dof, m per rad).
// Column i is w_i x (p - o_i) for active joint i with world axis w_i at origin o_i.
void forward_kinematics(const ArmModel& model, const JointVector& q, Eigen::Vector3d& position,
                        Jacobian* jacobian);

// Rotation by `angle` about the unit axis `axis`.
Eigen::Matrix3d axis_rotation(Axis axis, double angle);

}  // namespace xcsfarm::arm
