// A run's outputs as one set (docs/reliability.md, "Outputs as a set").
//
// OutputLock: `<DIR>.lock` beside the output folder, held (flock) for the whole run, so a second
// daemon writing the same folder is refused at start, by name, with the holder's pid. A lock
// left by a process that died is not held and is taken over.
//
// OutputSet: the run writes every file into a staging folder beside the target,
// `<parent>/.<name>.partial-<pid>`, and Commit() makes it the target in one rename: with the
// target present, renameat2(RENAME_EXCHANGE) swaps the two folders atomically and the previous
// set is then removed, so a reader sees the whole earlier set or the whole new one, never a
// mix, and no output of the earlier run survives beside the new ones. Files in the target that
// are not outputs (a log kept beside them, as mergemu batch keeps stderr.log) are carried over:
// hard-linked into the staging folder before the swap, so they survive and what is written to
// them after the swap still lands in them. A commit that fails (a full
// disk while the files are written or synced) leaves the target untouched. The staging folder
// is removed when the set is destroyed uncommitted and when a signal ends the process
// (temporaries.hpp); stale ones of processes that died are removed by the next run (under the
// lock).
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mergemu/config/temporaries.hpp"

namespace mergemu::config {

// A failure of the set or its lock. what() names the folder and gives the reason; reason() is
// the reason alone ("No such file or directory", "pid 42 holds /runs/x.lock").
class OutputError : public std::runtime_error {
 public:
  enum class Kind {
    kInUse,         // Another process holds the lock.
    kCannotCreate,  // The lock, the parent or the staging folder cannot be created.
    kInTheWay,      // The target exists and is not a folder.
    kForeign,       // The target holds a folder: never replaced.
    kCommit,        // The final rename failed.
  };
  OutputError(Kind kind, std::string reason, const std::string& what)
      : std::runtime_error(what), kind_(kind), reason_(std::move(reason)) {}
  [[nodiscard]] Kind kind() const { return kind_; }
  [[nodiscard]] const std::string& reason() const { return reason_; }

 private:
  Kind kind_;
  std::string reason_;
};

class OutputLock {
 public:
  // Takes `<dir>.lock` (created beside `dir`, whose parent must exist). Throws OutputError
  // "DIR is in use by another mergemu (pid N holds DIR.lock)" when another process holds it.
  explicit OutputLock(const std::filesystem::path& dir);
  ~OutputLock();  // Removes the lock file and releases it.
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  int fd_{-1};
  std::unique_ptr<TemporaryGuard> guard_;  // A signal that ends the process removes the file.
};

class OutputSet {
 public:
  // Creates the staging folder (and the target's parent when missing). `outputs` are the names
  // of the files a run writes (whether or not this one writes each): those of an earlier run are
  // not carried over. Throws OutputError when it cannot, or when `dir` exists and is not a folder
  // of regular files only: a folder holding a subfolder is never replaced.
  OutputSet(std::filesystem::path dir, std::vector<std::string> outputs);
  ~OutputSet();  // Uncommitted: the staging folder and everything in it are removed.
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  [[nodiscard]] const std::filesystem::path& staging() const { return staging_; }
  // Where the file `name` of the set is written: in the staging folder.
  [[nodiscard]] std::filesystem::path Path(const std::string& name) const {
    return staging_ / name;
  }

  // Makes the staging folder the target (see above). Throws OutputError "cannot commit the
  // outputs to DIR (reason); the previous outputs there are untouched".
  void Commit();

 private:
  void CarryOver(const std::filesystem::path& target);

  std::filesystem::path dir_;
  std::filesystem::path staging_;
  std::vector<std::string> outputs_;
  std::unique_ptr<TemporaryGuard> guard_;
  bool committed_{false};
};

}  // namespace mergemu::config
