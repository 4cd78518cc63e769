#include "mergemu/config/endpoint_json.hpp"

namespace mergemu::config {

nlohmann::json ToJson(const EndpointConfig& e) {
  nlohmann::json j = JsonWriteArchive::Write(e);
  j["token"] = e.params.token.empty() ? "" : "<hidden>";
  return j;
}

}  // namespace mergemu::config
