// `mergemu run` attaching (sumo.attach) to peers that are not SUMO, and signals during the attach:
// exit 3 and one line saying what was found; SIGINT or SIGTERM end the attach within a second.
// The peers are a real HTTP server (python3 -m http.server) and plain sockets; each test bounds
// its own waits (kExitTimeout) so a hang fails instead of blocking the suite.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr int kExitFailure = 1;
constexpr int kExitSumoLost = 3;
constexpr auto kExitTimeout = std::chrono::seconds(30);
// How soon a signal must end the attach, and the slack a loaded 2-core machine gets on top.
constexpr double kSignalBoundS = 1.0;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// A TCP socket listening on 127.0.0.1 that never accepts or answers (the kernel completes the
// connection from its backlog): a silent peer.
struct SilentListener {
  SilentListener() {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address);
    ::listen(fd, 4);
    socklen_t length = sizeof address;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
    port = ntohs(address.sin_port);
  }
  ~SilentListener() { ::close(fd); }
  int fd{-1};
  int port{0};
};

// A port nobody listens on: bound, then closed.
int ClosedPort() {
  SilentListener once;
  return once.port;
}

class AttachTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // The config names the Bronx scenario; the daemon finds it where the build made it.
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu_attach_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    fs::remove_all(dir_);
  }

  std::string Config(int port, int retries, double interval_s, double handshake_s) const {
    const std::string file = (dir_ / "attach.json").string();
    std::ofstream(file)
        << R"({"sumo": {"attach": true, "attach_to": {"host": "127.0.0.1", "port": )" << port
        << R"(, "retries": )" << retries << R"(, "retry_interval_s": )" << interval_s
        << R"(, "handshake_timeout_s": )" << handshake_s << "}}}";
    return file;
  }
  fs::path Out() const { return dir_ / "out"; }

  // The real executable as a child (signals reach it alone), stderr to a file.
  void Start(const std::string& config) {
    pid_ = ::fork();
    ASSERT_GE(pid_, 0);
    if (pid_ == 0) {
      const int err = ::open((dir_ / "stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(err, 2);
      ::execl(MERGEMU_BINARY, MERGEMU_BINARY, "run", "--config", config.c_str(), "--policy",
              "fixed", "--quiet", "--out", Out().c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  int WaitForExit() {
    const auto deadline = Clock::now() + kExitTimeout;
    int status = 0;
    while (Clock::now() < deadline) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ADD_FAILURE() << "the daemon did not exit";
    return -1;
  }
  std::string Err() const {
    std::ifstream in(dir_ / "stderr.txt");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
  // Signals the child once it runs (its handlers are installed before the attach starts).
  // Whether the child has a handler for `number` (SigCgt in /proc/PID/status).
  bool Catches(int number) const {
    std::ifstream status("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("SigCgt:", 0) == 0) {
        return (std::stoull(line.substr(7), nullptr, 16) >> (number - 1)) & 1U;
      }
    }
    return false;
  }
  double SignalAndTimeExit(int number, int* code) {
    const auto ready_by = Clock::now() + kExitTimeout;
    while (!Catches(number) && Clock::now() < ready_by) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // Into the attach.
    const auto start = Clock::now();
    ::kill(pid_, number);
    *code = WaitForExit();
    return SecondsSince(start);
  }

  fs::path dir_;
  pid_t pid_{-1};
};

void ExpectOneLine(const std::string& err, const std::string& found) {
  EXPECT_NE(err.find(found), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST_F(AttachTest, AnHttpServerIsNotSumoExit3) {
  std::string message;
  const int port = ClosedPort();
  const pid_t server = ::fork();
  ASSERT_GE(server, 0);
  if (server == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execlp("python3", "python3", "-m", "http.server", "--bind", "127.0.0.1",
             std::to_string(port).c_str(), "--directory", dir_.c_str(),
             static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Its start is the retries' job: up to 200 attempts 50 ms apart.
  const testing::Outcome o =
      testing::RunWith({"run", "--config", Config(port, 200, 0.05, 5.0), "--policy", "fixed",
                        "--quiet", "--out", Out().string()});
  ::kill(server, SIGKILL);
  ::waitpid(server, nullptr, 0);
  EXPECT_EQ(o.code, kExitSumoLost) << o.err;
  ExpectOneLine(o.err, "answered the TraCI version request with a message length of");
  EXPECT_NE(o.err.find("not a TraCI answer; it began \"<!DOCTYPE HTML>"), std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(Out() / "summary.json"));
}

TEST_F(AttachTest, ASilentPeerIsNotSumoExit3) {
  SilentListener silent;
  const auto start = Clock::now();
  const testing::Outcome o =
      testing::RunWith({"run", "--config", Config(silent.port, 0, 0.1, 0.5), "--policy", "fixed",
                        "--quiet", "--out", Out().string()});
  EXPECT_LE(SecondsSince(start), 0.5 + 5.0);
  EXPECT_EQ(o.code, kExitSumoLost) << o.err;
  ExpectOneLine(o.err, "sent nothing of the length of the TraCI version request within 0.5 s");
}

TEST_F(AttachTest, FourZeroBytesAreNotSumoExit3) {
  SilentListener listener;
  std::thread peer([&] {
    const int fd = ::accept(listener.fd, nullptr, nullptr);
    if (fd < 0) return;
    char request[10];
    (void)::recv(fd, request, sizeof request, MSG_WAITALL);
    const char zeros[4] = {0, 0, 0, 0};
    (void)::send(fd, zeros, sizeof zeros, MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ::close(fd);
  });
  const testing::Outcome o =
      testing::RunWith({"run", "--config", Config(listener.port, 0, 0.1, 5.0), "--policy", "fixed",
                        "--quiet", "--out", Out().string()});
  peer.join();
  EXPECT_EQ(o.code, kExitSumoLost) << o.err;
  ExpectOneLine(o.err, "with a message length of 0 (TraCI expects more than 4");
}

// The line names the signal and the peer once: "stopped by SIGTERM while attaching to sumo at
// 127.0.0.1:PORT; nothing written" (not "stopped by SIGTERM, stopped while attaching ...").
TEST_F(AttachTest, SigtermEndsTheRetriesWithinASecond) {
  const int port = ClosedPort();
  Start(Config(port, 10000, 1.0, 5.0));
  int code = 0;
  const double took_s = SignalAndTimeExit(SIGTERM, &code);
  EXPECT_LE(took_s, kSignalBoundS);
  EXPECT_EQ(code, kExitFailure) << Err();
  EXPECT_EQ(Err(), "mergemu run: stopped by SIGTERM while attaching to sumo at 127.0.0.1:" +
                       std::to_string(port) + "; nothing written\n");
  EXPECT_FALSE(fs::exists(Out()));
}

TEST_F(AttachTest, SighupEndsTheRetriesLikeSigterm) {
  const int port = ClosedPort();
  Start(Config(port, 10000, 1.0, 5.0));
  int code = 0;
  const double took_s = SignalAndTimeExit(SIGHUP, &code);
  EXPECT_LE(took_s, kSignalBoundS);
  EXPECT_EQ(code, kExitFailure) << Err();
  EXPECT_EQ(Err(), "mergemu run: stopped by SIGHUP while attaching to sumo at 127.0.0.1:" +
                       std::to_string(port) + "; nothing written\n");
}

TEST_F(AttachTest, SigintEndsTheWaitForASilentPeerWithinASecond) {
  SilentListener silent;
  Start(Config(silent.port, 0, 0.1, 60.0));
  int code = 0;
  const double took_s = SignalAndTimeExit(SIGINT, &code);
  EXPECT_LE(took_s, kSignalBoundS);
  EXPECT_EQ(code, kExitFailure) << Err();
  EXPECT_EQ(Err(), "mergemu run: stopped by SIGINT while attaching to sumo at 127.0.0.1:" +
                       std::to_string(silent.port) + "; nothing written\n");
}

}  // namespace
}  // namespace mergemu::cli
