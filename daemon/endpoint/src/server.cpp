#include "mergemu/endpoint/server.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <unordered_set>
#include <utility>

#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core/error.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/error.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/read.hpp>
#include <boost/beast/http/string_body.hpp>
#include <boost/beast/http/write.hpp>

#include "mergemu/common/field_error.hpp"

namespace mergemu::endpoint {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
using tcp = asio::ip::tcp;

std::optional<common::FieldError> EndpointParams::Validate() const {
  using common::Invalid;
  boost::system::error_code error;
  const asio::ip::address address = asio::ip::make_address(host, error);
  if (error) return Invalid("host", host, "a numeric IPv4 or IPv6 address");
  if (port < 0 || port > 65535) return Invalid("port", port, "0 to 65535");
  if (!address.is_loopback() && token.empty())
    return Invalid("token", token, "a token when host = " + host + " is not a loopback address");
  for (unsigned char c : token) {
    if (!std::isgraph(c)) return common::FieldError{"token", "<hidden>", "printable, no spaces"};
  }
  if (body_limit_bytes == 0) return Invalid("body_limit_bytes", 0, "> 0");
  if (header_limit_bytes == 0) return Invalid("header_limit_bytes", 0, "> 0");
  if (!std::isfinite(read_timeout_s) || read_timeout_s <= 0.0)
    return Invalid("read_timeout_s", read_timeout_s, "a finite number > 0");
  if (max_connections == 0) return Invalid("max_connections", 0, ">= 1");
  if (!std::isfinite(evict_after_s) || evict_after_s < 0.0)
    return Invalid("evict_after_s", evict_after_s, "a finite number >= 0");
  if (max_handlers_per_poll == 0) return Invalid("max_handlers_per_poll", 0, ">= 1");
  if (!std::isfinite(poll_budget_s) || poll_budget_s <= 0.0)
    return Invalid("poll_budget_s", poll_budget_s, "a finite number > 0");
  if (!std::isfinite(poll_interval_s) || poll_interval_s < 0.0 || poll_interval_s > 1.0)
    return Invalid("poll_interval_s", poll_interval_s, "a value in [0, 1] s");
  return std::nullopt;
}

namespace {

// `listen = TEXT: expected ...` (the flag's text as typed, unquoted) into *message; false.
bool BadListen(std::string* message, const std::string& listen, const char* expected) {
  if (message != nullptr) *message = common::FieldError{"listen", listen, expected}.Message();
  return false;
}

}  // namespace

bool ParseListen(const std::string& listen, EndpointParams* params, std::string* message) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == listen.size())
    return BadListen(message, listen, "HOST:PORT");
  std::string host = listen.substr(0, colon);
  if (host.front() == '[') {
    if (host.size() < 3 || host.back() != ']') return BadListen(message, listen, "[IPv6]:PORT");
    host = host.substr(1, host.size() - 2);
  } else if (host.find(':') != std::string::npos) {
    return BadListen(message, listen, "an IPv6 address in brackets, [::1]:PORT");
  }
  const std::string digits = listen.substr(colon + 1);
  if (digits.size() > 5 || digits.find_first_not_of("0123456789") != std::string::npos ||
      std::stoi(digits) > 65535) {
    return BadListen(message, listen, "a port from 0 to 65535");
  }
  params->host = host;
  params->port = std::stoi(digits);
  return true;
}

namespace {

class Connection;

}  // namespace

class Server::Impl {
 public:
  explicit Impl(EndpointParams params) : params_(std::move(params)), acceptor_(io_) {
    if (const auto error = params_.Validate()) {
      throw std::invalid_argument(error->Under("endpoint").Message());
    }
    options_.token = params_.token;
    const tcp::endpoint endpoint(asio::ip::make_address(params_.host),
                                 static_cast<unsigned short>(params_.port));
    acceptor_.open(endpoint.protocol());
    acceptor_.set_option(asio::socket_base::reuse_address(true));
    acceptor_.bind(endpoint);
    acceptor_.listen(asio::socket_base::max_listen_connections);
    Accept();
  }

