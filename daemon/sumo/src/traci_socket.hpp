// A TCP connection to a TraCI server over Boost.Asio, in which every wait has a deadline and
// polls a stop request at least every 100 ms: connecting, writing and reading an answer can
// neither hang nor outlive a SIGINT/SIGTERM by more than that. Private to daemon/sumo/src.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "mergemu/sumo/simulation.hpp"

namespace mergemu::sumo::detail {

// True once the caller wants the current wait abandoned (a signal arrived).
using StopRequested = std::function<bool()>;

class TraciSocket {
 public:
  TraciSocket();
  ~TraciSocket();
  TraciSocket(const TraciSocket&) = delete;
  TraciSocket& operator=(const TraciSocket&) = delete;

  // kLaunchFailed when nobody accepts in time (the caller may retry), kClosed when stopped.
  [[nodiscard]] Status Connect(const std::string& host, int port, double timeout_s,
                               const StopRequested& stop);
  // Writes a whole framed message.
  [[nodiscard]] Status Send(std::string_view message, double timeout_s);
  // Reads one message: its body (without the 4-byte length) into *body. The length must be in
  // (4, max_bytes]; anything else is a malformed answer (kConnectionLost) and nothing is
  // allocated for it. `what` names what is read in messages ("the answer to getVersion"); a
  // malformed length is said of the request: "HOST:PORT answered getVersion with a message
  // length of 0 ...".
  [[nodiscard]] Status Receive(std::string* body, std::size_t max_bytes, double timeout_s,
                               const StopRequested& stop, const std::string& what);
  // Gives up the connection: the descriptor, in blocking mode, now owned by the caller.
  [[nodiscard]] int Release();
  void Close();
  [[nodiscard]] bool is_open() const;
  // "HOST:PORT" of the peer, for messages.
  [[nodiscard]] const std::string& peer() const { return peer_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string peer_;
};

// The first bytes of an answer that is not TraCI, quoted for a message: printable ASCII as is
// (an HTTP server's "HTTP/1.0 400"), everything else as \xNN; at most `limit` bytes.
[[nodiscard]] std::string QuoteBytes(std::string_view bytes, std::size_t limit = 32);

}  // namespace mergemu::sumo::detail
