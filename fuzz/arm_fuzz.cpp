// libFuzzer target: an arm description (configs/arms/*.json), from raw bytes through the JSON
// reader to a validated arm (arm::arm_spec_from_json), then the arm model built from it and one
// forward-kinematics evaluation, so that an accepted spec is also a usable one. Bad input must end
// in InputError. Built by the `fuzz` preset; run by scripts/fuzz.sh.

#include <cstddef>
#include <cstdint>
#include <string>

#include "arm/arm_json.hpp"
#include "arm/arm_model.hpp"
#include "arm/kinematics.hpp"
#include "core/errors.hpp"
#include "core/json_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json j = xcsfarm::parse_json_text(text, "fuzz-arm.json");
    const xcsfarm::arm::ArmSpec spec = xcsfarm::arm::arm_spec_from_json(j);
    const xcsfarm::arm::ArmModel model(spec);
    const Eigen::Vector3d tip = xcsfarm::arm::end_effector(model, model.centre());
    if (!tip.allFinite()) __builtin_trap();  // an accepted arm must have a finite end effector
  } catch (const xcsfarm::InputError&) {
    // rejected, with a message
  }
  return 0;
}
