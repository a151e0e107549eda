#pragma once
// A tmpfs mounted on a test's directory, unmounted when the test ends however it ends. Mounting
// needs root (CAP_SYS_ADMIN): mount() says so, and the test skips itself with the reason.

#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

namespace xcsfarm::testing {

class Tmpfs {
 public:
  explicit Tmpfs(std::string dir) : dir_(std::move(dir)) {
    std::filesystem::create_directories(dir_);
  }
  Tmpfs(const Tmpfs&) = delete;
  Tmpfs& operator=(const Tmpfs&) = delete;
  ~Tmpfs() { unmount(); }
  // Mounts (or, mounted, remounts) with `size` ("900k"); false and `error` when refused.
  bool mount(const std::string& size, std::string* error) {
    const std::string options = "size=" + size;
    const unsigned long flags = mounted_ ? MS_REMOUNT : 0;
    if (::mount("tmpfs", dir_.c_str(), "tmpfs", flags, options.c_str()) != 0) {
      *error = std::strerror(errno);
      return false;
    }
    mounted_ = true;
    return true;
  }
  void unmount() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    mounted_ = false;
  }

 private:
  std::string dir_;
  bool mounted_ = false;
};

}  // namespace xcsfarm::testing
