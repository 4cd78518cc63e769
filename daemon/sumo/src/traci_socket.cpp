#include "traci_socket.hpp"

#include <fcntl.h>
#include <poll.h>

#include <algorithm>
#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <chrono>
#include <cstdio>
#include <sstream>

#include "traci_wire.hpp"

namespace mergemu::sumo::detail {
namespace {

using Clock = std::chrono::steady_clock;
using boost::asio::ip::tcp;
// The longest a wait goes without looking at the stop request.
constexpr std::chrono::milliseconds kSlice{100};

Clock::time_point Deadline(double timeout_s) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(std::max(0.0, timeout_s)));
}

std::string Seconds(double s) {
  std::ostringstream out;
  out << s << " s";
  return out.str();
}

}  // namespace

struct TraciSocket::Impl {
  boost::asio::io_context io;
  tcp::socket socket{io};

  // Waits until the descriptor is ready for `events`, the deadline passes (false, *timed_out) or
  // a stop is requested (false, *stopped).
  bool Wait(short events, Clock::time_point deadline, const StopRequested& stop, bool* timed_out,
            bool* stopped) {
    for (;;) {
      if (stop && stop()) {
        *stopped = true;
        return false;
      }
      const auto now = Clock::now();
      if (now >= deadline) {
        *timed_out = true;
        return false;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
      pollfd p{socket.native_handle(), events, 0};
      const int r = ::poll(&p, 1, static_cast<int>(std::min(left, kSlice).count()) + 1);
      if (r > 0) return true;  // Ready, or an error the next read or write reports.
    }
  }
};

TraciSocket::TraciSocket() : impl_(std::make_unique<Impl>()) {}
TraciSocket::~TraciSocket() { Close(); }

bool TraciSocket::is_open() const { return impl_->socket.is_open(); }

void TraciSocket::Close() {
  boost::system::error_code ignored;
  if (impl_->socket.is_open()) impl_->socket.close(ignored);
}

Status TraciSocket::Connect(const std::string& host, int port, double timeout_s,
                            const StopRequested& stop) {
  Close();
  peer_ = host + ":" + std::to_string(port);
  boost::system::error_code error;
  tcp::resolver resolver(impl_->io);
  const auto endpoints = resolver.resolve(host, std::to_string(port), error);
  if (error) return {StatusCode::kLaunchFailed, "cannot resolve " + host + ": " + error.message()};
  bool done = false;
  impl_->io.restart();
  boost::asio::async_connect(impl_->socket, endpoints,
                             [&](const boost::system::error_code& e, const tcp::endpoint&) {
                               error = e;
                               done = true;
                             });
  const auto deadline = Deadline(timeout_s);
  while (!done) {
    impl_->io.run_for(kSlice);
    if (done) break;
    const bool stopped = stop && stop();
    if (stopped || Clock::now() >= deadline) {
      Close();
      impl_->io.run();  // Lets the cancelled operation finish.
      if (stopped) return {StatusCode::kClosed, "stopped while connecting to " + peer_};
      return {StatusCode::kLaunchFailed, "cannot connect to sumo at " + peer_ +
                                             ": no connection within " + Seconds(timeout_s)};
    }
  }
  if (error) {
    Close();
    return {StatusCode::kLaunchFailed,
            "cannot connect to sumo at " + peer_ + ": " + error.message()};
  }
  impl_->socket.set_option(tcp::no_delay(true), error);
  impl_->socket.non_blocking(true, error);
  return {};
}

Status TraciSocket::Send(std::string_view message, double timeout_s) {
  const auto deadline = Deadline(timeout_s);
  std::size_t sent = 0;
  while (sent < message.size()) {
    boost::system::error_code error;
    sent += impl_->socket.write_some(
        boost::asio::buffer(message.data() + sent, message.size() - sent), error);
    if (error == boost::asio::error::would_block) {
      bool timed_out = false, stopped = false;
      if (!impl_->Wait(POLLOUT, deadline, {}, &timed_out, &stopped)) {
        return {StatusCode::kConnectionLost,
                peer_ + " took no request for " + Seconds(timeout_s) + " (the peer stalls)"};
      }
    } else if (error) {
      return {StatusCode::kConnectionLost, "writing to " + peer_ + ": " + error.message()};
    }
  }
  return {};
}

Status TraciSocket::Receive(std::string* body, std::size_t max_bytes, double timeout_s,
                            const StopRequested& stop, const std::string& what) {
  const auto deadline = Deadline(timeout_s);
  // Reads exactly n bytes into out; kOk, or a status saying how far it got.
  auto read_exact = [&](char* out, std::size_t n, const char* part) -> Status {
    std::size_t got = 0;
    while (got < n) {
      boost::system::error_code error;
      got += impl_->socket.read_some(boost::asio::buffer(out + got, n - got), error);
      if (!error) continue;
      if (error == boost::asio::error::would_block) {
        bool timed_out = false, stopped = false;
        if (impl_->Wait(POLLIN, deadline, stop, &timed_out, &stopped)) continue;
        if (stopped) return {StatusCode::kClosed, "stopped while waiting for " + what};
        return {StatusCode::kConnectionLost,
                peer_ + " sent " + (got == 0 ? std::string("nothing") : "only part") + " of " +
                    part + " of " + what + " within " + Seconds(timeout_s)};
      }
      if (error == boost::asio::error::eof) {
        return {StatusCode::kConnectionLost, peer_ + " closed the connection after " +
                                                 std::to_string(got) + " of " + std::to_string(n) +
                                                 " bytes of " + part + " of " + what};
      }
      return {StatusCode::kConnectionLost,
              "reading " + what + " from " + peer_ + ": " + error.message()};
    }
    return {};
  };
  unsigned char head[4];
  if (Status s = read_exact(reinterpret_cast<char*>(head), 4, "the length"); !s.Ok()) return s;
  const std::uint32_t length = traci::ReadLength(head);
  if (length <= 4 || length > max_bytes) {
    // Quote what came, with whatever else has arrived already: a peer that is not SUMO is
    // recognised by its first bytes.
    std::string seen(reinterpret_cast<const char*>(head), 4);
    char more[28];
    boost::system::error_code error;
    bool timed_out = false, stopped = false;
    if (impl_->Wait(POLLIN, Deadline(0.05), {}, &timed_out, &stopped)) {
      seen.append(more, impl_->socket.read_some(boost::asio::buffer(more), error));
    }
    const std::string_view prefix = "the answer to ";
    const std::string asked = what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what;
    return {StatusCode::kConnectionLost,
            peer_ + " answered " + asked + " with a message length of " + std::to_string(length) +
                " (TraCI expects more than 4 and at most " + std::to_string(max_bytes) +
                "): not a TraCI answer; it began \"" + QuoteBytes(seen) + "\""};
  }
  body->resize(length - 4);
  return read_exact(body->data(), body->size(), "the message");
}

int TraciSocket::Release() {
  boost::system::error_code error;
  impl_->socket.non_blocking(false, error);
  const int fd = impl_->socket.release(error);
  if (error) return -1;
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  return fd;
}

std::string QuoteBytes(std::string_view bytes, std::size_t limit) {
  std::string out;
  for (std::size_t k = 0; k < bytes.size() && k < limit; ++k) {
    const auto c = static_cast<unsigned char>(bytes[k]);
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      out.push_back(static_cast<char>(c));
    } else {
      char text[8];
      std::snprintf(text, sizeof text, "\\x%02x", c);
      out += text;
    }
  }
  if (bytes.size() > limit) out += "...";
  return out;
}

}  // namespace mergemu::sumo::detail
