#include "traci_handshake.hpp"

#include <arpa/inet.h>
#include <dlfcn.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <thread>

namespace mergemu::sumo::detail {
namespace {

constexpr int kGetVersion = 0x00;
constexpr int kVersionRequests = 3;  // 4 + 3 x 2 bytes = 10 = '\n' in the length field.
// A version answer is about 40 bytes; anything near this is not one.
constexpr std::size_t kMaxHandshakeBytes = 4096;

// The hand-over armed in this thread: the descriptor to give and the port it is for.
thread_local int t_handover_fd = -1;
thread_local int t_handover_port = -1;
thread_local bool t_handover_taken = false;
thread_local std::string t_handover_peer;

// The framing check of the connection handed over (traci_handshake.hpp): where in the stream of
// [length][message] the next byte falls, and the first fault.
struct FramingCheck {
  int fd{-1};
  std::string peer;
  unsigned char head[4]{};
  std::size_t head_bytes{0};   // Of the length field read so far.
  std::uint64_t body_left{0};  // Bytes of the current message still to come.
  std::string fault;

  // Follows `n` bytes just read; false (and `fault` set) at a length TraCI does not allow.
  bool Follow(const unsigned char* bytes, std::size_t n) {
    for (std::size_t at = 0; at < n;) {
      if (body_left > 0) {
        const std::size_t take =
            static_cast<std::size_t>(std::min<std::uint64_t>(body_left, n - at));
        body_left -= take;
        at += take;
        continue;
      }
      head[head_bytes++] = bytes[at++];
      if (head_bytes < 4) continue;
      head_bytes = 0;
      const std::uint32_t length = traci::ReadLength(head);
      if (length <= 4 || length > traci::kMaxMessageBytes) {
        // The length (which may have come in pieces) and what followed it in this read.
        std::string seen(reinterpret_cast<const char*>(head), 4);
        seen.append(reinterpret_cast<const char*>(bytes) + at, std::min<std::size_t>(n - at, 28));
        fault = peer + " sent a message length of " + std::to_string(length) +
                " (TraCI expects more than 4 and at most " +
                std::to_string(traci::kMaxMessageBytes) + "): not a TraCI answer; it began \"" +
                QuoteBytes(seen) + "\"";
        return false;
      }
      body_left = length - 4;
    }
    return true;
  }
};
thread_local FramingCheck t_framing;

int PortOf(const sockaddr* address) {
  if (address == nullptr) return -1;
  if (address->sa_family == AF_INET) {
    return ntohs(reinterpret_cast<const sockaddr_in*>(address)->sin_port);
  }
  if (address->sa_family == AF_INET6) {
    return ntohs(reinterpret_cast<const sockaddr_in6*>(address)->sin6_port);
  }
  return -1;
}

}  // namespace

Status CheckTraciPeer(TraciSocket& socket, double timeout_s, const StopRequested& stop,
                      traci::VersionAnswer* version) {
  std::string commands;
  for (int k = 0; k < kVersionRequests; ++k) traci::AppendCommand(&commands, kGetVersion, "");
  const std::string what = "the TraCI version request";
  if (Status s = socket.Send(traci::Frame(commands), timeout_s); !s.Ok()) return s;
  std::string body;
  Status s = socket.Receive(&body, kMaxHandshakeBytes, timeout_s, stop, what);
  if (!s.Ok()) {
    if (s.code == StatusCode::kConnectionLost && s.message.find(" within ") != std::string::npos) {
      s.message += " (not SUMO, or a SUMO busy with another client)";
    }
    return s;
  }
  // Three answers; or one, from a sumo with --num-clients > 1 before every client has sent
  // setOrder: it then takes one command per message and drops the rest (checkClientOrdering in
  // SUMO's TraCIServer.cpp).
  traci::Reader in(body);
  traci::ReadVersion(in, version);
  for (int k = 1; k < kVersionRequests && in.ok() && in.remaining() > 0; ++k) {
    traci::ReadVersion(in, version);
  }
  if (in.ok() && in.remaining() != 0) in.Fail("nothing after the version answers");
  if (in.ok() && version->version.rfind("SUMO ", 0) != 0) {
    in.Fail("a version \"SUMO x.y.z\", found \"" + QuoteBytes(version->version) + "\"");
  }
  if (!in.ok()) {
    return {StatusCode::kConnectionLost, socket.peer() + " answered " + what +
                                             " with a malformed TraCI answer (" + in.error() +
                                             "): not SUMO; it began \"" + QuoteBytes(body) + "\""};
  }
  return {};
}

Status ConnectWithRetries(TraciSocket& socket, const AttachOptions& options,
                          const StopRequested& stop) {
  const Status stopped{StatusCode::kClosed, "stopped while attaching to sumo at " + options.host +
                                                ":" + std::to_string(options.port)};
  Status status;
  for (int attempt = 0; attempt <= options.retries; ++attempt) {
    status = socket.Connect(options.host, options.port, options.handshake_timeout_s, stop);
    if (status.Ok()) return status;
    if (status.code == StatusCode::kClosed) return stopped;
    using Clock = std::chrono::steady_clock;
    const auto until = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>(options.retry_interval_s));
    while (attempt < options.retries && Clock::now() < until) {
      if (stop && stop()) return stopped;
      std::this_thread::sleep_for(
          std::min<Clock::duration>(until - Clock::now(), std::chrono::milliseconds(50)));
    }
  }
  return status;
}

