#pragma once
// Reading a user's input file whole, within a size limit: a manifest, an arm file, a trial
// configuration, XCSF options or a CSV file. A path that names a directory is refused as such, and
// nothing is read past the limit, so /dev/zero or a multi-gigabyte file by mistake is refused at
// once (a regular file by its size, anything else after limit + 1 bytes) instead of being read
// until memory runs out.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstring>
#include <string>

#include "core/errors.hpp"

namespace xcsfarm {

inline constexpr std::size_t kMiB = std::size_t{1} << 20;

// The largest JSON file read: manifests, arm files, trial configurations and XCSF options. The
// shipped ones are a few KB, the largest sweep a manifest may hold (10,000 values) well under
// 1 MiB.
inline constexpr std::size_t kMaxJsonFileBytes = 16 * kMiB;

// The largest CSV file `xcsf-arm fit` reads (millions of rows; the rows are held in memory).
inline constexpr std::size_t kMaxCsvFileBytes = 256 * kMiB;

// "16 MiB (16777216 bytes)": a size limit as messages state it.
inline std::string size_limit_text(std::size_t bytes) {
  const std::string exact = std::to_string(bytes) + " bytes";
  if (bytes % kMiB != 0) return exact;
  return std::to_string(bytes / kMiB) + " MiB (" + exact + ")";
}

// "a manifest", "an arm file".
inline std::string with_article(const std::string& noun) {
  const bool vowel = !noun.empty() && std::strchr("aeiouAEIOU", noun[0]) != nullptr;
  return (vowel ? "an " : "a ") + noun;
}

// The content of `path`. Throws InputError naming the path when it is a directory, cannot be
// opened or read, or holds more than `limit` bytes; `what` says what the file is ("manifest",
// "arm file", ...).
inline std::string read_input_file(const std::string& path, const std::string& what,
                                   std::size_t limit) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(path, "cannot open the " + what + " for reading: " + std::strerror(errno));
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  const auto too_large = [&] {
    return InputError(path, "is larger than the size limit of " + size_limit_text(limit) + " for " +
                                with_article(what));
  };
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    throw InputError(path, "cannot read the " + what + ": " + std::strerror(errno));
  }
  if (S_ISDIR(st.st_mode)) throw InputError(path, "is a directory, not " + with_article(what));
  std::size_t expected = 64 * 1024;
  if (S_ISREG(st.st_mode)) {
    if (static_cast<unsigned long long>(st.st_size) > limit) throw too_large();
    expected = static_cast<std::size_t>(st.st_size);
  }
  std::string bytes;
  // One byte beyond the limit tells a file at the limit from a larger one.
  bytes.resize(std::min(expected, limit) + 1);
  std::size_t size = 0;
  while (true) {
    if (size == bytes.size()) {
      if (size > limit) throw too_large();
      bytes.resize(std::min(2 * bytes.size(), limit + 1));
    }
    const ssize_t n = ::read(fd, bytes.data() + size, bytes.size() - size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(path, "cannot read the " + what + ": " + std::strerror(errno));
    if (n == 0) break;
    size += static_cast<std::size_t>(n);
  }
  if (size > limit) throw too_large();
  bytes.resize(size);
  return bytes;
}

}  // namespace xcsfarm
