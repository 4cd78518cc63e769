// The traci-batched backend against a real sumo beyond the suite every backend runs
// (sumo_integration_test.cpp): the same trajectories as libtraci and libsumo for the same seed,
// two clients (two round trips a step), a command refused after its vehicle left, sumo killed
// mid-step; and, against a fake TraCI server, a malformed and a short step answer.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "mergemu/sumo/simulation.hpp"
#include "process.hpp"
#include "traci_wire.hpp"

namespace mergemu::sumo {
namespace {

namespace t = detail::traci;
constexpr double kDt = 0.1;

std::string ScenarioConfig(const std::string& name) {
  return std::string(MERGEMU_SCENARIO_DIR) + "/" + name + "/" + name + ".sumocfg";
}

// One vehicle-step as read: every field, compared exactly across backends.
using Row = std::tuple<double, std::string, std::string, std::string, double, double, double,
                       double, double, bool>;

// A smooth, vehicle-specific acceleration within +-1.5 m/s^2 (as in the suite's realisation test).
double Profile(const std::string& id, double time_s) {
  const double phase = static_cast<double>(std::hash<std::string>{}(id) % 628) / 100.0;
  return 1.5 * std::sin(0.4 * time_s + phase);
}

// 1,200 steps of the Bronx, every vehicle commanded under speed mode 32.
std::vector<Row> Drive(Backend backend) {
  LaunchOptions options;
  options.config_file = ScenarioConfig("bronx_river_parkway");
  options.seed = 42;
  options.sumo_warnings = false;
  OpenResult opened = Launch(backend, options);
  EXPECT_TRUE(opened.status.Ok()) << opened.status.message;
  std::vector<Row> rows;
  if (!opened.simulation) return rows;
  Simulation& sim = *opened.simulation;
  for (int k = 0; k < 1200; ++k) {
    const Status status = sim.Step();
    EXPECT_TRUE(status.Ok()) << status.message;
    if (!status.Ok()) break;
    const StepData& step = sim.Current();
    for (const std::string& id : step.departed) {
      EXPECT_EQ(sim.SetSpeedMode(id, kSpeedModeAllChecksOff), CommandStatus::kOk);
    }
    for (const VehicleState& v : step.vehicles) {
      rows.emplace_back(step.time_s, v.id, v.route_id, v.road_id, v.lane_position_m, v.speed_mps,
                        v.accel_mps2, v.length_m, 0.0, v.on_road);
      const double a = Profile(v.id, step.time_s);
      EXPECT_EQ(sim.SetSpeed(v.id, SpeedForAcceleration(v.speed_mps, a, kDt)), CommandStatus::kOk);
    }
  }
  (void)sim.Close();
  return rows;
}

TEST(TraciBatched, SameTrajectoriesAsLibtraciAndLibsumoForTheSameSeed) {
  const std::vector<Row> batched = Drive(Backend::kTraciBatched);
  const std::vector<Row> libtraci = Drive(Backend::kLibtraci);
  const std::vector<Row> libsumo = Drive(Backend::kLibsumo);
  ASSERT_GT(batched.size(), 3000u);
  // Exact: TraCI carries doubles bit for bit, and the same commands reach the same steps.
  EXPECT_TRUE(batched == libtraci) << batched.size() << " rows against " << libtraci.size();
  EXPECT_TRUE(batched == libsumo) << batched.size() << " rows against " << libsumo.size();
}

// The children of this process whose command line starts with "sumo".
std::vector<pid_t> SumoChildren() {
  std::vector<pid_t> out;
  std::ifstream children("/proc/self/task/" + std::to_string(::getpid()) + "/children");
  for (pid_t pid = 0; children >> pid;) {
    std::ifstream cmdline("/proc/" + std::to_string(pid) + "/cmdline");
    std::string first;
    std::getline(cmdline, first, '\0');
    if (first.rfind("sumo", 0) == 0 || first.find("/sumo") != std::string::npos) {
      out.push_back(pid);
    }
  }
  return out;
}

TEST(TraciBatched, SumoKilledMidRunIsALostConnectionThatSaysSo) {
  LaunchOptions options;
  options.config_file = ScenarioConfig("bronx_river_parkway");
  OpenResult opened = Launch(Backend::kTraciBatched, options);
  ASSERT_TRUE(opened.status.Ok()) << opened.status.message;
  Simulation& sim = *opened.simulation;
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(sim.Step().Ok());
  const double last_time = sim.Current().time_s;
  const std::vector<pid_t> sumo = SumoChildren();
  ASSERT_EQ(sumo.size(), 1u);
  ASSERT_EQ(::kill(sumo.front(), SIGKILL), 0);
  for (const VehicleState& v : sim.Current().vehicles) (void)sim.SetSpeed(v.id, v.speed_mps);
  const Status status = sim.Step();
  EXPECT_EQ(status.code, StatusCode::kConnectionLost) << status.message;
  EXPECT_NE(status.message.find("sumo killed by signal 9"), std::string::npos) << status.message;
  EXPECT_EQ(sim.Current().time_s, last_time);  // The last good step stays.
  EXPECT_EQ(sim.Step().code, StatusCode::kConnectionLost);
  EXPECT_EQ(sim.SetSpeed("main.0", 1.0), CommandStatus::kNotRunning);
  EXPECT_TRUE(sim.Close().Ok());
}

// Two clients on one sumo: a forked libtraci client (order 1) removes a vehicle; the batched
// client (order 2, two round trips a step) commands every vehicle. Its setSpeed to the removed
// vehicle, sent after the removal, is answered with an error: counted, and the step and the other
// commands go on. The commands it sends are realised: the acceleration read equals the one sent.
TEST(TraciBatched, TwoClientsTwoRoundTripsAndACommandToAVehicleThatLeft) {
  std::string message;
  const int port = detail::FindFreePort(&message);
  ASSERT_GT(port, 0) << message;
  detail::ChildProcess sumo;
  ASSERT_TRUE(sumo.Start({"sumo", "-c", ScenarioConfig("bronx_river_parkway"), "--remote-port",
                          std::to_string(port), "--num-clients", "2", "--end", "60",
                          "--step-method.ballistic", "true", "--no-warnings", "true"},
                         "", &message))
      << message;
  constexpr int kSteps = 400;
  constexpr int kRemoveAtStep = 250;
  const pid_t other = ::fork();
  ASSERT_GE(other, 0);
  if (other == 0) {
    AttachOptions options;
    options.port = port;
    options.retries = 200;
    options.retry_interval_s = 0.05;
    options.client_order = 1;
    OpenResult opened = Attach(options);
    int code = opened.status.Ok() ? 0 : 3;
    for (int k = 1; code == 0 && k <= kSteps; ++k) {
      if (!opened.simulation->Step().Ok()) code = 4;
      if (k == kRemoveAtStep && !opened.simulation->Current().vehicles.empty() &&
          opened.simulation->Remove(opened.simulation->Current().vehicles.front().id) !=
              CommandStatus::kOk) {
        code = 5;
      }
    }
    if (opened.simulation) opened.simulation->Close();
    ::_exit(code);
  }
  AttachOptions options;
  options.backend = Backend::kTraciBatched;
  options.port = port;
  options.retries = 200;
  options.retry_interval_s = 0.05;
  options.client_order = 2;
  options.num_clients = 2;
  OpenResult opened = Attach(options);
  ASSERT_TRUE(opened.status.Ok()) << opened.status.message;
  Simulation& sim = *opened.simulation;
  std::map<std::string, double> sent;
  double worst_accel = 0.0;
  long checked = 0;
  int vanished = 0;
  for (int k = 1; k <= kSteps; ++k) {
    const Status status = sim.Step();
    ASSERT_TRUE(status.Ok()) << status.message;
    vanished += static_cast<int>(sim.Current().vanished.size());
    EXPECT_TRUE(sim.Current().command_errors.empty());
    std::map<std::string, double> next;
    for (const std::string& id : sim.Current().departed) {
      ASSERT_EQ(sim.SetSpeedMode(id, kSpeedModeAllChecksOff), CommandStatus::kOk);
    }
    for (const VehicleState& v : sim.Current().vehicles) {
      const auto before = sent.find(v.id);
      if (before != sent.end()) {
        worst_accel = std::max(worst_accel, std::abs(v.accel_mps2 - before->second));
        ++checked;
      }
      const double a = Profile(v.id, sim.Current().time_s);
      ASSERT_EQ(sim.SetSpeed(v.id, SpeedForAcceleration(v.speed_mps, a, kDt)), CommandStatus::kOk);
      next[v.id] = a;
    }
    sent = std::move(next);
  }
  EXPECT_EQ(vanished, 1);
  // The removal came first in the step (order 1), the setSpeed after it: answered "not known".
  EXPECT_EQ(sim.counters().vanished_commands, 1);
  EXPECT_GE(checked, 1000);
  EXPECT_LE(worst_accel, 1e-6);
  sim.Close();
  int child_status = 0;
  ASSERT_EQ(::waitpid(other, &child_status, 0), other);
  EXPECT_TRUE(WIFEXITED(child_status) && WEXITSTATUS(child_status) == 0) << child_status;
  sumo.WaitOrKill(5.0);
}

// A TraCI server that answers the batched backend's opening requests as SUMO would and its
// first `good_steps` steps with an empty subscription answer; then `bad` replaces the answer.
class FakeSumo {
 public:
  FakeSumo(int good_steps, std::function<void(int fd)> bad) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), sizeof address);
    ::listen(listen_fd_, 1);
    socklen_t length = sizeof address;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this, good_steps, bad] { Serve(good_steps, bad); });
  }
  ~FakeSumo() {
    ::shutdown(listen_fd_, SHUT_RDWR);
    ::close(listen_fd_);
    thread_.join();
  }
  [[nodiscard]] int port() const { return port_; }

 private:
  static bool ReadMessage(int fd, std::string* body) {
    unsigned char head[4];
    if (::recv(fd, head, 4, MSG_WAITALL) != 4) return false;
    body->resize(t::ReadLength(head) - 4);
    return ::recv(fd, body->data(), body->size(), MSG_WAITALL) ==
           static_cast<ssize_t>(body->size());
  }
  static void Status(std::string* out, int command) {
    t::Writer w;
    w.Ubyte(t::kResultOk);
    w.String("");
    t::AppendCommand(out, command, w.bytes());
  }
  void Serve(int good_steps, const std::function<void(int)>& bad) {
    const int fd = ::accept(listen_fd_, nullptr, nullptr);
    if (fd < 0) return;
    int steps = 0;
    for (std::string body; ReadMessage(fd, &body);) {
      t::Reader in(body);
      std::string answer;
      t::CommandHead head;
      while (in.remaining() > 0 && t::ReadCommandHead(in, &head)) {
        int variable = 0;
        std::string id;
        t::Writer w;
        switch (head.id) {
          case 0x00:  // getVersion
            Status(&answer, 0x00);
            w.Int(20);
            w.String("SUMO 1.15.0");
            t::AppendCommand(&answer, 0x00, w.bytes());
            break;
          case 0xab:  // A simulation getter: the step length 0.1, no end, time 0.
            in.Ubyte(&variable);
            in.String(&id);
            Status(&answer, 0xab);
            w.Ubyte(variable);
            w.String(id);
            w.Ubyte(0x0b);
            w.Double(variable == 0x7b ? 0.1 : 0.0);
            t::AppendCommand(&answer, 0xbb, w.bytes());
            break;
          case 0x02:  // simulationStep
            if (++steps > good_steps) {
              bad(fd);
              ::close(fd);
              return;
            }
            Status(&answer, 0x02);
            answer += std::string("\0\0\0\0", 4);  // No subscription answers.
            break;
          default:  // setOrder, the subscription, close: acknowledged.
            Status(&answer, head.id);
        }
        t::FinishCommand(in, head);
      }
      const std::string framed = t::Frame(answer);
      ::send(fd, framed.data(), framed.size(), MSG_NOSIGNAL);
    }
    ::close(fd);
  }

  int listen_fd_{-1};
  int port_{0};
  std::thread thread_;
};

