// The check before attaching, against peers that are not SUMO: a real HTTP server
// (python3 -m http.server), a silent socket, four zero bytes, an answer cut short, a wrong
// version. Each must end the attach within its bound with kConnectionLost and one sentence
// saying what was found; a stop request must end it within about 100 ms. The attach to a real
// sumo through the same check is in sumo_integration_test.cpp.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "mergemu/sumo/simulation.hpp"
#include "process.hpp"
#include "traci_wire.hpp"

namespace mergemu::sumo {
namespace {

using Clock = std::chrono::steady_clock;
// A peer's check is bounded by this in the tests (the default is 10 s).
constexpr double kHandshakeTimeoutS = 0.5;
// Slack for a loaded 2-core machine on top of a bound.
constexpr double kSlackS = 2.0;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// One-connection TCP server on 127.0.0.1 that runs `behave` on the accepted socket.
class FakePeer {
 public:
  explicit FakePeer(std::function<void(int fd, const std::atomic<bool>& done)> behave) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(listen_fd_, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    EXPECT_EQ(::listen(listen_fd_, 4), 0);
    socklen_t length = sizeof address;
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&address), &length);
    port_ = ntohs(address.sin_port);
    thread_ = std::thread([this, behave] {
      const int fd = ::accept(listen_fd_, nullptr, nullptr);
      if (fd < 0) return;
      behave(fd, done_);
      ::close(fd);
    });
  }
  ~FakePeer() {
    done_ = true;
    ::shutdown(listen_fd_, SHUT_RDWR);
    ::close(listen_fd_);
    thread_.join();
  }
  [[nodiscard]] int port() const { return port_; }

