#pragma once
// A fresh directory for one test: under gtest's TempDir, named by `prefix`, the process id (test
// binaries run in parallel processes) and `name`, emptied when it exists, and created unless
// `create` is false (for code that must create it itself).

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace xcsfarm::testing {

inline std::string scratch_dir(const std::string& prefix, const std::string& name,
                               bool create = true) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                    (prefix + "_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  if (create) std::filesystem::create_directories(dir);
  return dir.string();
}

}  // namespace xcsfarm::testing
