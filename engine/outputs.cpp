#include "engine/outputs.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string_view>

#include "core/errors.hpp"

namespace xcsfarm::engine {
namespace {

namespace fs = std::filesystem;

// The top-level files of a study directory (engine/study_dir.hpp), each also as NAME.tmp, and its
// folders, every name under which belongs to the study.
constexpr std::array<std::string_view, 5> kStudyFiles = {"study.json", "manifest.json", "run.log",
                                                         "study.lock", "results.h5"};
constexpr std::array<std::string_view, 3> kStudyFolders = {"trials", "runs", "slurm"};

// Where a path leads: resolved as the system opens it, and the file's identity when it exists.
struct Place {
  fs::path resolved;
  std::optional<struct stat> status;  // stat() of the path (symlinks followed)
};

Place place_of(const std::string& path) {
  Place p;
  std::error_code ec;
  const fs::path absolute = fs::absolute(path, ec);
  p.resolved = fs::weakly_canonical(ec ? fs::path(path) : absolute, ec);
  if (ec) p.resolved = absolute.lexically_normal();
  struct stat st {};
  if (::stat(p.resolved.c_str(), &st) == 0) p.status = st;
  return p;
}

bool same_file(const Place& a, const Place& b) {
  if (a.resolved == b.resolved) return true;
  return a.status && b.status && a.status->st_dev == b.status->st_dev &&
         a.status->st_ino == b.status->st_ino;
}

bool is_study_file_name(const std::string& name) {
  for (const std::string_view file : kStudyFiles) {
    if (name == file || name == std::string(file) + ".tmp") return true;
  }
  return false;
}

bool is_study_folder_name(const std::string& name) {
  for (const std::string_view folder : kStudyFolders) {
    if (name == folder) return true;
  }
  return false;
}

// Why `p` is one of a study directory's own files or folders, or "" when it is not.
std::string study_file_reason(const fs::path& p, OutputCheck::Kind kind) {
  if (kind == OutputCheck::Kind::kFile && is_study_directory(p.string())) {
    return "is a study directory, not a file";
  }
  for (fs::path dir = p.parent_path(); !dir.empty(); dir = dir.parent_path()) {
    if (is_study_directory(dir.string())) {
      const fs::path rel = p.lexically_relative(dir);
      const std::string first = rel.begin()->string();
      if (is_study_folder_name(first)) {
        return "is inside the " + first + "/ folder of the study in " + dir.string();
      }
      if (std::next(rel.begin()) == rel.end() && is_study_file_name(first)) {
        return "is " + first + " of the study in " + dir.string();
      }
    }
    if (dir == dir.root_path()) break;
  }
  return "";
}

// The nearest of `p` and its parent folders that exists ("." for a relative path with none).
fs::path nearest_existing(fs::path p) {
  std::error_code ec;
  while (!p.empty() && !fs::exists(p, ec)) {
    if (p == p.root_path()) break;
    p = p.parent_path();
  }
  return p.empty() ? fs::path(".") : p;
}

// "" when a 4 KiB file can be created, written, synced and removed in `dir`, else the reason.
std::string probe_reason(const fs::path& dir) {
  static int counter = 0;
  const fs::path probe =
      dir / (".xcsf-arm-probe-" + std::to_string(::getpid()) + "-" + std::to_string(++counter));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return std::strerror(errno);
  const std::string block(4096, '\0');
  std::size_t written = 0;
  int error = 0;
  while (written < block.size()) {
    const ssize_t n = ::write(fd, block.data() + written, block.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = n < 0 ? errno : EIO;
      break;
    }
    written += static_cast<std::size_t>(n);
  }
  if (error == 0 && ::fsync(fd) != 0) error = errno;
  if (::close(fd) != 0 && error == 0) error = errno;
  ::unlink(probe.c_str());
  return error == 0 ? "" : std::strerror(error);
}

// Why an output of `kind` cannot be written at `p`, or "".
std::string writability_reason(const Place& p, OutputCheck::Kind kind) {
  const bool file = kind == OutputCheck::Kind::kFile;
  if (p.status) {
    const bool directory = S_ISDIR(p.status->st_mode);
    if (file && directory) return "is a directory, not a file";
    if (!file && !directory) return "is a file, not a directory";
    if (file && !S_ISREG(p.status->st_mode)) {
      return "is not a regular file (a device, FIFO or socket), which cannot be replaced whole";
    }
  }
  if (kind == OutputCheck::Kind::kStudy) return "";  // run and resume report their own I/O
  const fs::path folder =
      nearest_existing(file || !p.status ? p.resolved.parent_path() : p.resolved);
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    return "cannot be created: " + folder.string() + " is a file, not a directory";
  }
  const std::string reason = probe_reason(folder);
  if (!reason.empty()) return "cannot be written in " + folder.string() + ": " + reason;
  return "";
}

}  // namespace

bool is_study_directory(const std::string& dir) {
  std::error_code ec;
  return fs::is_regular_file(fs::path(dir) / "study.json", ec);
}

void check_study_output(const std::string& name, const std::string& dir) {
  OutputCheck check;
  check.output(name, dir, OutputCheck::Kind::kStudy);
  check.verify();
}

void OutputCheck::input(const std::string& name, const std::string& path) {
  if (!path.empty()) inputs_.push_back({name, path, Kind::kFile});
}

void OutputCheck::output(const std::string& name, const std::string& path, Kind kind) {
  if (!path.empty()) outputs_.push_back({name, path, kind});
}

void OutputCheck::allow(const std::string& path) {
  allowed_.push_back(path);
}

void OutputCheck::verify() const {
  std::vector<InputProblem> problems;
  std::vector<Place> outputs;
  for (const Named& o : outputs_) outputs.push_back(place_of(o.path));
  for (std::size_t i = 0; i < outputs_.size(); ++i) {
    const Named& o = outputs_[i];
    const Place& p = outputs[i];
    const auto refuse = [&](const std::string& reason) {
      problems.push_back({o.name, reason + " (\"" + o.path + "\")"});
    };
    bool clash = false;
    for (const Named& in : inputs_) {
      if (!same_file(p, place_of(in.path))) continue;
      refuse("is the same file as " + in.name + ": a command never writes over what it reads");
      clash = true;
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (!same_file(p, outputs[k])) continue;
      refuse("is the same path as " + outputs_[k].name + ": each output needs its own");
      clash = true;
    }
    if (clash) continue;
    bool allowed = false;
    for (const std::string& a : allowed_) allowed = allowed || same_file(p, place_of(a));
    if (const std::string reason = study_file_reason(p.resolved, o.kind);
        !allowed && !reason.empty()) {
      refuse(reason + ": only run, resume and merge write a study's own files");
      continue;
    }
    if (const std::string reason = writability_reason(p, o.kind); !reason.empty()) refuse(reason);
  }
  if (!problems.empty()) throw InputError(std::move(problems));
}

}  // namespace xcsfarm::engine