  ~Impl() { Shutdown(std::chrono::milliseconds(0)); }

  std::vector<ControlAction> Poll(const std::function<DaemonState()>& state,
                                  std::optional<std::chrono::milliseconds> wait) {
    const auto start = std::chrono::steady_clock::now();
    if (!wait && start - last_poll_ < std::chrono::duration<double>(params_.poll_interval_s)) {
      return {};
    }
    last_poll_ = start;
    state_fn_ = &state;
    state_.reset();
    actions_.clear();
    if (io_.stopped()) io_.restart();
    std::size_t ran = 0;
    if (wait && io_.run_one_for(*wait) > 0) ++ran;
    const auto served = std::chrono::steady_clock::now();
    const auto budget = std::chrono::duration<double>(params_.poll_budget_s);
    while (ran < params_.max_handlers_per_poll &&
           (ran == 0 || std::chrono::steady_clock::now() - served < budget) && io_.poll_one() > 0) {
      ++ran;
    }
    state_fn_ = nullptr;
    state_.reset();
    return std::move(actions_);
  }

  // The handler's answer to a parsed request; 503 outside Poll (while shutting down).
  Response Handle(const Request& request) {
    ++stats_.requests;
    if (state_fn_ == nullptr || !*state_fn_) return ErrorResponse(503, "shutting down");
    if (!state_) state_ = (*state_fn_)();
    HandlerResult result = HandleRequest(request, *state_, options_);
    if (result.action) actions_.push_back(*result.action);
    return std::move(result.response);
  }

  void Shutdown(std::chrono::milliseconds wait);

  void Register(Connection* c) { connections_.insert(c); }
  void Unregister(Connection* c) { connections_.erase(c); }
  // With max_connections open: closes the one waiting longest for its request when it has
  // waited evict_after_s; false when none has (the newcomer is then turned away).
  bool EvictOne();
  [[nodiscard]] std::size_t OpenConnections() const;

  const EndpointParams& params() const { return params_; }
  ServerStats& stats() { return stats_; }
  int& writes_in_flight() { return writes_in_flight_; }
  asio::io_context& io() { return io_; }
  int port() const { return acceptor_port_; }
  void set_port() { acceptor_port_ = acceptor_.local_endpoint().port(); }

 private:
  void Accept();

  EndpointParams params_;
  HandlerOptions options_;
  asio::io_context io_;
  tcp::acceptor acceptor_;
  int acceptor_port_{0};
  std::unordered_set<Connection*> connections_;
  ServerStats stats_;
  int writes_in_flight_{0};
  std::chrono::steady_clock::time_point last_poll_{};
  const std::function<DaemonState()>* state_fn_{nullptr};
  std::optional<DaemonState> state_;  // Built at most once per Poll.
  std::vector<ControlAction> actions_;
};

