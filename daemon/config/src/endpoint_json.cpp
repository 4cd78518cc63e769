#include "mergemu/config/endpoint_json.hpp"

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using nlohmann::json;

namespace {

// A size field: an integer >= 0 (IsValid rejects the zeros that make no sense).
void ReadSize(ObjectReader& r, const char* key, std::size_t& field) {
  long wide = static_cast<long>(field);
  r.Read(key, wide);
  if (wide < 0) throw ConfigError(r.PathOf(key), std::to_string(wide), "an integer >= 0");
  field = static_cast<std::size_t>(wide);
}

}  // namespace

void FromJson(const json& j, const std::string& path, EndpointConfig& out) {
  ObjectReader r(j, path);
  r.Read("enabled", out.enabled);
  endpoint::EndpointParams& p = out.params;
  r.Read("host", p.host);
  r.Read("port", p.port);
  r.Read("token", p.token);
  ReadSize(r, "body_limit_bytes", p.body_limit_bytes);
  ReadSize(r, "header_limit_bytes", p.header_limit_bytes);
  r.Read("read_timeout_s", p.read_timeout_s);
  ReadSize(r, "max_connections", p.max_connections);
  ReadSize(r, "max_handlers_per_poll", p.max_handlers_per_poll);
  r.Read("poll_budget_s", p.poll_budget_s);
  r.Read("poll_interval_s", p.poll_interval_s);
  r.Finish();
  std::string message;
  ThrowIfInvalid(p.IsValid(&message), path, message);
}

json ToJson(const EndpointConfig& e) {
  const endpoint::EndpointParams& p = e.params;
  return {{"enabled", e.enabled},
          {"host", p.host},
          {"port", p.port},
          {"token", p.token.empty() ? "" : "<hidden>"},
          {"body_limit_bytes", p.body_limit_bytes},
          {"header_limit_bytes", p.header_limit_bytes},
          {"read_timeout_s", p.read_timeout_s},
          {"max_connections", p.max_connections},
          {"max_handlers_per_poll", p.max_handlers_per_poll},
          {"poll_budget_s", p.poll_budget_s},
          {"poll_interval_s", p.poll_interval_s}};
}

}  // namespace mergemu::config
