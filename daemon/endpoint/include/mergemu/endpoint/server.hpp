// The endpoint's HTTP/1.1 server (Boost.Beast on Boost.Asio), shaped like Asio's HTTP server
// example: an acceptor, one connection object per client, the pure handler of handler.hpp. It
// owns its io_context and never runs a thread: the control loop calls Poll() between steps, so
// handlers read the daemon's state on the loop's own thread and no lock guards it.
//
// Use from a control loop:
//   Server server(params);                    // binds; server.port() when params.port was 0
//   each step:  for (const ControlAction& a : server.Poll(snapshot)) Apply(a);
//   while paused: for (const ControlAction& a : server.PollFor(snapshot, 50ms)) Apply(a);
//   at the end: server.Shutdown(500ms);       // the response to POST /stop still goes out
// where `snapshot` returns a fresh DaemonState (called only when a request arrives).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/endpoint/handler.hpp"

namespace mergemu::endpoint {

struct EndpointParams {
  std::string host{"127.0.0.1"};  // A numeric IPv4 or IPv6 address.
  int port{0};                    // 0: an ephemeral port (Server::port() tells which).
  // Required (non-empty) when host is not a loopback address; when set, checked on every POST.
  std::string token;
  std::size_t body_limit_bytes{64 * 1024};   // Larger bodies are answered 413.
  std::size_t header_limit_bytes{8 * 1024};  // Larger headers are answered 431.
  // A connection whose request is not complete this long after it started reading (or after
  // its previous response) is closed, so an idle client holds no more than one socket. It is a
  // deadline for the whole request, not for each read: a client trickling a byte at a time
  // cannot stretch it; writing a response and draining after an error have the same bound.
  double read_timeout_s{5.0};
  // At most this many connections are open at once.
  std::size_t max_connections{64};
  // Fair accept: with max_connections open, a new client takes the place of the connection
  // that has waited longest for its request, when that one has waited at least this long (a
  // slow or idle client); otherwise the new one is closed at once. So slow clients filling
  // every slot cannot keep a prompt one out (docs/service.md).
  double evict_after_s{0.25};
  // Completion handlers one Poll() runs at most, and the wall time after which it runs no
  // further one: together they bound what a flood of clients takes from a step (at least one
  // handler runs per Poll, so clients are still served, more slowly). Measured under a flood in
  // docs/service.md.
  std::size_t max_handlers_per_poll{64};
  double poll_budget_s{5e-5};
  // Poll() runs nothing when called sooner than this (wall time) after the last Poll that did:
  // a loop faster than this (libsumo, ~40 us a step) serves the endpoint every few steps rather
  // than every step, so an idle endpoint costs it nothing and a flood at most about
  // (poll_budget_s + one handler) / poll_interval_s. 0: every call polls. PollFor always polls.
  double poll_interval_s{1e-3};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(host));
    a->Visit(MERGEMU_NVP(port));
    a->Visit(MERGEMU_NVP(token));
    a->Visit(MERGEMU_NVP(body_limit_bytes));
    a->Visit(MERGEMU_NVP(header_limit_bytes));
    a->Visit(MERGEMU_NVP(read_timeout_s));
    a->Visit(MERGEMU_NVP(max_connections));
    a->Visit(MERGEMU_NVP(evict_after_s));
    a->Visit(MERGEMU_NVP(max_handlers_per_poll));
    a->Visit(MERGEMU_NVP(poll_budget_s));
    a->Visit(MERGEMU_NVP(poll_interval_s));
  }
  // Nothing when usable; otherwise the first bad field (the token's value shown as <hidden>).
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Sets params->host and params->port from "HOST:PORT" ("127.0.0.1:8080", "[::1]:8080", port 0
// for an ephemeral one); false with "listen = ...: expected ..." in *message otherwise. The
// address itself is checked by EndpointParams::Validate.
[[nodiscard]] bool ParseListen(const std::string& listen, EndpointParams* params,
                               std::string* message);

struct ServerStats {
  std::uint64_t accepted{0};
  std::uint64_t rejected{0};      // Closed at once: max_connections reached, none to evict.
  std::uint64_t evicted{0};       // Closed to make room: waited longest, >= evict_after_s.
  std::uint64_t requests{0};      // Answered by the handler.
  std::uint64_t bad_requests{0};  // Answered 4xx by the server (unparseable, too large).
  std::uint64_t timeouts{0};
};

class Server {
 public:
  // Binds and listens; throws boost::system::system_error when the address cannot be bound
  // and std::invalid_argument when params are not valid.
  explicit Server(EndpointParams params);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Runs the ready completion handlers (at most max_handlers_per_poll, poll_budget_s; none
  // within poll_interval_s of the last poll) without waiting and returns the control actions the
  // requests asked for, in arrival order. `state` is called at most once, and only when a request
  // needs the daemon's state.
  [[nodiscard]] std::vector<ControlAction> Poll(const std::function<DaemonState()>& state);
  [[nodiscard]] std::vector<ControlAction> Poll(const DaemonState& state);

  // As Poll, but waits up to `wait` for the first handler (for a paused loop, which has no
  // steps to pace it).
  [[nodiscard]] std::vector<ControlAction> PollFor(const std::function<DaemonState()>& state,
                                                   std::chrono::milliseconds wait);

  // Lets responses still being written finish (up to `wait`), then closes every connection
  // and the acceptor. Called by the destructor with no wait.
  void Shutdown(std::chrono::milliseconds wait);

  [[nodiscard]] int port() const;
  [[nodiscard]] const ServerStats& stats() const;
  // The io_context Poll() runs: other handlers the loop wants polled with it (a signal_set)
  // may be placed on it.
  [[nodiscard]] boost::asio::io_context& io_context();

  class Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace mergemu::endpoint
