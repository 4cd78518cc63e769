// A launched `sumo` child process and the local port it listens on (POSIX; no SUMO headers).
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

#include "mergemu/sumo/simulation.hpp"

namespace mergemu::sumo::detail {

// A port that was free on 127.0.0.1 a moment ago (bound to port 0, then released). Another
// process may still take it before sumo binds it; the launch then fails and says so.
[[nodiscard]] int FindFreePort(std::string* message);

// True when some socket listens on the TCP port (read from /proc/net/tcp and tcp6), so that a
// connect() will reach it without a probe connection, which sumo would take for its client.
[[nodiscard]] bool PortIsListening(int port);

// Resolves a program name on PATH the way execvp does; empty when nothing executable matches.
[[nodiscard]] std::string FindOnPath(const std::string& program);
// The program a launch runs, as found on PATH (the configured name when nothing matches), for
// messages: "sumo-gui exited with code 1", not "sumo" whatever was configured.
[[nodiscard]] std::string LaunchedBinary(const LaunchOptions& options);

class ChildProcess {
 public:
  ChildProcess() = default;
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Starts argv[0] (resolved on PATH) with stdin from /dev/null and stdout and stderr appended
  // to `output_file` ("" discards them).
  [[nodiscard]] bool Start(const std::vector<std::string>& argv, const std::string& output_file,
                           std::string* message);
  // True while the child runs; reaps it when it has exited.
  [[nodiscard]] bool Running();
  // Waits up to timeout_s for the child to exit, then kills it. Returns the exit description.
  std::string WaitOrKill(double timeout_s);
  // "exited with code 0", "killed by signal 9", or "running".
  [[nodiscard]] std::string Describe() const;
  [[nodiscard]] bool ExitedCleanly() const { return exited_ && exit_code_ == 0; }
  [[nodiscard]] pid_t pid() const { return pid_; }

 private:
  void Reap(int wait_status);

  pid_t pid_{-1};
  bool exited_{false};
  int exit_code_{-1};
  int signal_{0};
};

// A temporary file without a name: made in the system's temporary directory (TMPDIR) and
// unlinked at once, so that nothing is left behind however the daemon ends (SIGKILL included).
// It is opened again, and read, through path() = /proc/self/fd/N while this object lives.
class UnnamedFile {
 public:
  UnnamedFile() = default;
  ~UnnamedFile();
  UnnamedFile(const UnnamedFile&) = delete;
  UnnamedFile& operator=(const UnnamedFile&) = delete;
  // False (with the system's reason in *message) when no file could be made.
  [[nodiscard]] bool Create(std::string* message);
  [[nodiscard]] bool open() const { return fd_ >= 0; }
  [[nodiscard]] std::string path() const;

 private:
  int fd_{-1};
};

// The last `lines` non-empty lines of a file joined by " | ", for a launch that failed.
[[nodiscard]] std::string Tail(const std::string& file, std::size_t lines);

// Starts `sumo` as a child listening on a free local port (SumoArguments with --remote-port) and
// waits until the port listens, at most options.connect_timeout_s. Its output goes to
// options.output_file, or to *log (an UnnamedFile the caller keeps while sumo runs) so that a
// failed launch can quote sumo's last lines. *output names the file used.
// Waiting for the listening socket instead of letting a client retry saves libtraci's fixed 1 s
// sleep; a probe connection would be taken by sumo for its client.
[[nodiscard]] Status StartSumoChild(const LaunchOptions& options, ChildProcess* child, int* port,
                                    std::string* output, UnnamedFile* log);

}  // namespace mergemu::sumo::detail
