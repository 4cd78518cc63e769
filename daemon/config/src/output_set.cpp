#include "mergemu/config/output_set.hpp"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;

std::string Reason(int error) { return std::strerror(error); }

// The folder as one absolute spelling (symlinks of its existing part resolved), without a
// trailing separator, so two spellings of one folder share one lock.
fs::path Normal(const fs::path& dir) {
  std::error_code ignored;
  fs::path p = fs::weakly_canonical(fs::absolute(dir), ignored);
  if (p.empty()) p = fs::absolute(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p;
}

// fsync of a folder, so the names renamed into it are on disk too.
void SyncFolder(const fs::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

// The pid written in an open lock file, or "an unknown pid" (between its lock and its write).
std::string HolderOf(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid = n > 0 ? std::string(text, static_cast<std::size_t>(n)) : "";
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos
             ? "a process whose pid is not yet written"
             : "pid " + pid;
}

// The first entry of `dir` that is not a regular file (a folder would be lost with the swap),
// or "" when there is none.
std::string FirstNonFile(const fs::path& dir) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    if (!entry.is_regular_file(error)) return entry.path().filename().string();
  }
  return "";
}

}  // namespace

OutputLock::OutputLock(const fs::path& dir) {
  const fs::path target = Normal(dir);
  file_ = target.parent_path() / (target.filename().string() + ".lock");
  // `--out results/a/b` with no `results` yet: the folders above are made, as the run's own
  // folder is; a failure shows in the open below with the system's reason.
  std::error_code ignored;
  fs::create_directories(target.parent_path(), ignored);
  for (;;) {
    fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      const std::string reason = Reason(errno);
      throw OutputError(
          OutputError::Kind::kCannotCreate, reason,
          "cannot lock " + dir.string() + " (opening " + file_.string() + ": " + reason + ")");
    }
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      const std::string holder = HolderOf(fd_);
      ::close(fd_);
      fd_ = -1;
      if (error == EWOULDBLOCK) {
        const std::string reason = holder + " holds " + file_.string();
        throw OutputError(OutputError::Kind::kInUse, reason,
                          dir.string() + " is in use by another mergemu run (" + reason + ")");
      }
      throw OutputError(OutputError::Kind::kCannotCreate, Reason(error),
                        "cannot lock " + file_.string() + " (" + Reason(error) + ")");
    }
    // The holder before us may have removed the file between our open and our lock: the lock
    // counts only on the file that is still there under the name.
    struct stat held {
    }, named{};
    if (::fstat(fd_, &held) == 0 && ::stat(file_.c_str(), &named) == 0 &&
        held.st_dev == named.st_dev && held.st_ino == named.st_ino) {
      break;
    }
    ::close(fd_);
    fd_ = -1;
  }
  guard_ = std::make_unique<TemporaryGuard>(file_.c_str(), TemporaryGuard::Kind::kFile);
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // The lock holds without the pid; a competitor is told the pid is not known.
  }
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  guard_.reset();
  ::unlink(file_.c_str());
  ::close(fd_);
}

OutputSet::OutputSet(fs::path dir, std::vector<std::string> outputs)
    : dir_(std::move(dir)), outputs_(std::move(outputs)) {
  const fs::path target = Normal(dir_);
  const std::string name = target.filename().string();
  std::error_code error;
  if (fs::exists(target, error) && !fs::is_directory(target, error)) {
    throw OutputError(OutputError::Kind::kInTheWay, "a file is in the way",
                      dir_.string() + ": a file is in the way");
  }
  if (fs::is_directory(target, error)) {
    if (const std::string other = FirstNonFile(target); !other.empty()) {
      const std::string reason =
          "it holds \"" + other + "\", which is not a file; a run replaces its folder whole";
      throw OutputError(OutputError::Kind::kForeign, reason, dir_.string() + ": " + reason);
    }
  }
  fs::create_directories(target.parent_path(), error);
  if (error) {
    throw OutputError(
        OutputError::Kind::kCannotCreate, error.message(),
        "cannot create " + target.parent_path().string() + " (" + error.message() + ")");
  }
  // Under the caller's lock no other run writes here: staging folders left are stale.
  const std::string prefix = "." + name + ".partial-";
  for (const auto& entry : fs::directory_iterator(target.parent_path(), error)) {
    if (entry.path().filename().string().rfind(prefix, 0) == 0) fs::remove_all(entry, error);
  }
  staging_ = target.parent_path() / (prefix + std::to_string(::getpid()));
  if (!fs::create_directory(staging_, error) || error) {
    const std::string reason = error ? error.message() : "it exists";
    throw OutputError(OutputError::Kind::kCannotCreate, reason,
                      "cannot create " + staging_.string() + " (" + reason + ")");
  }
  guard_ = std::make_unique<TemporaryGuard>(staging_.c_str(), TemporaryGuard::Kind::kFolder);
}

OutputSet::~OutputSet() {
  if (committed_) return;
  std::error_code ignored;
  fs::remove_all(staging_, ignored);
}

void OutputSet::CarryOver(const fs::path& target) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(target, error)) {
    const std::string name = entry.path().filename().string();
    const bool output = std::find(outputs_.begin(), outputs_.end(), name) != outputs_.end();
    if (output || fs::exists(staging_ / name) || !entry.is_regular_file(error)) continue;
    // A hard link, not a copy: a process still writing the file (a run's stderr) goes on
    // writing into the one that survives. A copy where links are not possible.
    if (::link(entry.path().c_str(), (staging_ / name).c_str()) != 0) {
      std::error_code copy_error;
      fs::copy_file(entry.path(), staging_ / name, copy_error);
      if (copy_error) {
        throw OutputError(OutputError::Kind::kCommit, copy_error.message(),
                          "cannot commit the outputs to " + dir_.string() + " (keeping " + name +
                              ": " + copy_error.message() + "); " + dir_.string() +
                              " is left as it was");
      }
    }
  }
}

void OutputSet::Commit() {
  const fs::path target = Normal(dir_);
  CarryOver(target);
  SyncFolder(staging_);
  const auto fail = [&](int error) {
    throw OutputError(OutputError::Kind::kCommit, Reason(error),
                      "cannot commit the outputs to " + dir_.string() + " (renaming " +
                          staging_.string() + ": " + Reason(error) + "); " + dir_.string() +
                          " is left as it was");
  };
  std::error_code error;
  if (!fs::exists(target, error)) {
    if (::rename(staging_.c_str(), target.c_str()) != 0) fail(errno);
  } else if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) !=
             0) {
    if (errno != EINVAL && errno != ENOSYS) fail(errno);
    // A file system without the atomic exchange: the previous set is moved aside first, and
    // moved back when the second rename fails.
    const fs::path aside = staging_.string() + ".previous";
    if (::rename(target.c_str(), aside.c_str()) != 0) fail(errno);
    if (::rename(staging_.c_str(), target.c_str()) != 0) {
      const int second = errno;
      (void)::rename(aside.c_str(), target.c_str());
      fail(second);
    }
    fs::remove_all(aside, error);
  }
  // The staging name now holds the previous set (after the exchange), or nothing.
  committed_ = true;
  SyncFolder(target.parent_path());
  fs::remove_all(staging_, error);
  guard_.reset();
}

}  // namespace mergemu::config
