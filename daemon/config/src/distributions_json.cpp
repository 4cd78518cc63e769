#include "mergemu/config/distributions_json.hpp"

#include "json_values.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"

namespace mergemu::config {

using detail::Required;
using nlohmann::json;

json ToJson(const net::ZoneDistribution& d) {
  if (const auto* box = std::get_if<model::BoxDistribution>(&d)) {
    json j = ToJson(*box);
    j["kind"] = "box";
    return j;
  }
  json j = ToJson(std::get<net::MergeDistribution>(d));
  j["kind"] = "merge";
  return j;
}

net::ZoneDistribution ZoneDistributionFromJson(const json& j, const std::string& path) {
  if (!j.is_object()) throw ConfigError(path, Show(j), "a JSON object");
  const auto kind = j.find("kind");
  if (kind == j.end())
    throw ConfigError(JoinPath(path, "kind"), "(missing)", "\"box\" or \"merge\"");
  json fields = j;
  fields.erase("kind");
  if (*kind == "box") {
    model::BoxDistribution box;
    FromJson(fields, path, box);
    return box;
  }
  if (*kind == "merge") {
    net::MergeDistribution merge;
    FromJson(fields, path, merge);
    return merge;
  }
  throw ConfigError(JoinPath(path, "kind"), Show(*kind), "\"box\" or \"merge\"");
}

std::map<std::string, net::ZoneDistribution> LoadDistributions(const std::string& file) {
  const std::string text =
      ReadBoundedFile("distributions file", file, kDistributionsFileLimitBytes);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw ConfigError("distributions file", file, "valid JSON (" + LibraryMessage(e.what()) + ")");
  }
  ObjectReader r(j, "");
  const json& version = Required(r, "version", "1");
  if (version != 1) throw ConfigError("version", Show(version), "1");
  const json& list = Required(r, "distributions", "an object of named distributions");
  if (const json* comment = r.Find("comment"); comment != nullptr && !comment->is_string()) {
    throw ConfigError("comment", Show(*comment), "a string");
  }
  r.Finish();
  if (!list.is_object() || list.empty()) {
    throw ConfigError("distributions", Show(list), "a non-empty object of named distributions");
  }
  std::map<std::string, net::ZoneDistribution> out;
  for (const auto& [name, value] : list.items()) {
    out.emplace(name, ZoneDistributionFromJson(value, "distributions." + name));
  }
  return out;
}

net::ZoneDistribution LoadDistribution(const std::string& file, const std::string& name) {
  const auto all = LoadDistributions(file);
  const auto it = all.find(name);
  if (it == all.end()) {
    std::string names;
    for (const auto& [n, d] : all) names += (names.empty() ? "" : ", ") + n;
    throw ConfigError("--distribution", name, "a distribution of " + file + " (" + names + ")");
  }
  return it->second;
}

}  // namespace mergemu::config
