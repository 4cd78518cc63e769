// `mergemu run` as a service, end to end against a real sumo: the endpoint while the loop steps
// (status, metrics, policy switches, pause, resume, stop), abuse of the endpoint, signals, a
// SUMO killed mid-run, an attach where nobody listens, and the endpoint's config errors. The
// daemon runs as a child process of the real executable (signals, and a sumo child to kill);
// runs are long in simulated time and ended by the test, so no test depends on the step rate.
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/trajectories_csv.hpp"

extern char** environ;

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr auto kStartTimeout = std::chrono::seconds(60);  // sumo start on a loaded machine.
constexpr auto kExitTimeout = std::chrono::seconds(60);
constexpr int kSocketTimeoutS = 10;

struct HttpReply {
  int status{0};  // 0: no response (connection closed or refused).
  std::string body;
};

int Connect(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  timeval tv{kSocketTimeoutS, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<std::uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

bool SendAll(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return false;
    sent += static_cast<std::size_t>(n);
  }
  return true;
}

// Reads until the server closes; parses "HTTP/1.1 NNN ..." and the body.
HttpReply ReadReply(int fd) {
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  HttpReply reply;
  if (text.rfind("HTTP/1.1 ", 0) == 0 && text.size() >= 12)
    reply.status = std::stoi(text.substr(9, 3));
  const auto end = text.find("\r\n\r\n");
  if (end != std::string::npos) reply.body = text.substr(end + 4);
  return reply;
}

// Sends `raw` as it is on a fresh connection and reads the answer.
HttpReply Raw(int port, const std::string& raw) {
  const int fd = Connect(port);
  if (fd < 0) return {};
  if (!SendAll(fd, raw)) {
    ::close(fd);
    return {};
  }
  return ReadReply(fd);
}

std::string Request(const std::string& method, const std::string& path,
                    const std::string& body = "") {
  return method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n" +
         "Content-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\n\r\n" + body;
}

HttpReply Get(int port, const std::string& path) { return Raw(port, Request("GET", path)); }
HttpReply Post(int port, const std::string& path, const std::string& body = "") {
  return Raw(port, Request("POST", path, body));
}

json Status(int port) {
  const HttpReply r = Get(port, "/status");
  EXPECT_EQ(r.status, 200) << r.body;
  return r.status == 200 ? json::parse(r.body) : json();
}

double TimeOf(int port) {
  const json s = Status(port);
  return s.is_object() ? s.at("time_s").get<double>() : -1.0;
}

// The sumo processes whose parent is `parent` (from /proc).
std::vector<pid_t> SumoChildren(pid_t parent) {
  std::vector<pid_t> out;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream stat(entry.path() / "stat");
    std::string line;
    if (!std::getline(stat, line)) continue;
    // pid (comm) state ppid ...
    const auto open = line.find('('), close = line.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    const std::string comm = line.substr(open + 1, close - open - 1);
    std::istringstream rest(line.substr(close + 2));
    char state;
    pid_t ppid;
    rest >> state >> ppid;
    if (ppid == parent && comm.rfind("sumo", 0) == 0) out.push_back(std::stoi(name));
  }
  return out;
}

// Whether `number` is pending for the whole process (ShdPnd of /proc/PID/status).
bool SignalPending(pid_t pid, int number) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("ShdPnd:", 0) == 0) {
      const unsigned long long mask = std::stoull(line.substr(7), nullptr, 16);
      return (mask >> (number - 1)) & 1ULL;
    }
  }
  return false;
}

class ServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-service-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    fs::remove_all(dir_);
  }

  std::string Config() const {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  fs::path Out() const { return dir_ / "out"; }
  std::string Err() const {
    std::ifstream in(dir_ / "stderr.txt");
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

  // Starts `mergemu run ARGS --out DIR/out` with stdout and stderr to files; with own_group,
  // as the leader of a process group of its own (as a shell starts a foreground job).
  void Start(std::vector<std::string> args, bool own_group = false) {
    args.insert(args.begin(), {MERGEMU_BINARY, "run"});
    args.insert(args.end(), {"--out", Out().string()});
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string out = (dir_ / "stdout.txt").string(), err = (dir_ / "stderr.txt").string();
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // The daemon's temporaries (sumo's log) in the test's directory: a daemon that exits at
    // once leaves them behind.
    std::vector<std::string> env_text{"TMPDIR=" + dir_.string()};
    for (char** e = environ; *e != nullptr; ++e) {
      if (std::string(*e).rfind("TMPDIR=", 0) != 0) env_text.emplace_back(*e);
    }
    std::vector<char*> env;
    for (std::string& e : env_text) env.push_back(e.data());
    env.push_back(nullptr);
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    if (own_group) {
      posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
      posix_spawnattr_setpgroup(&attributes, 0);
    }
    const int rc =
        posix_spawn(&pid_, MERGEMU_BINARY, &actions, &attributes, argv.data(), env.data());
    posix_spawnattr_destroy(&attributes);
    posix_spawn_file_actions_destroy(&actions);
    ASSERT_EQ(rc, 0) << "cannot start " << MERGEMU_BINARY;
  }

  // The port of the "listening on" line.
  int WaitForPort() {
    const std::string marker = "mergemu run: listening on http://127.0.0.1:";
    const auto deadline = Clock::now() + kStartTimeout;
    while (Clock::now() < deadline) {
      const std::string err = Err();
      if (const auto at = err.find(marker); at != std::string::npos) {
        const auto end = err.find('\n', at);
        if (end != std::string::npos) return std::stoi(err.substr(at + marker.size()));
      }
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        pid_ = -1;
        ADD_FAILURE() << "the daemon exited: " << err;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "no listening line: " << Err();
    return -1;
  }

  // Waits until the simulation clock passes `time_s` (the loop is stepping).
  void WaitForTime(int port, double time_s) {
    const auto deadline = Clock::now() + kStartTimeout;
    while (Clock::now() < deadline) {
      if (TimeOf(port) > time_s) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "the clock did not pass " << time_s << " s";
  }

  // The exit code, or 128 + the signal that ended it.
  int WaitForExit() {
    const auto deadline = Clock::now() + kExitTimeout;
    int status = 0;
    while (Clock::now() < deadline) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ADD_FAILURE() << "the daemon did not exit";
    return -1;
  }

  json Summary() const { return testing::ReadSummary(Out() / "summary.json"); }

  void ExpectKilledSumoIsOneLineAnIncompleteSummaryAndExit3(const char* backend);

  fs::path dir_;
  pid_t pid_{-1};
};

TEST_F(ServiceTest, EndpointConfigErrorsNameTheField) {
  const testing::Outcome open = testing::RunWith(
      {"run", "--config", Config(), "--listen", "0.0.0.0:0", "--out", Out().string()});
  EXPECT_EQ(open.code, kExitBadInput);
  EXPECT_NE(open.err.find("endpoint.token = \"\""), std::string::npos) << open.err;

  const testing::Outcome bad = testing::RunWith({"run", "--config", Config(), "--listen", "8080"});
  EXPECT_EQ(bad.code, kExitBadInput);
  EXPECT_NE(bad.err.find("--listen = 8080"), std::string::npos) << bad.err;

  const std::string file = (dir_ / "endpoint.json").string();
  for (const auto& [section, field] :
       {std::pair{R"({"enabled": true, "host": "10.1.2.3"})", "endpoint.token"},
        std::pair{R"({"enabled": true, "port": 70000})", "endpoint.port"},
        std::pair{R"({"enabled": "yes"})", "endpoint.enabled"},
        std::pair{R"({"max_connections": -1})", "endpoint.max_connections"},
        std::pair{R"({"listen": "127.0.0.1:0"})", "endpoint.listen"}}) {
    std::ofstream(file) << R"({"endpoint": )" << section << "}";
    const testing::Outcome o = testing::RunWith({"run", "--config", file});
    EXPECT_EQ(o.code, kExitBadInput) << section;
    EXPECT_NE(o.err.find(field), std::string::npos) << section << ": " << o.err;
  }
}

TEST_F(ServiceTest, TakenPortFailsBeforeSumoStarts) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(fd, 1), 0);
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  const std::string port = std::to_string(ntohs(address.sin_port));
  const testing::Outcome o =
      testing::RunWith({"run", "--config", Config(), "--policy", "fixed", "--listen",
                        "127.0.0.1:" + port, "--out", Out().string()});
  ::close(fd);
  EXPECT_EQ(o.code, kExitFailure);
  EXPECT_NE(o.err.find("cannot listen on 127.0.0.1:" + port), std::string::npos) << o.err;
}

TEST_F(ServiceTest, StatusPolicyPauseResumeAndStopWhileStepping) {
  Start({"--config", Config(), "--policy", "fixed", "--listen", "127.0.0.1:0", "--duration",
         "100000", "--no-trajectories", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 1.0);

  const json s = Status(port);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s.at("policy"), "fixed:0.5");
  EXPECT_FALSE(s.at("paused").get<bool>());
  EXPECT_TRUE(s.at("learned_available").get<bool>());  // The config names the weights.
  for (const char* road : {"main", "ramp", "other"}) {
    EXPECT_GE(s.at("vehicles_by_road").at(road).get<int>(), 0) << road;
  }
  EXPECT_EQ(s.at("mu_by_vehicle").size(), s.at("vehicles_by_road").at("main").get<std::size_t>());
  const HttpReply metrics = Get(port, "/metrics");
  EXPECT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.body.find("\nmergemu_simulation_time_seconds "), std::string::npos);
  EXPECT_NE(metrics.body.find("mergemu_policy_info{policy=\"fixed:0.5\"} 1"), std::string::npos);

  ASSERT_EQ(Post(port, "/policy", R"({"policy": "optimal"})").status, 200);
  ASSERT_EQ(Post(port, "/policy", R"({"policy": "learned"})").status, 200);
  ASSERT_EQ(Post(port, "/policy", R"({"policy": "fixed", "mu": 0.8})").status, 200);
  EXPECT_EQ(Status(port).at("policy"), "fixed:0.8");

  // Paused, the clock stands still; resumed, it moves on.
  ASSERT_EQ(Post(port, "/pause").status, 200);
  const json paused = Status(port);
  EXPECT_TRUE(paused.at("paused").get<bool>());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(TimeOf(port), paused.at("time_s").get<double>());
  ASSERT_EQ(Post(port, "/resume").status, 200);
  WaitForTime(port, paused.at("time_s").get<double>());

  ASSERT_EQ(Post(port, "/stop").status, 200);
  ASSERT_EQ(WaitForExit(), kExitOk) << Err();
  const json summary = Summary();
  EXPECT_FALSE(summary.at("complete").get<bool>());
  EXPECT_EQ(summary.at("stop_reason"), "stopped by POST /stop");
  EXPECT_GT(summary.at("reached_time_s").get<double>(), paused.at("time_s").get<double>());
  EXPECT_EQ(summary.at("meta").at("policy"), "fixed");
  const json& switches = summary.at("policy_switches");
  ASSERT_EQ(switches.size(), 3u) << switches.dump();
  const char* to[] = {"optimal", "learned", "fixed:0.8"};
  const char* from[] = {"fixed:0.5", "optimal", "learned"};
  double previous_s = 0.0;
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(switches[i].at("from"), from[i]);
    EXPECT_EQ(switches[i].at("to"), to[i]);
    EXPECT_GE(switches[i].at("time_s").get<double>(), previous_s);
    previous_s = switches[i].at("time_s").get<double>();
  }
  EXPECT_GE(summary.at("endpoint").at("requests").get<int>(), 10);
}