SocketHandover::SocketHandover(int fd, int port, std::string peer) {
  t_handover_fd = fd;
  t_handover_port = port;
  t_handover_taken = false;
  t_handover_peer = std::move(peer);
}

SocketHandover::~SocketHandover() {
  if (t_handover_fd >= 0) ::close(t_handover_fd);
  t_handover_fd = -1;
  t_handover_port = -1;
}

bool SocketHandover::taken() const { return t_handover_taken; }

void EndFramingCheck() { t_framing = FramingCheck{}; }

std::string FramingFault() { return t_framing.fault; }

}  // namespace mergemu::sumo::detail

// Interposes the C library's connect() for this program (the executable's definition comes
// first in symbol lookup, also for libtracicpp, whose tcpip::Socket::connect calls ::connect
// once for IPv4). Unarmed, or for another port, it is the C library's connect.
extern "C" int connect(int fd, const struct sockaddr* address, socklen_t length) {
  using namespace mergemu::sumo::detail;
  if (t_handover_fd >= 0 && PortOf(address) == t_handover_port) {
    const int given = t_handover_fd;
    if (::dup2(given, fd) < 0) return -1;
    ::close(given);
    t_handover_fd = -1;
    t_handover_taken = true;
    t_framing = FramingCheck{};
    t_framing.fd = fd;
    t_framing.peer = t_handover_peer;
    return 0;
  }
  using ConnectFn = int (*)(int, const struct sockaddr*, socklen_t);
  static const auto real = reinterpret_cast<ConnectFn>(::dlsym(RTLD_NEXT, "connect"));
  if (real == nullptr) {
    errno = ENOSYS;
    return -1;
  }
  return real(fd, address, length);
}

// Interposes the C library's recv() the same way, for libtracicpp's tcpip::Socket (its only
// reading call): on the descriptor handed over, every byte read passes the framing check first.
extern "C" ssize_t recv(int fd, void* buffer, size_t length, int flags) {
  using namespace mergemu::sumo::detail;
  using RecvFn = ssize_t (*)(int, void*, size_t, int);
  static const auto real = reinterpret_cast<RecvFn>(::dlsym(RTLD_NEXT, "recv"));
  if (real == nullptr) {
    errno = ENOSYS;
    return -1;
  }
  if (fd < 0 || fd != t_framing.fd) return real(fd, buffer, length, flags);
  if (!t_framing.fault.empty()) {
    errno = EPROTO;
    return -1;
  }
  const ssize_t n = real(fd, buffer, length, flags);
  if (n > 0 && (flags & MSG_PEEK) == 0 &&
      !t_framing.Follow(static_cast<const unsigned char*>(buffer), static_cast<std::size_t>(n))) {
    errno = EPROTO;
    return -1;
  }
  return n;
}
