#include "mergemu/config/config.hpp"

#include <fstream>
#include <sstream>

#include "mergemu/config/coordinator_json.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"

namespace mergemu::config {

void ApplyJson(const nlohmann::json& j, Config& config) {
  ObjectReader r(j, "");
  if (const auto* v = r.Find("controller")) FromJson(*v, "controller", config.controller);
  if (const auto* v = r.Find("horizon")) FromJson(*v, "horizon", config.horizon);
  if (const auto* v = r.Find("acceleration_bounds")) {
    FromJson(*v, "acceleration_bounds", config.acceleration_bounds);
  }
  if (const auto* v = r.Find("optimizer")) FromJson(*v, "optimizer", config.optimizer);
  if (const auto* v = r.Find("coordinator")) FromJson(*v, "coordinator", config.coordinator);
  if (const auto* v = r.Find("scenario")) FromJson(*v, "scenario", config.scenario);
  if (const auto* v = r.Find("sumo")) FromJson(*v, "sumo", config.sumo);
  if (const auto* v = r.Find("loop")) FromJson(*v, "loop", config.loop);
  if (const auto* v = r.Find("run")) FromJson(*v, "run", config.run);
  if (const auto* v = r.Find("endpoint")) FromJson(*v, "endpoint", config.endpoint);
  if (const auto* v = r.Find("demand")) FromJson(*v, "demand", config.demand);
  r.Finish();
}

Config LoadConfig(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError("config file", file, "a readable file");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseConfig(text.str(), file);
}

Config ParseConfig(const std::string& text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for numbers beyond double (1e999).
    throw ConfigError("config file", file, std::string("valid JSON (") + e.what() + ")");
  }
  Config config;
  ApplyJson(j, config);
  return config;
}

nlohmann::json ToJson(const Config& config) {
  return {{"controller", ToJson(config.controller)},
          {"horizon", ToJson(config.horizon)},
          {"acceleration_bounds", ToJson(config.acceleration_bounds)},
          {"optimizer", ToJson(config.optimizer)},
          {"coordinator", ToJson(config.coordinator)},
          {"scenario", ToJson(config.scenario)},
          {"sumo", ToJson(config.sumo)},
          {"loop", ToJson(config.loop)},
          {"run", ToJson(config.run)},
          {"endpoint", ToJson(config.endpoint)},
          {"demand", ToJson(config.demand)}};
}

}  // namespace mergemu::config
