#include "cli/common.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "arm/arm_json.hpp"
#include "core/errors.hpp"

namespace xcsfarm::cli {

std::vector<double> parse_number_list(const std::string& text, const std::string& flag) {
  std::vector<double> values;
  std::size_t start = 0;
  int index = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::string where = flag + " element " + std::to_string(index + 1);
    if (item.empty()) throw InputError(where, "is empty (expected a number)");
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(item.c_str(), &end);
    if (end == item.c_str() || *end != '\0') {
      throw InputError(where, "is not a number: \"" + item + "\"");
    }
    if (errno == ERANGE || !std::isfinite(v)) {
      throw InputError(where, "must be a finite number: \"" + item + "\"");
    }
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
    ++index;
  }
  return values;
}

arm::ArmSpec resolve_arm(const std::string& value, const std::string& flag) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(value, ec)) return arm::load_arm_file(value);
  if (std::filesystem::is_directory(value, ec)) {
    throw InputError(flag, "names a directory, not an arm file: \"" + value + "\"");
  }
  if (value == "paper7" || value == "paper2dof" || value == "paper3dof") {
    return arm::builtin_arm(value, flag);
  }
  throw InputError(flag,
                   "is neither a readable arm file nor a built-in arm (paper7, paper2dof, "
                   "paper3dof): \"" +
                       value + "\"");
}

}  // namespace xcsfarm::cli
