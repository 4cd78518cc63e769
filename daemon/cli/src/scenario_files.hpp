// Where a run's files are: paths relative to the config file, and the scenario's .sumocfg
// (scenario.sumocfg, or a scenario the build made). Shared by `run` and `check-scenario`.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "mergemu/config/run_json.hpp"

namespace mergemu::cli {

// A relative path from the config file's directory when it exists there, else as given.
[[nodiscard]] std::string ResolvePath(const std::string& path,
                                      const std::optional<std::filesystem::path>& config_dir);

// scenario.sumocfg when set (ConfigError naming it when missing), else
// $MERGEMU_SCENARIO_DIR/<name>/<name>.sumocfg or <executable dir>/scenarios/<name>/<name>.sumocfg
// (ConfigError naming scenario.name and the places looked in).
[[nodiscard]] std::string FindScenario(const config::ScenarioConfig& s,
                                       const std::optional<std::filesystem::path>& config_dir);

}  // namespace mergemu::cli
