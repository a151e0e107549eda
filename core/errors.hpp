#pragma once
// Bad user input (the second error tier, docs/DESIGN.md section 7): thrown at the boundary, caught
// in main (exit code 2) and, per trial, in the scheduler. Every message names the field as a JSON
// pointer (or a flag, a file position) and the rule it breaks.

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace xcsfarm {

// One violated rule: where (a JSON pointer such as "/joints/2/min", a flag such as "--q", or
// "file:line:column") and what rule was broken.
struct InputProblem {
  std::string where;
  std::string rule;
};

// All problems found in one piece of input, reported together.
class InputError : public std::runtime_error {
 public:
  explicit InputError(std::vector<InputProblem> problems)
      : std::runtime_error(format(problems)), problems_(std::move(problems)) {}
  InputError(std::string where, std::string rule)
      : InputError(std::vector<InputProblem>{{std::move(where), std::move(rule)}}) {}

  const std::vector<InputProblem>& problems() const { return problems_; }

 private:
  static std::string format(const std::vector<InputProblem>& problems) {
    std::string text;
    for (const auto& p : problems) {
      if (!text.empty()) text += "\n";
      text += p.where + ": " + p.rule;
    }
    return text;
  }

  std::vector<InputProblem> problems_;
};

}  // namespace xcsfarm
