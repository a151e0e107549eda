// libFuzzer target: a study manifest, from raw bytes through the JSON reader to the validated and
// expanded study (engine::parse_manifest), the path a manifest takes in `xcsf-arm run`. Bad input
// must end in InputError; any other exception, a crash, a leak or undefined behaviour is a finding.
// Built by the `fuzz` preset (clang, -fsanitize=fuzzer,address,undefined); run by scripts/fuzz.sh.

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/errors.hpp"
#include "core/json_reader.hpp"
#include "engine/manifest.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json j = xcsfarm::parse_json_text(text, "fuzz.json");
    // Arm file names resolve against the repository's configs/paper/, as a manifest there would.
    xcsfarm::engine::parse_manifest(j, XCSFARM_SOURCE_DIR "/configs/paper");
  } catch (const xcsfarm::InputError&) {
    // rejected, with a message: the expected outcome for bad input
  }
  return 0;
}
