#pragma once
#include <numbers>
#include <random>

#include "arm/arm_model.hpp"
#include "core/random.hpp"

namespace xcsfarm::arm::testing {

inline constexpr double kPi = std::numbers::pi;

// A posture drawn uniformly within the joint limits.
inline JointVector random_posture(const ArmModel& model, Rng& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  JointVector x(model.dof());
  for (int i = 0; i < model.dof(); ++i) x[i] = u(rng);
  return model.denormalise(x);
}

inline JointVector joints(std::initializer_list<double> values) {
  JointVector q(static_cast<int>(values.size()));
  int i = 0;
  for (double v : values) q[i++] = v;
  return q;
}

}  // namespace xcsfarm::arm::testing
