// Files that appear whole or not at all: written to a temporary name beside the target and
// renamed over it on Commit(). Destroyed without Commit(), the temporary file is removed and the
// target is left as it was; the temporary is also removed when a signal ends the process
// (temporaries.hpp).
//
// A target that exists and is not a regular file (/dev/stdout, a pipe, a FIFO) is a stream, not
// a file to replace: it is written directly and Commit() only flushes.
#pragma once

#include <memory>
#include <ostream>
#include <string>

#include "mergemu/config/temporaries.hpp"

namespace mergemu::config {

class AtomicFile {
 public:
  // Throws std::runtime_error naming the file and the system's reason when it cannot be opened.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ostream& stream() { return out_; }
  // Flushes, syncs to disk, closes and renames; throws std::runtime_error naming the file and
  // the system's reason ("No space left on device") on any failure, the target then untouched.
  void Commit();

 private:
  std::string path_;
  std::string temp_path_;  // Empty when the target is a stream written directly.
  class Buffer;            // Writes to a descriptor and keeps the first write error.
  std::unique_ptr<Buffer> buffer_;
  std::ostream out_;
  std::unique_ptr<TemporaryGuard> guard_;
  bool committed_{false};
};

// Writes `content` to `path` atomically.
void WriteFileAtomically(const std::string& path, const std::string& content);

// Flushes `file`'s data to disk (fsync); throws std::runtime_error with the system's reason.
void SyncToDisk(const std::string& file);

}  // namespace mergemu::config
