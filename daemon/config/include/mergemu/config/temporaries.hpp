// Temporaries that must not outlive the process, whatever ends it. AtomicFile registers its
// temporary file and OutputSet its staging folder here; a signal that ends the process (SIGPIPE
// when the reader of an output stream goes away, SIGHUP, SIGINT or SIGTERM outside the run
// loop's orderly stop, SIGABRT) removes them before the process dies of that signal.
//
// The removal runs inside a signal handler, so it uses only async-signal-safe calls (unlink,
// rmdir, open, getdents64, unlinkat) on paths copied into fixed buffers at registration.
#pragma once

namespace mergemu::config {

// A registered path; the destructor unregisters it (it does not remove anything itself).
class TemporaryGuard {
 public:
  enum class Kind { kFile, kFolder };  // kFolder: its files are removed, then the folder.
  TemporaryGuard(const char* path, Kind kind);
  ~TemporaryGuard();
  TemporaryGuard(const TemporaryGuard&) = delete;
  TemporaryGuard& operator=(const TemporaryGuard&) = delete;

 private:
  int slot_;  // -1: the registry was full (at most 64 at once); nothing is removed then.
};

// Removes every registered temporary now. Async-signal-safe.
void RemoveTemporaries() noexcept;

// Installs, for SIGPIPE, SIGHUP, SIGINT, SIGTERM and SIGABRT, a handler that removes the
// temporaries and then dies of the same signal (default action, so the exit status says which).
// A command that handles some of these itself (the run loop) installs its own over this one.
void InstallTemporaryCleanup();

}  // namespace mergemu::config
