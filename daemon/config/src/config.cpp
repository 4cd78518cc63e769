#include "mergemu/config/config.hpp"

#include <fstream>
#include <sstream>

#include "mergemu/config/json_archive.hpp"

namespace mergemu::config {

void ApplyJson(const nlohmann::json& j, Config& config) { JsonReadArchive::Read(j, "", config); }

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

}  // namespace mergemu::config