namespace {

std::string Lower(beast::string_view s) {
  std::string out(s.data(), s.size());
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

// One client: read a request (bounded in size and time), answer it, repeat while the client
// keeps the connection alive. Every pending operation holds a shared_ptr to it.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(tcp::socket socket, Server::Impl& server)
      : stream_(std::move(socket)), server_(server), deadline_(stream_.get_executor()) {
    server_.Register(this);
  }
  ~Connection() { server_.Unregister(this); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void Start() { Read(); }

  void Close() {
    if (closed_) return;
    closed_ = true;
    deadline_.cancel();
    boost::system::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.close();
  }
  [[nodiscard]] bool closed() const { return closed_; }
  // Since when it has been waiting for a request; nullopt while it writes, drains or closed.
  [[nodiscard]] std::optional<std::chrono::steady_clock::time_point> waiting_since() const {
    if (closed_ || !reading_) return std::nullopt;
    return read_started_;
  }
  // Draining after its last response: nothing left to serve, so it makes room first.
  [[nodiscard]] bool lingering() const { return lingering_ && !closed_; }

 private:
  std::chrono::steady_clock::duration Timeout() const {
    return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(server_.params().read_timeout_s));
  }

  // One deadline per phase (reading a request, writing its answer, draining after an error),
  // on a timer of our own: tcp_stream's timeout is checked only while a read waits, so a client
  // whose next byte is always already there when the read starts would never meet it.
  void ArmDeadline() {
    const std::uint64_t phase = ++phase_;
    deadline_.expires_after(Timeout());
    deadline_.async_wait([self = shared_from_this(), phase](const boost::system::error_code& e) {
      if (e || phase != self->phase_ || self->closed_) return;
      ++self->server_.stats().timeouts;
      self->Close();
    });
  }

  void Read() {
    reading_ = true;
    read_started_ = std::chrono::steady_clock::now();
    parser_.emplace();
    parser_->body_limit(server_.params().body_limit_bytes);
    parser_->header_limit(static_cast<std::uint32_t>(
        std::min<std::size_t>(server_.params().header_limit_bytes, UINT32_MAX)));
    ArmDeadline();
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code error, std::size_t) { self->OnRead(error); });
  }

  void OnRead(beast::error_code error) {
    reading_ = false;
    if (error == http::error::end_of_stream || error == asio::error::operation_aborted) {
      Close();
      return;
    }
    if (error == http::error::body_limit) {
      Reject(413, "body: expected at most " + std::to_string(server_.params().body_limit_bytes) +
                      " bytes");
      return;
    }
    if (error == http::error::header_limit) {
      Reject(431, "header: expected at most " +
                      std::to_string(server_.params().header_limit_bytes) + " bytes");
      return;
    }
    if (error) {
      // A client that closed mid-request gets no answer; any other HTTP error is malformed
      // input; anything else (a reset) ends the connection.
      const bool http_error =
          error.category() == http::make_error_code(http::error::bad_method).category();
      if (http_error && error != http::error::partial_message) {
        Reject(400, "malformed HTTP request: " + error.message());
      } else {
        Close();
      }
      return;
    }

    const http::request<http::string_body>& message = parser_->get();
    Request request;
    request.method = std::string(message.method_string());
    request.target = std::string(message.target());
    request.body = message.body();
    for (const auto& field : message) {
      request.headers[Lower(field.name_string())] = std::string(field.value());
    }
    // A response to HEAD carries a body here (a 405), so the connection ends with it rather
    // than leave the client to misread the next response.
    Write(server_.Handle(request), message.keep_alive() && request.method != "HEAD");
  }

  void Reject(int status, const std::string& why) {
    ++server_.stats().bad_requests;
    Write(ErrorResponse(status, why), false);
  }

  void Write(const Response& response, bool keep_alive) {
    response_ = {};
    response_.version(11);
    response_.result(static_cast<unsigned>(response.status));
    response_.set(http::field::server, "mergemu");
    response_.set(http::field::content_type, response.content_type);
    if (!response.allow.empty()) response_.set(http::field::allow, response.allow);
    response_.body() = response.body;
    response_.keep_alive(keep_alive);
    response_.prepare_payload();
    ArmDeadline();
    ++server_.writes_in_flight();
    http::async_write(
        stream_, response_,
        [self = shared_from_this(), keep_alive](beast::error_code error, std::size_t) {
          --self->server_.writes_in_flight();
          if (error) {
            self->Close();
          } else if (keep_alive) {
            self->Read();
          } else {
            self->Linger();
          }
        });
  }

  // Closing a socket with unread input resets the connection, which can destroy the response
  // before the client reads it (a 413 sent while the body is still arriving): the sending side
  // is shut down and input discarded until the client closes, the timeout, or a byte cap.
  void Linger() {
    lingering_ = true;
    boost::system::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
    ArmDeadline();
    Discard();
  }

  void Discard() {
    stream_.async_read_some(asio::buffer(scratch_),
                            [self = shared_from_this()](beast::error_code error, std::size_t n) {
                              self->discarded_bytes_ += n;
                              if (error || self->discarded_bytes_ > kMaxDiscardedBytes) {
                                self->Close();
                                return;
                              }
                              self->Discard();
                            });
  }

  static constexpr std::size_t kMaxDiscardedBytes = 1 << 20;

  beast::tcp_stream stream_;
  std::array<char, 4096> scratch_{};
  std::size_t discarded_bytes_{0};
  Server::Impl& server_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  http::response<http::string_body> response_;
  // After stream_, whose executor it uses.
  asio::steady_timer deadline_;
  std::uint64_t phase_{0};  // Which ArmDeadline the pending wait belongs to.
  bool closed_{false};
  bool reading_{false};
  bool lingering_{false};
  std::chrono::steady_clock::time_point read_started_{};
};

}  // namespace

