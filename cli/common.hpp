#pragma once
// Helpers shared by the xcsf-arm subcommands: strict parsing of flag values and loading arms.

#include <CLI/CLI.hpp>
#include <charconv>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "arm/arm_model.hpp"

namespace xcsfarm::cli {

// Parses "a,b,c" into finite doubles; throws InputError naming `flag` (and the element) otherwise.
std::vector<double> parse_number_list(const std::string& text, const std::string& flag);

// `value` is a path to an arm file when such a file exists, else the name of a built-in arm
// (paper7, paper2dof, paper3dof). Throws InputError naming `flag`.
arm::ArmSpec resolve_arm(const std::string& value, const std::string& flag);

// A transform for every integer flag (->transform(): a ->check() may not rewrite the text; use
// add_integer_option() below): accepts
// only a decimal integer (an optional sign, digits) that an Int holds. CLI11 2.1 alone clamps a
// 64-bit value that overflows to the type's limit without a word (--seed 18446744073709551616 ran
// as 2^64 - 1, and an int64 --seed above 2^63 - 1 as 2^63 - 1), reads "-1" as 2^64 - 1 for an
// unsigned flag, and 010 as 8 and 0x10 as 16.
template <typename Int>
CLI::Validator exact_integer() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        const char* first = text.data();
        const char* last = first + text.size();
        if (first != last && *first == '+') ++first;
        Int value{};
        const auto [end, error] = std::from_chars(first, last, value);
        if (error == std::errc() && end == last && first != last) {
          // CLI11 converts with base 0 after the check (010 would be octal 8): hand it the
          // decimal value that was checked.
          text = std::to_string(value);
          return "";
        }
        return "must be a whole number in [" + std::to_string(std::numeric_limits<Int>::min()) +
               ", " + std::to_string(std::numeric_limits<Int>::max()) + "] (got \"" + text + "\")";
      },
      "", "exact_integer");
}

// A check for an integer flag (after exact_integer(), which makes its text a decimal integer):
// within [lo, hi], else "must be in [0, 1024] (0: all cores; got 5000)", or "must be at least 1
// (got 0)" when hi is the type's maximum. CLI11's own range checks print their bounds as doubles
// (DBL_MAX for "no upper bound").
inline CLI::Validator integer_range(long long lo, long long hi, const std::string& note = "") {
  return CLI::Validator(
      [lo, hi, note](std::string& text) -> std::string {
        long long value = 0;
        const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (error == std::errc() && end == text.data() + text.size() && value >= lo &&
            value <= hi) {
          return "";
        }
        const bool unbounded =
            hi == std::numeric_limits<int>::max() || hi == std::numeric_limits<long long>::max();
        const std::string rule =
            unbounded ? "must be at least " + std::to_string(lo)
                      : "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
        return rule + " (" + (note.empty() ? "" : note + "; ") + "got " + text + ")";
      },
      "", "integer_range");
}

// Adds an integer flag (Int or std::optional<Int>) with exact_integer<Int>(), the Int taken from
// the variable so that the check always matches it.
template <typename Int>
CLI::Option* add_integer_option(CLI::App* cmd, const std::string& name, Int& value,
                                const std::string& description) {
  return cmd->add_option(name, value, description)->transform(exact_integer<Int>());
}
template <typename Int>
CLI::Option* add_integer_option(CLI::App* cmd, const std::string& name, std::optional<Int>& value,
                                const std::string& description) {
  return cmd->add_option(name, value, description)->transform(exact_integer<Int>());
}

// Exit codes of every subcommand.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;   // the run failed (I/O, a failed trial, a bug)
inline constexpr int kExitBadInput = 2;  // bad flags, files or manifests: nothing was run

}  // namespace xcsfarm::cli
