#pragma once
#include <string>

namespace xcsfarm::engine {

// "0.1.0 (git abcdef123456)": the engine's version and the commit it was built from.
std::string version_string();
std::string git_commit();

}  // namespace xcsfarm::engine
