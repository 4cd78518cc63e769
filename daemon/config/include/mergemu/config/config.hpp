// The project's configuration: one struct per section, defaults in the structs, loaded from a
// JSON file whose keys override the defaults. Unknown keys, wrong types and out-of-range values
// stop the load with a ConfigError naming the JSON path and the value. Each section's keys are
// its struct's field names (its Serialize); docs/model.md lists them.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/common/name_value.hpp"
#include "mergemu/config/demand.hpp"
#include "mergemu/config/endpoint_json.hpp"
#include "mergemu/config/run_json.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/model/params.hpp"
#include "mergemu/runtime/params.hpp"

namespace mergemu::config {

struct Config {
  model::ControllerParams controller;
  model::HorizonOptions horizon;
  model::AccelBounds acceleration_bounds;
  model::OptimizerOptions optimizer;
  coordinator::CoordinatorParams coordinator;  // The on-ramp coordinator (docs/coordinator.md).
  // A co-simulation run (docs/daemon.md).
  ScenarioConfig scenario;
  SumoConfig sumo;
  runtime::LoopParams loop;
  RunOptions run;
  DemandConfig demand;      // The scenario's flow rates (docs/daemon.md, "Demand").
  EndpointConfig endpoint;  // The status and control endpoint (docs/service.md).

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(controller));
    a->Visit(MERGEMU_NVP(horizon));
    a->Visit(MERGEMU_NVP(acceleration_bounds));
    a->Visit(MERGEMU_NVP(optimizer));
    a->Visit(MERGEMU_NVP(coordinator));
    a->Visit(MERGEMU_NVP(scenario));
    a->Visit(MERGEMU_NVP(sumo));
    a->Visit(MERGEMU_NVP(loop));
    a->Visit(MERGEMU_NVP(run));
    a->Visit(MERGEMU_NVP(demand));
    a->Visit(MERGEMU_NVP(endpoint));
  }
};

// Applies the sections present in `j` over `config`.
void ApplyJson(const nlohmann::json& j, Config& config);

// Reads and parses FILE (ConfigError with path "FILE" when it is missing or malformed) and
// applies it over the defaults.
[[nodiscard]] Config LoadConfig(const std::string& file);
// As LoadConfig, from the file's text; `file` names it in errors.
[[nodiscard]] Config ParseConfig(const std::string& text, const std::string& file);

// The whole config as JSON (every section, every value; the endpoint's token hidden), for
// output metadata: ToJson(config) of json_archive.hpp.

}  // namespace mergemu::config
