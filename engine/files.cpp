#include "engine/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "engine/write_faults.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& what, const std::string& path, int error) {
  throw std::runtime_error("cannot " + what + " " + path + ": " + std::strerror(error));
}

// Closes a descriptor on scope exit.
struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

void fsync_directory(const fs::path& dir) {
  Fd d{::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)};
  // Some filesystems refuse fsync on directories; the rename is then as durable as they allow.
  if (d.fd >= 0) ::fsync(d.fd);
}

void rename_into_place(const std::string& from, const std::string& to) {
  const write_faults::Fault fault = write_faults::next();
  if (fault == write_faults::Fault::kError || ::rename(from.c_str(), to.c_str()) != 0) {
    const int error = fault == write_faults::Fault::kError ? ENOSPC : errno;
    ::unlink(from.c_str());
    fail("rename " + from + " to", to, error);
  }
  fsync_directory(fs::path(to).parent_path());
}

void create_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec)
    throw std::runtime_error("cannot create directory " + parent.string() + ": " + ec.message());
}

// The system's result of a write call, or -1 with errno ENOSPC when the seam injects a failure
// (a lost write reports success without writing).
ssize_t write_some(int fd, const char* p, std::size_t n) {
  switch (write_faults::next()) {
    case write_faults::Fault::kError:
      errno = ENOSPC;
      return -1;
    case write_faults::Fault::kLost:
      return static_cast<ssize_t>(n);
    case write_faults::Fault::kNone:
      break;
  }
  return ::write(fd, p, n);
}

// `call`'s result, or -1 with errno ENOSPC when the seam injects a failure.
template <typename Call>
int faulty(Call call) {
  if (write_faults::next() == write_faults::Fault::kError) {
    errno = ENOSPC;
    return -1;
  }
  return call();
}

// Writes `bytes` to a new file `path` (replacing one there), syncs and closes it, all checked.
void write_whole_file(const std::string& path, std::string_view bytes) {
  const int fd =
      faulty([&] { return ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644); });
  if (fd < 0) fail("create", path, errno);
  const auto fail_closing = [&](const std::string& what, int error) {
    ::close(fd);
    fail(what, path, error);
  };
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = write_some(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail_closing("write", n < 0 ? errno : EIO);
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (faulty([&] { return ::fsync(fd); }) != 0) fail_closing("fsync", errno);
  // close() reports write-back errors of network file systems.
  if (faulty([&] { return ::close(fd); }) != 0) fail("close", path, errno);
}

}  // namespace

void write_file_atomically(const std::string& given, std::string_view bytes,
                           const std::function<void(const std::string&)>& check) {
  std::string path = given;
  if (std::error_code ec; fs::is_symlink(given, ec)) {
    path = fs::weakly_canonical(given, ec).string();
    if (ec)
      throw std::runtime_error("cannot follow the symbolic link " + given + ": " + ec.message());
  }
  create_parent(path);
  const std::string temp = path + ".tmp";
  try {
    write_whole_file(temp, bytes);
    if (read_file(temp) != bytes) {
      throw std::runtime_error("cannot write " + temp +
                               ": it reads back differently from what was written (disk full or "
                               "failing?)");
    }
    if (check) check(temp);
  } catch (...) {
    ::unlink(temp.c_str());
    throw;
  }
  rename_into_place(temp, path);
}

void rename_file(const std::string& from, const std::string& to) {
  if (::rename(from.c_str(), to.c_str()) != 0) fail("rename " + from + " to", to, errno);
  fsync_directory(fs::path(to).parent_path());
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + path);
  return text.str();
}

std::string host_name() {
  char name[256] = {};
  if (::gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

FileLock::FileLock(FileLock&& other) noexcept : fd_(other.fd_) {
  other.fd_ = -1;
}

FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the description releases its lock
}

namespace {

struct flock whole_file(short type) {
  struct flock l {};
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = 0;
  l.l_len = 0;
  l.l_pid = 0;  // required 0 for OFD locks
  return l;
}

int open_lock_file(const std::string& path) {
  create_parent(path);
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) fail("open lock file", path, errno);
  return fd;
}

LockHolder read_holder(const std::string& path) {
  LockHolder h;
  std::ifstream in(path);
  in >> h.pid >> h.host;
  return h;
}

}  // namespace

bool FileLock::write_text(const std::string& note) const {
  const std::string text = std::to_string(::getpid()) + " " + host_name() + "\n" + note;
  errno = 0;
  if (::ftruncate(fd_, 0) != 0) return false;
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n =
        ::pwrite(fd_, text.data() + written, text.size() - written, static_cast<off_t>(written));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    written += static_cast<std::size_t>(n);
  }
  return true;
}

void FileLock::record(const std::string& note, const std::string& path) const {
  if (!write_text(note)) fail("write", path, errno == 0 ? EIO : errno);
  if (::fsync(fd_) != 0) fail("fsync", path, errno);
}

std::optional<FileLock> FileLock::try_acquire(const std::string& path, LockHolder* holder) {
  FileLock lock(open_lock_file(path));
  struct flock l = whole_file(F_WRLCK);
  if (::fcntl(lock.fd_, F_OFD_SETLK, &l) != 0) {
    if (errno != EAGAIN && errno != EACCES) fail("lock", path, errno);
    if (holder != nullptr) *holder = read_holder(path);
    return std::nullopt;
  }
  lock.record_holder();
  return lock;
}

FileLock FileLock::acquire(const std::string& path) {
  FileLock lock(open_lock_file(path));
  struct flock l = whole_file(F_WRLCK);
  while (::fcntl(lock.fd_, F_OFD_SETLKW, &l) != 0) {
    if (errno != EINTR) fail("lock", path, errno);
  }
  lock.record_holder();
  return lock;
}

std::optional<LockHolder> FileLock::holder(const std::string& path) {
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) return std::nullopt;
  struct flock l = whole_file(F_WRLCK);
  if (::fcntl(f.fd, F_OFD_GETLK, &l) != 0) fail("query the lock on", path, errno);
  if (l.l_type == F_UNLCK) return std::nullopt;
  return read_holder(path);
}

}  // namespace xcsfarm::engine
