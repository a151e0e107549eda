#pragma once
// Helpers for tests of bad input: the problems an InputError carries, and whether one of them names
// a given place with a given rule.

#include <string>
#include <vector>

#include "core/errors.hpp"

namespace xcsfarm::testing {

// The problems of the InputError that `f` throws, or none when it does not throw one.
template <typename F>
std::vector<InputProblem> problems_of(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.problems();
  }
  return {};
}

// Whether a problem sits at `where` and its rule contains `rule_part`.
inline bool names(const std::vector<InputProblem>& problems, const std::string& where,
                  const std::string& rule_part) {
  for (const auto& p : problems) {
    if (p.where == where && p.rule.find(rule_part) != std::string::npos) return true;
  }
  return false;
}

// One line per problem, for failure messages.
inline std::string describe(const std::vector<InputProblem>& problems) {
  std::string s;
  for (const auto& p : problems) s += p.where + ": " + p.rule + "\n";
  return s;
}

}  // namespace xcsfarm::testing