TEST_F(ServiceTest, AbuseIsAnswered4xxAndTheLoopGoesOnStepping) {
  Start({"--config", Config(), "--policy", "fixed", "--weights", (dir_ / "none.json").string(),
         "--listen", "127.0.0.1:0", "--duration", "100000", "--no-trajectories", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 0.5);
  const double before_s = TimeOf(port);

  EXPECT_EQ(Raw(port, "GARBAGE\r\n\r\n").status, 400);
  EXPECT_EQ(Raw(port, "GET /status HTTP/1.1\r\nContent-Length: x\r\n\r\n").status, 400);
  EXPECT_EQ(Post(port, "/policy", "{not json").status, 400);
  EXPECT_EQ(Post(port, "/policy", R"({"policy": "best"})").status, 422);
  EXPECT_EQ(Post(port, "/policy", R"({"policy": "fixed", "mu": 9})").status, 422);
  EXPECT_EQ(Post(port, "/policy", R"([1, 2])").status, 422);
  const HttpReply learned = Post(port, "/policy", R"({"policy": "learned"})");
  EXPECT_EQ(learned.status, 409);
  EXPECT_NE(learned.body.find("none.json"), std::string::npos) << learned.body;
  EXPECT_EQ(Post(port, "/policy", std::string(65 * 1024, ' ')).status, 413);
  EXPECT_EQ(Get(port, "/nowhere").status, 404);
  EXPECT_EQ(Raw(port, Request("DELETE", "/status")).status, 405);
  EXPECT_EQ(Get(port, "/stop").status, 405);

  // A client that connects and sends nothing, and a flood of 200 connections at once, in
  // rounds: every round's answers come from a loop that is still stepping.
  const int idle = Connect(port);
  ASSERT_GE(idle, 0);
  constexpr int kRounds = 4;
  constexpr int kConnections = 200;
  std::vector<double> round_min, round_max;
  for (int round = 0; round < kRounds; ++round) {
    std::vector<int> fds;
    for (int i = 0; i < kConnections; ++i) {
      const int fd = Connect(port);
      if (fd >= 0 && SendAll(fd, Request("GET", "/status"))) {
        fds.push_back(fd);
      } else if (fd >= 0) {
        ::close(fd);
      }
    }
    double lo = 1e300, hi = -1.0;
    int answered = 0;
    for (int fd : fds) {
      const HttpReply r = ReadReply(fd);
      if (r.status != 200) continue;  // Beyond max_connections: closed at once.
      const double t = json::parse(r.body).at("time_s").get<double>();
      lo = std::min(lo, t);
      hi = std::max(hi, t);
      ++answered;
    }
    ASSERT_GT(answered, 0) << "round " << round;
    round_min.push_back(lo);
    round_max.push_back(hi);
  }
  EXPECT_GT(round_max.back(), round_min.front());
  EXPECT_GT(TimeOf(port), before_s);
  const json after = Status(port);
  EXPECT_EQ(after.at("policy"), "fixed:0.5");  // No bad request changed anything.
  EXPECT_FALSE(after.at("learned_available").get<bool>());
  ::close(idle);

  ASSERT_EQ(Post(port, "/stop").status, 200);
  ASSERT_EQ(WaitForExit(), kExitOk) << Err();
  const json summary = Summary();
  EXPECT_GE(summary.at("endpoint").at("bad_requests").get<int>(), 3);
  EXPECT_TRUE(summary.at("policy_switches").empty());
}

TEST_F(ServiceTest, OneSignalStopsInOrderAndKeepsEveryOutput) {
  Start({"--config", Config(), "--policy", "fixed", "--listen", "127.0.0.1:0", "--duration",
         "100000", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 2.0);
  ASSERT_EQ(::kill(pid_, SIGINT), 0);
  ASSERT_EQ(WaitForExit(), kExitOk) << Err();
  const json summary = Summary();
  EXPECT_FALSE(summary.at("complete").get<bool>());
  EXPECT_EQ(summary.at("stop_reason"), "stopped by SIGINT");
  // Whole: the version and column lines, then rows (the reader refuses anything else).
  EXPECT_FALSE(config::ReadTrajectories((Out() / "trajectories.csv").string()).empty());
}

TEST_F(ServiceTest, HangupStopsInOrderAndKeepsEveryOutput) {
  // A closed terminal or SSH session: SIGHUP stops the run in order like SIGINT and SIGTERM.
  Start({"--config", Config(), "--policy", "fixed", "--listen", "127.0.0.1:0", "--duration",
         "100000", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 2.0);
  ASSERT_EQ(::kill(pid_, SIGHUP), 0);
  ASSERT_EQ(WaitForExit(), kExitOk) << Err();
  const json summary = Summary();
  EXPECT_FALSE(summary.at("complete").get<bool>());
  EXPECT_EQ(summary.at("stop_reason"), "stopped by SIGHUP");
  EXPECT_TRUE(fs::exists(Out() / "trajectories.csv"));
  // Nothing left beside the outputs: no staging folder, no lock.
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename();
    EXPECT_TRUE(name == "out" || name == "stdout.txt" || name == "stderr.txt" ||
                name.rfind("mergemu-sumo-", 0) == 0)
        << name;
  }
}

TEST_F(ServiceTest, SecondRunIntoTheSameFolderIsRefusedNamingTheHolder) {
  Start({"--config", Config(), "--policy", "fixed", "--listen", "127.0.0.1:0", "--duration",
         "100000", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  const testing::Outcome second = testing::RunWith(
      {"run", "--config", Config(), "--policy", "fixed", "--quiet", "--out", Out().string()});
  EXPECT_EQ(second.code, kExitBadInput);
  EXPECT_NE(second.err.find("run.out_dir = \"" + Out().string() +
                            "\": expected a folder no other run is writing (pid " +
                            std::to_string(pid_) + " holds "),
            std::string::npos)
      << second.err;
  // The first goes on and commits its outputs.
  WaitForTime(port, 1.0);
  EXPECT_EQ(Post(port, "/stop").status, 200);
  ASSERT_EQ(WaitForExit(), kExitOk) << Err();
  EXPECT_EQ(Summary().at("stop_reason"), "stopped by POST /stop");
}

TEST_F(ServiceTest, SecondSignalExitsAtOnceLeavingNoHalfWrittenFile) {
  Start({"--config", Config(), "--policy", "fixed", "--listen", "127.0.0.1:0", "--duration",
         "100000", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 2.0);
  ASSERT_EQ(::kill(pid_, SIGTERM), 0);
  // A signal sent while the same one is still pending merges with it (POSIX does not queue
  // standard signals): the second is sent once the first has been delivered.
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  while (SignalPending(pid_, SIGTERM) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  ASSERT_EQ(::kill(pid_, SIGTERM), 0);
  EXPECT_EQ(WaitForExit(), 128 + SIGTERM) << Err();
  // The outputs are a set: the folder is absent (the run had no earlier set) or whole, with a
  // summary that parses; no staging folder or lock is left beside it.
  if (fs::exists(Out())) {
    EXPECT_TRUE(config::ReadRunSummary((Out() / "summary.json").string()).has_value());
    std::ifstream merges(Out() / "merges.jsonl");
    for (std::string line; std::getline(merges, line);) EXPECT_TRUE(json::accept(line)) << line;
  }
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename();
    EXPECT_EQ(name.find(".out.partial-"), std::string::npos) << name;
    EXPECT_NE(name, "out.lock");
  }
}

TEST_F(ServiceTest, SumoKilledMidRunIsOneLineAnIncompleteSummaryAndExit3) {
  ExpectKilledSumoIsOneLineAnIncompleteSummaryAndExit3("libtraci");
}

TEST_F(ServiceTest, SumoKilledMidRunOnTraciBatchedIsOneLineAnIncompleteSummaryAndExit3) {
  ExpectKilledSumoIsOneLineAnIncompleteSummaryAndExit3("traci-batched");
}

void ServiceTest::ExpectKilledSumoIsOneLineAnIncompleteSummaryAndExit3(const char* backend) {
  Start({"--config", Config(), "--policy", "fixed", "--backend", backend, "--listen", "127.0.0.1:0",
         "--duration", "100000", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 3.0);
  const std::vector<pid_t> sumo = SumoChildren(pid_);
  ASSERT_EQ(sumo.size(), 1u);
  ASSERT_EQ(::kill(sumo.front(), SIGKILL), 0);
  ASSERT_EQ(WaitForExit(), 3) << Err();

  const std::string err = Err();
  std::istringstream lines(err);
  int lost_lines = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.find("SUMO was lost at t = ") != std::string::npos) ++lost_lines;
  }
  EXPECT_EQ(lost_lines, 1) << err;
  const json summary = Summary();
  EXPECT_FALSE(summary.at("complete").get<bool>());
  EXPECT_GT(summary.at("reached_time_s").get<double>(), 3.0);
  // What was written before the fault is kept, whole.
  std::ifstream csv(Out() / "trajectories.csv");
  std::string line, last;
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    last = line;
    ++rows;
  }
  EXPECT_GT(rows, 10u);
  EXPECT_EQ(std::count(last.begin(), last.end(), ','), 11) << last;
  std::ifstream merges(Out() / "merges.jsonl");
  for (std::string record; std::getline(merges, record);) {
    EXPECT_TRUE(json::accept(record)) << record;
  }
}

// Whether `pid` is gone or a zombie (dead, waiting to be reaped by whoever adopted it).
bool DeadOrZombie(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return true;
  const auto close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] == 'Z';
}

TEST_F(ServiceTest, DaemonKilledOutrightTakesItsSumoWithIt) {
  Start({"--config", Config(), "--policy", "fixed", "--backend", "libtraci", "--listen",
         "127.0.0.1:0", "--duration", "100000", "--quiet"});
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 2.0);
  const std::vector<pid_t> sumo = SumoChildren(pid_);
  ASSERT_EQ(sumo.size(), 1u);
  ASSERT_EQ(::kill(pid_, SIGKILL), 0);
  EXPECT_EQ(WaitForExit(), 128 + SIGKILL);
  const auto deadline = Clock::now() + kExitTimeout;
  while (!DeadOrZombie(sumo.front()) && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(DeadOrZombie(sumo.front())) << "sumo " << sumo.front() << " outlived the daemon";
  // sumo's captured log has no name from its start (unlinked once made): a daemon killed
  // outright, which can remove nothing, leaves nothing of it in TMPDIR (the test's folder).
  std::vector<std::string> left;
  for (const auto& entry : fs::directory_iterator(dir_)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("mergemu-sumo-", 0) == 0) left.push_back(name);
  }
  EXPECT_TRUE(left.empty()) << left.front();
}

TEST_F(ServiceTest, TerminalInterruptReachesTheDaemonOnlyAndStopsInOrder) {
  // A terminal's Ctrl-C signals the whole foreground process group. The daemon (here the
  // leader of its own group, as a shell would make it) stops in order and the stop is not
  // taken for a lost SUMO (a launched sumo runs in a group of its own).
  Start({"--config", Config(), "--policy", "fixed", "--backend", "libtraci", "--listen",
         "127.0.0.1:0", "--duration", "100000", "--quiet"},
        /*own_group=*/true);
  const int port = WaitForPort();
  ASSERT_GT(port, 0);
  WaitForTime(port, 2.0);
  ASSERT_EQ(::kill(-pid_, SIGINT), 0);
  ASSERT_EQ(WaitForExit(), kExitOk) << Err();
  EXPECT_EQ(Summary().at("stop_reason"), "stopped by SIGINT");
}

TEST_F(ServiceTest, AttachWhereNobodyListensGivesUpAfterTheRetries) {
  // A port nobody listens on: bound, then closed.
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  socklen_t length = sizeof address;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  const int port = ntohs(address.sin_port);
  ::close(fd);

  constexpr int kRetries = 3;
  constexpr double kIntervalS = 0.2;
  const std::string file = (dir_ / "attach.json").string();
  std::ofstream(file) << R"({"sumo": {"attach": true, "attach_to": {"host": "127.0.0.1", "port": )"
                      << port << R"(, "retries": )" << kRetries << R"(, "retry_interval_s": )"
                      << kIntervalS << "}}}";
  const auto start = Clock::now();
  const testing::Outcome o = testing::RunWith(
      {"run", "--config", file, "--policy", "fixed", "--quiet", "--out", Out().string()});
  const double took_s = std::chrono::duration<double>(Clock::now() - start).count();
  EXPECT_EQ(o.code, kExitFailure);
  EXPECT_NE(o.err.find("cannot connect to sumo at 127.0.0.1:" + std::to_string(port)),
            std::string::npos)
      << o.err;
  // The retries really waited: kRetries intervals between the kRetries + 1 attempts.
  EXPECT_GE(took_s, kRetries * kIntervalS);
  EXPECT_FALSE(fs::exists(Out() / "summary.json"));
}

}  // namespace
}  // namespace mergemu::cli
