#pragma once
// Small POSIX file helpers for the study directory (docs/DESIGN.md section 6): whole-file atomic
// writes (temporary file, fsync, rename, directory fsync) so that a reader never sees half a file,
// and advisory locks that die with their process.

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

namespace xcsfarm::engine {

// Writes `bytes` to `path` atomically: to `path`.tmp in the same directory, synced and closed
// (every call checked), read back and compared, then `check`ed (when given: it receives the
// temporary file's path and throws to refuse it), renamed over `path`, and the directory synced.
// Creates missing parent directories. A symbolic link at `path` is followed: the file it names is
// replaced and the link stays. Throws std::runtime_error naming the path (and the system's
// reason) on failure, leaving no temporary file behind and `path` as it was.
void write_file_atomically(const std::string& path, std::string_view bytes,
                           const std::function<void(const std::string& temp)>& check = {});

// Renames `from` to `to` (replacing `to`) and fsyncs the directory; throws std::runtime_error
// naming both when it cannot, leaving `from` as it was.
void rename_file(const std::string& from, const std::string& to);

// The whole content of `path`; throws std::runtime_error naming it when it cannot be read.
std::string read_file(const std::string& path);

// The host name of this machine ("unknown" when it cannot be read).
std::string host_name();

// Who holds a lock: the process id (as the lock file records it) and its host.
struct LockHolder {
  long pid = 0;
  std::string host;
};

// An exclusive advisory lock on a file: a Linux open-file-description lock (fcntl F_OFD_SETLK),
// released by the kernel when the holding process dies, so a lock left by a killed run is never
// stale; unlike classic POSIX record locks it is not dropped when the process closes another
// descriptor of the same file, and unlike flock it works on NFS (through the NFS lock manager).
// The lock file records the holder's pid and host, for messages.
class FileLock {
 public:
  FileLock() = default;
  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();

  // Takes the lock without waiting. On success returns the lock; when another process holds it,
  // returns nothing and fills `holder`. Throws std::runtime_error when the file cannot be opened.
  static std::optional<FileLock> try_acquire(const std::string& path, LockHolder* holder = nullptr);
  // Takes the lock, waiting for it.
  static FileLock acquire(const std::string& path);
  // The process holding the lock on `path`, if any (queries without taking it; a missing file is
  // unlocked).
  static std::optional<LockHolder> holder(const std::string& path);

  bool held() const { return fd_ >= 0; }
  // Rewrites the lock file as the holder's line followed by `note` (the file's text after its
  // first line) and fsyncs it, for readers on other machines too (the claims of a run,
  // engine/study_dir.hpp). Throws std::runtime_error naming `path` when it cannot.
  void record(const std::string& note, const std::string& path) const;

 private:
  explicit FileLock(int fd) : fd_(fd) {}
  bool write_text(const std::string& note) const;
  void record_holder() const { write_text(""); }
  int fd_ = -1;
};

}  // namespace xcsfarm::engine
