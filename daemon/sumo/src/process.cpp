#include "process.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

extern char** environ;

namespace mergemu::sumo::detail {
namespace {

// /proc/net/tcp lines: "sl local_address rem_address st ...", addresses as HEXIP:HEXPORT,
// st 0A is LISTEN.
bool ListeningIn(const char* table, int port) {
  std::ifstream in(table);
  std::string line;
  std::getline(in, line);  // Header.
  while (std::getline(in, line)) {
    std::istringstream fields(line);
    std::string slot, local, remote, state;
    if (!(fields >> slot >> local >> remote >> state)) continue;
    const auto colon = local.rfind(':');
    if (colon == std::string::npos) continue;
    const long local_port = std::strtol(local.c_str() + colon + 1, nullptr, 16);
    if (local_port == port && state == "0A") return true;
  }
  return false;
}

}  // namespace

int FindFreePort(std::string* message) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) {
    *message = std::string("socket(): ") + std::strerror(errno);
    return -1;
  }
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t size = sizeof(address);
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &size) == 0) {
    port = ntohs(address.sin_port);
  } else {
    *message = std::string("bind(127.0.0.1:0): ") + std::strerror(errno);
  }
  ::close(fd);
  return port;
}

bool PortIsListening(int port) {
  return ListeningIn("/proc/net/tcp", port) || ListeningIn("/proc/net/tcp6", port);
}

std::string FindOnPath(const std::string& program) {
  auto executable = [](const std::string& path) {
    struct stat info {};
    return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode) &&
           ::access(path.c_str(), X_OK) == 0;
  };
  if (program.find('/') != std::string::npos) return executable(program) ? program : "";
  const char* path = std::getenv("PATH");
  std::istringstream dirs(path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + program;
    if (executable(candidate)) return candidate;
  }
  return "";
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && !exited_) WaitOrKill(0.0);
}

bool ChildProcess::Start(const std::vector<std::string>& argv, const std::string& output_file,
                         std::string* message) {
  const std::string binary = FindOnPath(argv.at(0));
  if (binary.empty()) {
    *message = "'" + argv.at(0) + "' not found on PATH (install Debian's sumo package)";
    return false;
  }
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);

  // Opened before the fork, so that a failure is reported here and the child only dup2()s and
  // execs (nothing but async-signal-safe calls between fork and exec).
  const std::string out = output_file.empty() ? std::string("/dev/null") : output_file;
  const int in_fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  const int out_fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (in_fd < 0 || out_fd < 0) {
    *message =
        "cannot open " + std::string(in_fd < 0 ? "/dev/null" : out) + ": " + std::strerror(errno);
    if (in_fd >= 0) ::close(in_fd);
    if (out_fd >= 0) ::close(out_fd);
    return false;
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    // Its own process group: a terminal's Ctrl-C reaches the daemon only, which stops in order
    // and closes SUMO itself. PDEATHSIG: SUMO dies with the daemon even when the daemon is
    // killed outright (SIGKILL, a second signal), instead of waiting on a dead socket.
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    if (::dup2(in_fd, STDIN_FILENO) < 0 || ::dup2(out_fd, STDOUT_FILENO) < 0 ||
        ::dup2(out_fd, STDERR_FILENO) < 0) {
      ::_exit(127);
    }
    ::execve(binary.c_str(), args.data(), environ);
    ::_exit(127);
  }
  const int fork_error = errno;
  ::close(in_fd);
  ::close(out_fd);
  if (pid < 0) {
    pid_ = -1;
    *message = "fork(" + binary + "): " + std::strerror(fork_error);
    return false;
  }
  pid_ = pid;
  exited_ = false;
  return true;
}

void ChildProcess::Reap(int wait_status) {
  exited_ = true;
  if (WIFEXITED(wait_status)) {
    exit_code_ = WEXITSTATUS(wait_status);
  } else if (WIFSIGNALED(wait_status)) {
    signal_ = WTERMSIG(wait_status);
  }
}

bool ChildProcess::Running() {
  if (pid_ <= 0 || exited_) return false;
  int wait_status = 0;
  const pid_t r = ::waitpid(pid_, &wait_status, WNOHANG);
  if (r == pid_) {
    Reap(wait_status);
    return false;
  }
  return r == 0;
}

std::string ChildProcess::WaitOrKill(double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (Running() && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (Running()) {
    ::kill(pid_, SIGKILL);
    int wait_status = 0;
    if (::waitpid(pid_, &wait_status, 0) == pid_) Reap(wait_status);
  }
  return Describe();
}

std::string Tail(const std::string& file, std::size_t lines) {
  std::ifstream in(file);
  std::vector<std::string> last;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    last.push_back(line);
    if (last.size() > lines) last.erase(last.begin());
  }
  std::string text;
  for (const std::string& l : last) text += (text.empty() ? "" : " | ") + l;
  return text;
}

std::string LaunchedBinary(const LaunchOptions& options) {
  const std::string found = FindOnPath(options.binary);
  return found.empty() ? options.binary : found;
}

UnnamedFile::~UnnamedFile() {
  if (fd_ >= 0) ::close(fd_);
}

bool UnnamedFile::Create(std::string* message) {
  std::error_code error;
  const std::filesystem::path dir = std::filesystem::temp_directory_path(error);
  std::string name =
      ((error ? std::filesystem::path("/tmp") : dir) / "mergemu-sumo-XXXXXX").string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    *message = "cannot make a temporary file in " + name + ": " + std::strerror(errno);
    return false;
  }
  // The name goes at once: the descriptor keeps the file, and a daemon killed outright (which
  // cannot remove anything) leaves no stale log of sumo's behind.
  ::unlink(name.c_str());
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
  return true;
}

std::string UnnamedFile::path() const {
  return fd_ >= 0 ? "/proc/self/fd/" + std::to_string(fd_) : std::string();
}

Status StartSumoChild(const LaunchOptions& options, ChildProcess* child, int* port,
                      std::string* output, UnnamedFile* log) {
  std::string message;
  *port = FindFreePort(&message);
  if (*port < 0) return {StatusCode::kLaunchFailed, message};
  *output = options.output_file;
  // Without a log of its own, sumo's output goes to a file without a name (UnnamedFile); a
  // launch that cannot make one goes on with the output discarded.
  if (output->empty() && log->Create(&message)) *output = log->path();
  if (!child->Start(SumoArguments(options, *port), *output, &message)) {
    return {StatusCode::kLaunchFailed, message};
  }
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(options.connect_timeout_s);
  while (!PortIsListening(*port)) {
    if (!child->Running() || Clock::now() > deadline) {
      const std::string how = child->Running()
                                  ? "did not listen on port " + std::to_string(*port) + " in time"
                                  : child->Describe();
      child->WaitOrKill(0.0);
      return {StatusCode::kLaunchFailed, LaunchedBinary(options) + " -c " + options.config_file +
                                             " " + how + ": " + Tail(*output, 3)};
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return {};
}

std::string ChildProcess::Describe() const {
  if (pid_ <= 0) return "not started";
  if (!exited_) return "running";
  if (signal_ != 0) return "killed by signal " + std::to_string(signal_);
  return "exited with code " + std::to_string(exit_code_);
}

}  // namespace mergemu::sumo::detail
