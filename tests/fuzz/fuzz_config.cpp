// Fuzz target: any bytes as the text of a config file. A ConfigError is the expected answer to
// bad input; any other exception, a sanitizer report or a broken property below is a finding.
// Properties of an accepted config: the checks `mergemu run` makes before SUMO starts answer
// with a message or not at all, and ToJson's output is accepted again and maps to itself.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/config/config.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/runtime/params.hpp"

namespace {

using mergemu::config::Config;
using mergemu::config::ConfigError;

// The run-start checks of daemon/cli/src/run.cpp that need no file system and no SUMO.
void RunStartChecks(Config cfg) {
  const mergemu::runtime::RuntimeParams params{cfg.controller, cfg.coordinator, cfg.scenario.road,
                                               cfg.loop};
  // A field error names its field and what was expected.
  const auto named = [](const std::optional<mergemu::common::FieldError>& error) {
    if (error && (error->field.empty() || error->expected.empty())) std::abort();
  };
  named(params.Validate());
  cfg.sumo.launch.config_file = "scenario.sumocfg";
  cfg.sumo.launch.seed = cfg.run.seed;
  named(cfg.sumo.launch.Validate());
  named(cfg.endpoint.params.Validate());
  try {
    mergemu::config::CheckMu(cfg.coordinator.gain.fixed_mu, "coordinator.gain.fixed_mu",
                             cfg.optimizer);
  } catch (const ConfigError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  Config cfg;
  try {
    cfg = mergemu::config::ParseConfig(text, "fuzz.json");
  } catch (const ConfigError& e) {
    if (e.path().empty() && e.value().empty()) std::abort();  // An error that names nothing.
    return 0;
  }
  RunStartChecks(cfg);
  // What the summary records as the run's config must read back as the same config.
  const nlohmann::json once = mergemu::config::ToJson(cfg);
  Config again;
  try {
    again = mergemu::config::ParseConfig(once.dump(), "round-trip.json");
  } catch (const ConfigError&) {
    std::abort();
  }
  if (mergemu::config::ToJson(again) != once) std::abort();
  return 0;
}
