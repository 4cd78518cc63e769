// The named distributions file of the mu network's data sets (config/distributions.json):
#pragma once

#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/config/json_archive.hpp"
#include "mergemu/net/distribution.hpp"

namespace mergemu::config {

// {"version": 1, "distributions": {NAME: {"kind": "box" | "merge", ...fields...}, ...}}; the
// fields are those of model::BoxDistribution or net::MergeDistribution (absent ones keep the
// struct defaults).
[[nodiscard]] nlohmann::json ToJson(const net::ZoneDistribution& d);  // With "kind".
[[nodiscard]] net::ZoneDistribution ZoneDistributionFromJson(const nlohmann::json& j,
                                                             const std::string& path);
[[nodiscard]] std::map<std::string, net::ZoneDistribution> LoadDistributions(
    const std::string& file);
// The one called `name`; ConfigError listing the names in the file when it is absent.
[[nodiscard]] net::ZoneDistribution LoadDistribution(const std::string& file,
                                                     const std::string& name);

}  // namespace mergemu::config
