#include "learners/xcsf_options.hpp"

#include "core/fields_json.hpp"

namespace xcsfarm::learners {

std::vector<InputProblem> validate(const XcsfOptions& o, const std::string& pointer) {
  return validate_described(o, pointer);
}

XcsfOptions xcsf_options_from_json(const nlohmann::json& j, const std::string& pointer,
                                   const XcsfOptions& defaults) {
  return read_described(j, pointer, defaults);
}

nlohmann::json to_json(const XcsfOptions& o) {
  return write_described(o);
}

nlohmann::json with_stored_defaults(nlohmann::json stored) {
  if (!stored.is_object()) return stored;
  for (const StoredDefault& d : Described<XcsfOptions>::kStoredDefaults) {
    if (!stored.contains(d.key)) stored[d.key] = nlohmann::json::parse(d.json);
  }
  return stored;
}

}  // namespace xcsfarm::learners
