// The status and control endpoint's config section (docs/service.md):
//   "endpoint": {"enabled": false, "host": "127.0.0.1", "port": 0, "token": "",
//                "body_limit_bytes": 65536, "header_limit_bytes": 8192, "read_timeout_s": 5,
//                "max_connections": 64, "evict_after_s": 0.25, "max_handlers_per_poll": 64,
//                "poll_budget_s": 5e-5, "poll_interval_s": 1e-3}
// `mergemu run --listen HOST:PORT` enables it and sets host and port.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/endpoint/server.hpp"

namespace mergemu::config {

struct EndpointConfig {
  bool enabled{false};
  endpoint::EndpointParams params;  // Its fields sit beside `enabled` in the section.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(enabled));
    params.Serialize(a);
  }
  // A non-loopback host without a token is
  // "token = \"\": expected a token when host = ... is not a loopback address".
  [[nodiscard]] std::optional<common::FieldError> Validate() const { return params.Validate(); }
};

// Every field, except that the token is never written out: it reads "<hidden>" when set, ""
// when not.
[[nodiscard]] nlohmann::json ToJson(const EndpointConfig& e);

}  // namespace mergemu::config
