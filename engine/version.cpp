#include "engine/version.hpp"

#include "engine/git_commit.hpp"  // generated at build time (cmake/git_commit.cmake)

namespace xcsfarm::engine {

std::string git_commit() {
  return XCSFARM_GIT_COMMIT;
}

std::string version_string() {
  return std::string(XCSFARM_VERSION) + " (git " + XCSFARM_GIT_COMMIT + ")";
}

}  // namespace xcsfarm::engine
