#pragma once
// The one rule for every command's outputs (docs/RELIABILITY.md, "Outputs"), checked before any
// work starts so that a command never writes over what it reads or over a study's own files, and
// never ends a long run with its results unwritable:
//
//   OutputCheck check;
//   check.input("source", source_path);
//   check.output("--out", out_path);
//   check.output("--tasks", tasks_path);
//   check.verify();  // InputError (exit 2) naming both flags, or nothing
//
// Paths are compared resolved (symlinks and `..` followed, as the system would open them) and, for
// files that exist, by device and inode (hard links). An output is refused when it is
//   - one of the command's inputs, or another output of the same command;
//   - a file or folder of a study directory (a directory holding study.json): study.json,
//     manifest.json, run.log, study.lock, results.h5 (and their .tmp), anything under trials/,
//     runs/ or slurm/, or the study directory itself as a file output; except the study file the
//     command itself writes (allow(): merge's results.h5). New names elsewhere in a study directory
//     stay allowed;
//   - not writable: an existing directory where a file is to be written (or a file where a
//     directory is), a device or FIFO, a parent that is a file, or a folder where a probe file of
//     4 KiB cannot be created and synced (read-only, full, no permission).
// Every output is then written atomically by the command (engine/files.hpp).

#include <string>
#include <vector>

namespace xcsfarm::engine {

// The names a study directory holds at its top (engine/study_dir.hpp), and its folders.
bool is_study_directory(const std::string& dir);

// The study directory that run, resume and slurm write (`name` its flag): a directory, new or a
// study, never a file or a place inside another study's own files. Throws InputError.
void check_study_output(const std::string& name, const std::string& dir);

class OutputCheck {
 public:
  enum class Kind {
    kFile,       // a file the command writes (replacing one there)
    kDirectory,  // a folder the command writes new files into (export's CSV folder)
    kStudy,      // the study directory that run, resume and slurm write (a study itself)
  };

  // `name` is how the user gave the path: a flag ("--out") or an argument ("source").
  void input(const std::string& name, const std::string& path);
  void output(const std::string& name, const std::string& path, Kind kind = Kind::kFile);
  // A study file that the command itself writes (merge: its study's results.h5).
  void allow(const std::string& path);

  // Throws InputError listing every refused output, by its name, with the reason and, for a
  // clash, the other path's name. Creates nothing (the probe file is removed again).
  void verify() const;

 private:
  struct Named {
    std::string name;
    std::string path;
    Kind kind = Kind::kFile;
  };
  std::vector<Named> inputs_, outputs_;
  std::vector<std::string> allowed_;
};

}  // namespace xcsfarm::engine
