#pragma once
// Invariant checks that stay on in release builds (the first of two error tiers,
// docs/DESIGN.md section 7).
//
// A failed check is a bug in this program, not bad user input: it throws InvariantError so that
// the scheduler can mark the one trial failed instead of the whole process dying. Bad user input
// is reported with xcsfarm::InputError (core/errors.hpp) at the boundary instead.

#include <stdexcept>
#include <string>

namespace xcsfarm {

class InvariantError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] inline void fail_check(const char* condition, const char* file, int line,
                                    const std::string& message) {
  throw InvariantError(std::string(file) + ":" + std::to_string(line) + ": check failed: " +
                       condition + (message.empty() ? "" : " (" + message + ")"));
}

}  // namespace xcsfarm

#define XCSFARM_CHECK(condition, message)                                               \
  do {                                                                                  \
    if (!(condition)) ::xcsfarm::fail_check(#condition, __FILE__, __LINE__, (message)); \
  } while (false)
