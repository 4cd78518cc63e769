// Fuzz target: any bytes as what a client sends on one connection. They go through Beast's
// request parser with the server's limits (daemon/endpoint/src/server.cpp), request after
// request as on a kept-alive connection; each complete request is turned into an
// endpoint::Request as the server does and answered by endpoint::HandleRequest with a fixed
// DaemonState and a token. HandleRequest promises never to throw: any exception, a sanitizer
// report or a broken property is a finding. Properties of a response: a status in [200, 600),
// a JSON body when it says application/json, an Allow field exactly on a 405, and an action
// only with a 200.
#include <algorithm>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>

#include <boost/asio/buffer.hpp>
#include <boost/beast/core/error.hpp>
#include <boost/beast/http/error.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/string_body.hpp>
#include <nlohmann/json.hpp>

#include "mergemu/endpoint/handler.hpp"
#include "mergemu/endpoint/server.hpp"

namespace {

namespace http = boost::beast::http;
using mergemu::endpoint::DaemonState;
using mergemu::endpoint::HandlerOptions;
using mergemu::endpoint::Response;

constexpr int kMaxRequestsPerInput = 8;

DaemonState State() {
  DaemonState s;
  s.time_s = 12.5;
  s.steps_per_second = 830.0;
  s.vehicles_by_road = {{"main", 4}, {"ramp", 1}};
  s.merges = 3;
  // SUMO's ids are any bytes: quotes, a backslash, a line feed, bytes that are not UTF-8.
  s.mu_by_vehicle = {{"main.0", 0.5},
                     {"odd \"id\"\\\n", std::numeric_limits<double>::quiet_NaN()},
                     {"ramp.\xff", 0.25}};
  s.policy = "fixed:0.5";
  s.last_errors = {"vehicle ramp.2 vanished"};
  return s;
}

std::string Lower(boost::beast::string_view s) {
  std::string out(s.data(), s.size());
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

void Check(const Response& r, bool has_action) {
  if (r.status < 200 || r.status >= 600) std::abort();
  if (r.content_type == "application/json" &&
      nlohmann::json::parse(r.body, nullptr, false).is_discarded()) {
    std::abort();
  }
  if ((r.status == 405) != !r.allow.empty()) std::abort();
  if (has_action && r.status != 200) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const DaemonState state = State();
  static const mergemu::endpoint::EndpointParams limits;
  const HandlerOptions options{"s3cret"};
  std::size_t offset = 0;
  for (int n = 0; n < kMaxRequestsPerInput && offset < size; ++n) {
    http::request_parser<http::string_body> parser;
    parser.body_limit(limits.body_limit_bytes);
    parser.header_limit(static_cast<std::uint32_t>(limits.header_limit_bytes));
    boost::beast::error_code error;
    // All the bytes are there at once; the end of the input is the client closing.
    while (!parser.is_done() && offset < size) {
      const std::size_t used = parser.put(boost::asio::buffer(data + offset, size - offset), error);
      offset += used;
      if (error == http::error::need_more && used > 0) error = {};
      if (error) break;
    }
    if (error == http::error::need_more) error = {};
    if (!error && !parser.is_done()) parser.put_eof(error);
    if (error) {
      // The server answers these itself (400, 413, 431) and closes.
      Check(mergemu::endpoint::ErrorResponse(400, "malformed HTTP request: " + error.message()),
            false);
      return 0;
    }
    const http::request<http::string_body>& message = parser.get();
    mergemu::endpoint::Request request;
    request.method = std::string(message.method_string());
    request.target = std::string(message.target());
    request.body = message.body();
    for (const auto& field : message) {
      request.headers[Lower(field.name_string())] = std::string(field.value());
    }
    const mergemu::endpoint::HandlerResult result =
        mergemu::endpoint::HandleRequest(request, state, options);
    Check(result.response, result.action.has_value());
    if (!message.keep_alive()) return 0;
  }
  return 0;
}