 private:
  int listen_fd_{-1};
  int port_{0};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

void HoldUntilDone(const std::atomic<bool>& done) {
  while (!done) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

void Send(int fd, const std::string& bytes) {
  ASSERT_EQ(::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL),
            static_cast<ssize_t>(bytes.size()));
}

// Reads the 10-byte version request first, as SUMO would.
void ReadRequest(int fd) {
  char request[10];
  std::size_t got = 0;
  while (got < sizeof request) {
    const ssize_t n = ::recv(fd, request + got, sizeof request - got, 0);
    if (n <= 0) return;
    got += static_cast<std::size_t>(n);
  }
}

AttachOptions To(int port) {
  AttachOptions options;
  options.host = "127.0.0.1";
  options.port = port;
  options.retries = 0;
  options.handshake_timeout_s = kHandshakeTimeoutS;
  return options;
}

void ExpectRefused(const OpenResult& opened, const std::string& found) {
  EXPECT_EQ(opened.simulation, nullptr);
  EXPECT_EQ(opened.status.code, StatusCode::kConnectionLost) << opened.status.message;
  EXPECT_NE(opened.status.message.find(found), std::string::npos) << opened.status.message;
  EXPECT_EQ(opened.status.message.find('\n'), std::string::npos) << opened.status.message;
}

TEST(AttachHandshake, ASilentPeerIsRefusedAfterTheHandshakeTimeout) {
  FakePeer peer([](int, const std::atomic<bool>& done) { HoldUntilDone(done); });
  const auto start = Clock::now();
  const OpenResult opened = Attach(To(peer.port()));
  const double took_s = SecondsSince(start);
  ExpectRefused(opened, "sent nothing of the length of the TraCI version request within 0.5 s");
  EXPECT_GE(took_s, kHandshakeTimeoutS);
  EXPECT_LE(took_s, kHandshakeTimeoutS + kSlackS);
}

TEST(AttachHandshake, FourZeroBytesAreAMalformedLengthNotAnAbort) {
  FakePeer peer([](int fd, const std::atomic<bool>& done) {
    ReadRequest(fd);
    Send(fd, std::string(4, '\0'));
    HoldUntilDone(done);
  });
  const OpenResult opened = Attach(To(peer.port()));
  ExpectRefused(opened, "with a message length of 0 (TraCI expects more than 4");
  EXPECT_NE(opened.status.message.find("\\x00\\x00\\x00\\x00"), std::string::npos);
}

TEST(AttachHandshake, AnAnswerCutShortIsSaidSo) {
  FakePeer peer([](int fd, const std::atomic<bool>&) {
    ReadRequest(fd);
    Send(fd, std::string("\0\0\0\x40\x07\x00\x00", 7));  // 64 bytes announced, 3 sent, closed.
  });
  const OpenResult opened = Attach(To(peer.port()));
  ExpectRefused(opened, "closed the connection after 3 of 60 bytes of the message");
}

TEST(AttachHandshake, AWellFramedAnswerThatIsNotAVersionIsMalformed) {
  FakePeer peer([](int fd, const std::atomic<bool>& done) {
    ReadRequest(fd);
    // A status answer to command 0x02 (simulationStep) where getVersion's was expected.
    std::string commands;
    detail::traci::Writer status;
    status.Ubyte(0x00);
    status.String("");
    detail::traci::AppendCommand(&commands, 0x02, status.bytes());
    Send(fd, detail::traci::Frame(commands));
    HoldUntilDone(done);
  });
  const OpenResult opened = Attach(To(peer.port()));
  ExpectRefused(opened,
                "malformed TraCI answer (a status answer to command 0x00, found command "
                "0x02 at byte 2)");
}

TEST(AttachHandshake, AVersionThatIsNotSumosIsRefused) {
  FakePeer peer([](int fd, const std::atomic<bool>& done) {
    ReadRequest(fd);
    std::string commands;
    for (int k = 0; k < 3; ++k) {
      detail::traci::Writer status;
      status.Ubyte(0x00);
      status.String("");
      detail::traci::AppendCommand(&commands, 0x00, status.bytes());
      detail::traci::Writer version;
      version.Int(20);
      version.String("Imposter 1.0");
      detail::traci::AppendCommand(&commands, 0x00, version.bytes());
    }
    Send(fd, detail::traci::Frame(commands));
    HoldUntilDone(done);
  });
  const OpenResult opened = Attach(To(peer.port()));
  ExpectRefused(opened, "a version \"SUMO x.y.z\", found \"Imposter 1.0\"");
}

TEST(AttachHandshake, AnHttpServerIsRecognisedByItsAnswer) {
  std::string message;
  const int port = detail::FindFreePort(&message);
  ASSERT_GT(port, 0) << message;
  ASSERT_FALSE(FindProgram("python3").empty()) << "python3 is needed for the HTTP server";
  detail::ChildProcess server;
  ASSERT_TRUE(server.Start({"python3", "-m", "http.server", "--bind", "127.0.0.1",
                            std::to_string(port), "--directory", testing::TempDir()},
                           "", &message))
      << message;
  const auto start = Clock::now();
  while (!detail::PortIsListening(port) && SecondsSince(start) < 20.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(detail::PortIsListening(port)) << "python3 -m http.server did not listen";
  const auto attach_start = Clock::now();
  const OpenResult opened = Attach(To(port));
  EXPECT_LE(SecondsSince(attach_start), kHandshakeTimeoutS + kSlackS);
  // Python's server answers the one-word request line at once with its error page (no status
  // line: it takes the request for HTTP/0.9).
  ExpectRefused(opened, "not a TraCI answer; it began \"<!DOCTYPE HTML>");
  server.WaitOrKill(0.0);
}

// Answers the version request as SUMO 1.15 does (three status + version answers).
void AnswerLikeSumo(int fd) {
  ReadRequest(fd);
  std::string commands;
  for (int k = 0; k < 3; ++k) {
    detail::traci::Writer status;
    status.Ubyte(0x00);
    status.String("");
    detail::traci::AppendCommand(&commands, 0x00, status.bytes());
    detail::traci::Writer version;
    version.Int(20);
    version.String("SUMO 1.15.0");
    detail::traci::AppendCommand(&commands, 0x00, version.bytes());
  }
  Send(fd, detail::traci::Frame(commands));
}

// Reads one whole TraCI message (length, then the rest); false when the peer closed.
bool ReadMessage(int fd) {
  unsigned char head[4];
  if (::recv(fd, head, 4, MSG_WAITALL) != 4) return false;
  std::string rest(detail::traci::ReadLength(head) - 4, '\0');
  return rest.empty() ||
         ::recv(fd, rest.data(), rest.size(), MSG_WAITALL) == static_cast<ssize_t>(rest.size());
}

// A peer that passes the version check, then answers the backend's first message with `tail`
// (sent in pieces of `piece` bytes, to split the length field across reads).
OpenResult AttachToImpostor(Backend backend, const std::string& tail, std::size_t piece) {
  FakePeer peer([&](int fd, const std::atomic<bool>& done) {
    AnswerLikeSumo(fd);
    if (!ReadMessage(fd)) return;
    for (std::size_t at = 0; at < tail.size(); at += piece) {
      Send(fd, tail.substr(at, piece));
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    HoldUntilDone(done);
  });
  AttachOptions options = To(peer.port());
  options.backend = backend;
  return Attach(options);
}

class AttachAfterTheCheck : public testing::TestWithParam<Backend> {};

// libtraci's socket code asserts on a length <= 4 (exit 134); the framing check on its reads
// (traci_handshake.hpp) turns it into a lost peer with the bytes quoted.
TEST_P(AttachAfterTheCheck, FourZeroBytesAfterTheVersionAreALostPeerNotAnAbort) {
  const OpenResult opened = AttachToImpostor(GetParam(), std::string(4, '\0'), 4);
  ExpectRefused(opened, GetParam() == Backend::kLibtraci
                            ? " sent a message length of 0 (TraCI expects more than 4 and at most "
                              "67108864)"
                            : " answered getVersion with a message length of 0 (TraCI expects "
                              "more than 4 and at most 67108864)");
  EXPECT_NE(opened.status.message.find("127.0.0.1:"), std::string::npos) << opened.status.message;
  EXPECT_NE(opened.status.message.find("\\x00\\x00\\x00\\x00"), std::string::npos)
      << opened.status.message;
}

TEST_P(AttachAfterTheCheck, AHugeLengthInPiecesIsALostPeer) {
  // 2 GiB announced, its four bytes in two reads: refused before anything is allocated.
  const OpenResult opened = AttachToImpostor(GetParam(), "\x7f\xff\xff\xffjunk", 2);
  ExpectRefused(opened, "a message length of 2147483647 (TraCI expects more than 4");
}

TEST_P(AttachAfterTheCheck, AWellFramedAnswerOfNothingIsALostPeer) {
  // A length of 5 and one byte: a whole message, but no answer to what was asked.
  const OpenResult opened = AttachToImpostor(GetParam(), std::string("\0\0\0\x05\x02", 5), 5);
  ExpectRefused(opened, GetParam() == Backend::kLibtraci
                            ? "answered the version request like SUMO, then libtraci's first "
                              "requests malformed ("
                            : "malformed TraCI answer to getVersion from 127.0.0.1:");
}

INSTANTIATE_TEST_SUITE_P(Backends, AttachAfterTheCheck,
                         testing::Values(Backend::kLibtraci, Backend::kTraciBatched),
                         [](const testing::TestParamInfo<Backend>& info) {
                           return info.param == Backend::kLibtraci ? "libtraci" : "traci_batched";
                         });

TEST(AttachHandshake, AStopRequestEndsTheWaitForAnAnswer) {
  FakePeer peer([](int, const std::atomic<bool>& done) { HoldUntilDone(done); });
  AttachOptions options = To(peer.port());
  options.handshake_timeout_s = 60.0;
  const auto start = Clock::now();
  const OpenResult opened = Attach(options, [&] { return SecondsSince(start) > 0.3; });
  const double took_s = SecondsSince(start);
  EXPECT_EQ(opened.status.code, StatusCode::kClosed) << opened.status.message;
  EXPECT_NE(opened.status.message.find("stopped while attaching to sumo at 127.0.0.1:"),
            std::string::npos)
      << opened.status.message;
  EXPECT_LE(took_s, 0.3 + 1.0);
}

TEST(AttachHandshake, AStopRequestEndsTheRetries) {
  std::string message;
  const int port = detail::FindFreePort(&message);  // Nobody listens.
  ASSERT_GT(port, 0) << message;
  AttachOptions options = To(port);
  options.retries = 1000;
  options.retry_interval_s = 1.0;
  const auto start = Clock::now();
  const OpenResult opened = Attach(options, [&] { return SecondsSince(start) > 0.3; });
  EXPECT_EQ(opened.status.code, StatusCode::kClosed) << opened.status.message;
  EXPECT_LE(SecondsSince(start), 0.3 + 1.0);
}

}  // namespace
}  // namespace mergemu::sumo
