// The bounded check of a TraCI peer before anyone else talks to it, and the hand-over of the
// checked connection to libtraci. Private to daemon/sumo/src.
#pragma once

#include <string>

#include "traci_socket.hpp"
#include "traci_wire.hpp"

namespace mergemu::sumo::detail {

// Sends getVersion on a connected socket and parses the answer strictly, within timeout_s.
// kConnectionLost with one sentence saying what was found when the peer is not SUMO (an HTTP
// server's answer, silence, a malformed length); kClosed when stopped. The request is three
// getVersion commands in one 10-byte message: its length field 00 00 00 0a ends in a newline, so a
// line-based server (HTTP) answers at once instead of waiting for the end of a line. A sumo with
// several clients answers only the first of them before every client has sent setOrder.
[[nodiscard]] Status CheckTraciPeer(TraciSocket& socket, double timeout_s,
                                    const StopRequested& stop, traci::VersionAnswer* version);

// Connects to options.host:port, options.retries further times options.retry_interval_s apart
// (in slices that answer a stop within 100 ms). kClosed once stopped, with that message.
[[nodiscard]] Status ConnectWithRetries(TraciSocket& socket, const AttachOptions& options,
                                        const StopRequested& stop);

// While alive, the next connect() in this thread to TCP port `port` (libtraci's) does not open a
// connection: it takes `fd` over (dup2 onto the caller's socket), so that libtraci talks on the
// connection that was checked. SUMO accepts exactly --num-clients connections, so a probe on a
// connection of its own would take a client's place. Closes `fd` if nobody took it.
class SocketHandover {
 public:
  // `peer` ("HOST:PORT") names the peer in FramingFault().
  SocketHandover(int fd, int port, std::string peer);
  ~SocketHandover();
  SocketHandover(const SocketHandover&) = delete;
  SocketHandover& operator=(const SocketHandover&) = delete;
  [[nodiscard]] bool taken() const;
};

// What libtraci reads from a connection taken over by SocketHandover is checked as it arrives:
// recv() on that descriptor (interposed for this program, as connect() is) follows the TraCI
// framing, a 4-byte big-endian length counting itself and then its message, and fails with
// EPROTO from the first length that is not in (4, traci::kMaxMessageBytes]. libtraci's socket
// code asserts on such a length (a peer that passed the version check and then sends four zero
// bytes would abort the process); failing the read instead makes it throw, which the backend
// reports as a lost peer with FramingFault()'s sentence. The check lives from the hand-over until
// EndFramingCheck() (called when the connection is closed, before the descriptor is reused).
void EndFramingCheck();
// "HOST:PORT sent a message length of 0 (TraCI expects ...): not a TraCI answer; it began
// \"...\"" once the check failed; empty before.
[[nodiscard]] std::string FramingFault();

}  // namespace mergemu::sumo::detail
