#include "mergemu/config/config.hpp"

#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_archive.hpp"

namespace mergemu::config {

void ApplyJson(const nlohmann::json& j, Config& config) { JsonReadArchive::Read(j, "", config); }

Config LoadConfig(const std::string& file) {
  return ParseConfig(ReadBoundedFile("config file", file, kConfigFileLimitBytes), file);
}

Config ParseConfig(const std::string& text, const std::string& file) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for numbers beyond double (1e999).
    throw ConfigError("config file", file, "valid JSON (" + LibraryMessage(e.what()) + ")");
  }
  Config config;
  ApplyJson(j, config);
  return config;
}

}  // namespace mergemu::config