void Server::Impl::Accept() {
  acceptor_.async_accept([this](boost::system::error_code error, tcp::socket socket) {
    if (error == asio::error::operation_aborted || !acceptor_.is_open()) return;
    if (!error) {
      ++stats_.accepted;
      if (OpenConnections() >= params_.max_connections && !EvictOne()) {
        ++stats_.rejected;
        boost::system::error_code ignored;
        socket.close(ignored);
      } else {
        std::make_shared<Connection>(std::move(socket), *this)->Start();
      }
    }
    // An accept error (too many open files) drops that client only; accepting goes on.
    Accept();
  });
}

std::size_t Server::Impl::OpenConnections() const {
  return static_cast<std::size_t>(std::count_if(connections_.begin(), connections_.end(),
                                                [](const Connection* c) { return !c->closed(); }));
}

bool Server::Impl::EvictOne() {
  Connection* oldest = nullptr;
  std::chrono::steady_clock::time_point oldest_since{};
  for (Connection* c : connections_) {
    if (c->lingering()) {
      c->Close();
      ++stats_.evicted;
      return true;
    }
    const auto since = c->waiting_since();
    if (since && (oldest == nullptr || *since < oldest_since)) {
      oldest = c;
      oldest_since = *since;
    }
  }
  const auto waited = std::chrono::steady_clock::now() - oldest_since;
  if (oldest == nullptr || waited < std::chrono::duration<double>(params_.evict_after_s)) {
    return false;
  }
  // Its pending read completes as aborted on a later poll and releases it.
  oldest->Close();
  ++stats_.evicted;
  return true;
}

void Server::Impl::Shutdown(std::chrono::milliseconds wait) {
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  const auto deadline = std::chrono::steady_clock::now() + wait;
  if (io_.stopped()) io_.restart();
  while (writes_in_flight_ > 0 && std::chrono::steady_clock::now() < deadline) {
    if (io_.run_one_until(deadline) == 0) break;
  }
  const std::vector<Connection*> open(connections_.begin(), connections_.end());
  for (Connection* c : open) c->Close();
  // The aborted operations complete now and release their connections.
  io_.restart();
  io_.poll();
}

Server::Server(EndpointParams params) : impl_(std::make_unique<Impl>(std::move(params))) {
  impl_->set_port();
}

Server::~Server() = default;

std::vector<ControlAction> Server::Poll(const std::function<DaemonState()>& state) {
  return impl_->Poll(state, std::nullopt);
}

std::vector<ControlAction> Server::Poll(const DaemonState& state) {
  return impl_->Poll([&state] { return state; }, std::nullopt);
}

std::vector<ControlAction> Server::PollFor(const std::function<DaemonState()>& state,
                                           std::chrono::milliseconds wait) {
  return impl_->Poll(state, wait);
}

void Server::Shutdown(std::chrono::milliseconds wait) { impl_->Shutdown(wait); }

int Server::port() const { return impl_->port(); }

const ServerStats& Server::stats() const { return impl_->stats(); }

boost::asio::io_context& Server::io_context() { return impl_->io(); }

}  // namespace mergemu::endpoint
