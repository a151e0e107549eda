#include "engine/files.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

void fsync_file(const std::string& path) {
  Fd f{::open(path.c_str(), O_RDONLY | O_CLOEXEC)};
  if (f.fd < 0) fail("open", path, errno);
  if (::fsync(f.fd) != 0) fail("fsync", path, errno);
}

void rename_into_place(const std::string& from, const std::string& to) {
  if (::rename(from.c_str(), to.c_str()) != 0) {
    const int error = errno;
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

}  // namespace

void write_file_atomically(const std::string& path, const std::string& bytes) {
  create_parent(path);
  const std::string temp = path + ".tmp";
  {
    Fd f{::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)};
    if (f.fd < 0) fail("create", temp, errno);
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      const ssize_t n = ::write(f.fd, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int error = n < 0 ? errno : EIO;
        ::unlink(temp.c_str());
        fail("write", temp, error);
      }
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    if (::fsync(f.fd) != 0) {
      const int error = errno;
      ::unlink(temp.c_str());
      fail("fsync", temp, error);
    }
  }
  rename_into_place(temp, path);
}

void commit_file(const std::string& from, const std::string& to) {
  fsync_file(from);
  rename_into_place(from, to);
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

std::size_t open_file_limit() {
  struct rlimit limit {};
  if (::getrlimit(RLIMIT_NOFILE, &limit) != 0) return 1024;
  if (limit.rlim_cur != RLIM_INFINITY &&
      (limit.rlim_max == RLIM_INFINITY || limit.rlim_max > limit.rlim_cur)) {
    struct rlimit raised = limit;
    raised.rlim_cur = limit.rlim_max;
    if (::setrlimit(RLIMIT_NOFILE, &raised) == 0) limit = raised;
  }
  if (limit.rlim_cur == RLIM_INFINITY) return static_cast<std::size_t>(-1);
  return static_cast<std::size_t>(limit.rlim_cur);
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

void FileLock::record_holder() const {
  const std::string text = std::to_string(::getpid()) + " " + host_name() + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t n = ::pwrite(fd_, text.data(), text.size(), 0);
  }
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