Status StepUntilFailure(int port) {
  AttachOptions options;
  options.backend = Backend::kTraciBatched;
  options.host = "127.0.0.1";
  options.port = port;
  options.retries = 0;
  options.handshake_timeout_s = 5.0;
  OpenResult opened = Attach(options);
  EXPECT_TRUE(opened.status.Ok()) << opened.status.message;
  if (!opened.simulation) return opened.status;
  for (int k = 0; k < 100; ++k) {
    const Status s = opened.simulation->Step();
    if (!s.Ok()) return s;
  }
  return {};
}

TEST(TraciBatched, AMalformedStepAnswerIsALostConnectionNotAnAbort) {
  FakeSumo peer(5, [](int fd) {
    // A status answer whose length byte (200) runs past the 12-byte message.
    const std::string bytes("\0\0\0\x0c\xc8\x02\x00\0\0\0\0\0", 12);
    ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  });
  const Status s = StepUntilFailure(peer.port());
  EXPECT_EQ(s.code, StatusCode::kConnectionLost) << s.message;
  EXPECT_NE(s.message.find("malformed TraCI answer to the step"), std::string::npos) << s.message;
  EXPECT_NE(s.message.find("a command of 200 bytes with 8 left in the answer"), std::string::npos)
      << s.message;
}

TEST(TraciBatched, AShortStepAnswerIsALostConnectionThatSaysHowShort) {
  FakeSumo peer(5, [](int fd) {
    const std::string bytes("\0\0\0\x40\x07\x02\x00", 7);  // 64 announced, 3 sent, closed.
    ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  });
  const Status s = StepUntilFailure(peer.port());
  EXPECT_EQ(s.code, StatusCode::kConnectionLost) << s.message;
  EXPECT_NE(s.message.find("closed the connection after 3 of 60 bytes of the message of the "
                           "answer to the step"),
            std::string::npos)
      << s.message;
}

TEST(TraciBatched, AnAbsurdLengthIsRefusedWithoutAllocatingIt) {
  FakeSumo peer(5, [](int fd) {
    const std::string bytes("\x7f\xff\xff\xff", 4);  // 2 GiB announced.
    ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  });
  const Status s = StepUntilFailure(peer.port());
  EXPECT_EQ(s.code, StatusCode::kConnectionLost) << s.message;
  EXPECT_NE(s.message.find("with a message length of 2147483647"), std::string::npos) << s.message;
}

}  // namespace
}  // namespace mergemu::sumo
