#include "arm/motor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/check.hpp"

namespace xcsfarm::arm {

std::string noise_basis_name(NoiseBasis basis) {
  return enum_name(basis);
}

JointVector noise_sigma(const ArmModel& model, const MotorNoiseOptions& options) {
  XCSFARM_CHECK(std::isfinite(options.fraction) && options.fraction >= 0,
                "noise fraction must be finite and non-negative");
  if (options.basis == NoiseBasis::kJointRange) return options.fraction * model.range();
  return options.fraction * 2.0 * model.max_velocity();
}

MotorNoise::MotorNoise(const ArmModel& model, const MotorNoiseOptions& options)
    : sigma_(noise_sigma(model, options)), before_limit_(options.before_limit) {}

void MotorNoise::sample(Rng& rng, JointVector& out) {
  out.resize(sigma_.size());
  for (int i = 0; i < sigma_.size(); ++i) out[i] = sigma_[i] * normal_(rng);
}

JointVector limit_velocity(const ArmModel& model, const JointVector& command) {
  const int n = model.dof();
  XCSFARM_CHECK(command.size() == n, "command has the wrong number of joints");
  JointVector c(n);
  const bool any_infinite = (command.array().isInf()).any();
  for (int i = 0; i < n; ++i) {
    const double v = command[i];
    if (std::isnan(v)) {
      c[i] = 0.0;
    } else if (any_infinite) {
      // Infinite entries give the direction; finite ones are negligible beside them.
      c[i] = std::isinf(v) ? std::copysign(1.0, v) : 0.0;
    } else {
      c[i] = v;
    }
  }
  double scale = 1.0;
  for (int i = 0; i < n; ++i) {
    const double magnitude = std::abs(c[i]);
    if (magnitude > model.max_velocity()[i]) {
      scale = std::min(scale, model.max_velocity()[i] / magnitude);
    }
  }
  return scale < 1.0 ? JointVector(c * scale) : c;
}

void execute(const ArmModel& model, const JointVector& q, const JointVector& command,
             MotorNoise* noise, Rng* rng, MotorStep& out) {
  const JointVector start = model.clamp(q);
  if (noise != nullptr && noise->before_limit()) {
    XCSFARM_CHECK(rng != nullptr, "motor noise needs a random engine");
    JointVector draw;
    noise->sample(*rng, draw);
    out.commanded = limit_velocity(model, command);
    out.noisy = limit_velocity(model, command + draw);
  } else {
    out.commanded = limit_velocity(model, command);
    out.noisy = out.commanded;
    if (noise != nullptr) {
      XCSFARM_CHECK(rng != nullptr, "motor noise needs a random engine");
      JointVector draw;
      noise->sample(*rng, draw);
      out.noisy += draw;
    }
  }
  // A changed motor executes gain x (command + noise); a locked joint is put back by clamp().
  out.posture = model.has_motor_change()
                    ? model.clamp(start + model.motor_gain().cwiseProduct(out.noisy))
                    : model.clamp(start + out.noisy);
  out.executed = out.posture - start;
}

}  // namespace xcsfarm::arm
