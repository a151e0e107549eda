#pragma once
// Executing a joint-velocity command on the simulated arm (paper sections 3.2 and 4): the command
// is scaled down to the per-joint velocity limit keeping its direction, Gaussian motor noise is
// added, and the new posture is clamped to the joint limits. Nothing non-finite leaves this code:
// NaN entries of a command count as 0, infinite ones dominate the direction, and a non-finite
// posture entry is replaced by the joint's centre.

#include <Eigen/Core>
#include <random>
#include <string>

#include "arm/arm_model.hpp"
#include "core/fields.hpp"
#include "core/random.hpp"

namespace xcsfarm::arm {

// What the noise's standard deviation is a fraction of (docs/DESIGN.md section 3). The paper says
// sigma = 0.05 (q_max - q_min), "the range of the configuration space"; read literally that is 20
// times the velocity limit, while the text says the noise "merely disturbs the movement".
enum class NoiseBasis {
  kCommandRange,  // sigma_j = fraction * 2 * max_velocity_j (default: 0.001 rad for the paper arm)
  kJointRange,    // sigma_j = fraction * (max_j - min_j), the literal reading
};

std::string noise_basis_name(NoiseBasis basis);

// Described<MotorNoiseOptions> below documents every field.
struct MotorNoiseOptions {
  double fraction = 0.05;  // the paper's 0.05; 0 switches noise off
  NoiseBasis basis = NoiseBasis::kCommandRange;
  bool before_limit = false;
};

// Per-joint standard deviation (dof entries, rad per step) of the noise `options` describe.
JointVector noise_sigma(const ArmModel& model, const MotorNoiseOptions& options);

// Per-trial motor noise: the standard deviations and the normal distribution's state (which caches
// a second draw, so a checkpoint must keep it: see docs/DESIGN.md section 6).
class MotorNoise {
 public:
  MotorNoise(const ArmModel& model, const MotorNoiseOptions& options);

  const JointVector& sigma() const { return sigma_; }
  bool before_limit() const { return before_limit_; }
  // Writes one draw (dof entries) into `out`, using `rng`.
  void sample(Rng& rng, JointVector& out);

  std::normal_distribution<double>& distribution() { return normal_; }
  const std::normal_distribution<double>& distribution() const { return normal_; }

 private:
  JointVector sigma_;
  bool before_limit_ = false;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// `command` with non-finite entries resolved (see the file comment) and scaled by one factor so
// that no joint exceeds its velocity limit; a command within the limits is returned unchanged.
JointVector limit_velocity(const ArmModel& model, const JointVector& command);

struct MotorStep {
  JointVector commanded;  // the command after velocity limiting
  JointVector noisy;      // commanded + noise
  JointVector executed;   // the posture change that happened: posture - previous (after clamping)
  JointVector posture;    // the new posture, within the limits
};

// One control step from posture `q`: the posture becomes clamp(q + gain x noisy), with the
// model's motor gains (1 unless the body's motors are changed, 0 for a locked joint). `noise` may
// be null (no noise); `rng` is used only with noise.
void execute(const ArmModel& model, const JointVector& q, const JointVector& command,
             MotorNoise* noise, Rng* rng, MotorStep& out);

}  // namespace xcsfarm::arm

namespace xcsfarm {

template <>
struct EnumNames<arm::NoiseBasis> {
  static constexpr std::array<std::pair<std::string_view, arm::NoiseBasis>, 2> kNames = {
      {{"command_range", arm::NoiseBasis::kCommandRange},
       {"joint_range", arm::NoiseBasis::kJointRange}}};
};

template <>
struct Described<arm::MotorNoiseOptions> {
  static constexpr const char* kName = "noise";
  static constexpr const char* kDoc =
      "Motor noise (paper section 3.2): Gaussian on the executed joint command, sigma = fraction "
      "x a range.";
  template <typename Self, typename Visit>
  static void fields(Self& o, Visit&& visit) {
    visit(o.fraction, Field("fraction", FieldGroup::kPaper,
                            "sigma as a fraction of the range (paper: 0.05); 0 "
                            "switches noise off")
                          .in_closed(0, 1));
    visit(o.basis,
          Field("basis", FieldGroup::kExperimental,
                "the range sigma is a fraction of: command_range (twice the velocity limit; "
                "sigma 0.001 rad per step for the paper's arm) or joint_range (max - min, the "
                "literal reading of \"the range of the configuration space\"; sigma 0.195 rad "
                "for the paper's q1, twenty times its velocity limit)"));
    visit(o.before_limit,
          Field("before_limit", FieldGroup::kExperimental,
                "the noise is added to the controller's command before the velocity limit, so "
                "that the limit bounds command plus noise; false, the default, adds it to the "
                "limited command (the executed motion may exceed the limit by the noise)"));
  }
};

}  // namespace xcsfarm
