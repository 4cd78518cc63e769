// JSON mapping of the status and control endpoint's section (docs/service.md):
//   "endpoint": {"enabled": false, "host": "127.0.0.1", "port": 0, "token": "",
//                "body_limit_bytes": 65536, "header_limit_bytes": 8192, "read_timeout_s": 5,
//                "max_connections": 64, "max_handlers_per_poll": 64, "poll_budget_s": 5e-5,
//                "poll_interval_s": 1e-3}
// `mergemu run --listen HOST:PORT` enables it and sets host and port.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/endpoint/server.hpp"

namespace mergemu::config {

struct EndpointConfig {
  bool enabled{false};
  endpoint::EndpointParams params;
};

// Reads the keys over `out`, rejects unknown ones and validates (a non-loopback host without a
// token is "endpoint.token = \"\": expected a token when host = ... is not a loopback address").
void FromJson(const nlohmann::json& j, const std::string& path, EndpointConfig& out);

// The token is never written out: it reads "<hidden>" when set, "" when not.
[[nodiscard]] nlohmann::json ToJson(const EndpointConfig& e);

}  // namespace mergemu::config
