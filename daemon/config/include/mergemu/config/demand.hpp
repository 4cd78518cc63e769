// Demand as configuration: the Poisson rates of a scenario's main-road and ramp flows (config
// section "demand", `mergemu run --main-flow/--ramp-flow`). The daemon reads the scenario's
// route file, checks each requested rate against what SUMO can insert, and writes a route file
// of its own for the run, with the rates in place, into the run's output folder (passed to SUMO
// with --route-files; the scenario's folder is never written). SUMO draws the Poisson arrivals
// from its --seed, which is the run's recorded seed, so a run is repeated by its seed and
// rates. docs/daemon.md, "Demand".
//
// Insertion limit. SUMO inserts a vehicle at the start of its lane only when the gap to the one
// ahead is at least minGap plus the car-following model's secure gap, which at equal speeds is
// v tau (Krauss). At departure speed v (the lane's speed times the vehicle type's mean speed
// factor) consecutive fronts are then at least length + minGap + v tau apart, so no flow can
// exceed
//
//     q_max = v / (length + minGap + v tau)   [veh/s].
//
// Bronx main road: v = 30 m/s, length 5 m, minGap 45 m, tau 0.1 s: q_max = 30 / 53 = 0.566
// veh/s; ramp: v = 22.5 m/s, 5 m, 15 m, tau 1 s: 22.5 / 42.5 = 0.529 veh/s. A Poisson flow
// close to q_max queues at insertion, so fewer vehicles enter than are due.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"

namespace mergemu::config {

struct DemandConfig {
  // Unset (null): the scenario's own rate. Set: a Poisson rate in veh/s; 0 removes the flow.
  std::optional<double> main_flow_vps;
  std::optional<double> ramp_flow_vps;
  std::string main_flow_id{"main"};  // The <flow> ids in the scenario's route file.
  std::string ramp_flow_id{"ramp"};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(main_flow_vps));
    a->Visit(MERGEMU_NVP(ramp_flow_vps));
    a->Visit(MERGEMU_NVP(main_flow_id));
    a->Visit(MERGEMU_NVP(ramp_flow_id));
  }
  // Rates finite and >= 0 when set, ids non-empty (the insertion limit needs the scenario:
  // PrepareDemand).
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
  [[nodiscard]] bool Configured() const { return main_flow_vps || ramp_flow_vps; }
};

// A rate on its own: nothing when finite and >= 0, else the error for `field`.
[[nodiscard]] std::optional<common::FieldError> CheckFlowRate(const std::string& field,
                                                              double rate_vps);

// q_max above; 0 when the speed is not positive or the spacing not positive and finite.
[[nodiscard]] double InsertionLimitVps(double length_m, double min_gap_m, double tau_s,
                                       double speed_mps);

// One flow of the route file as SUMO will run it.
struct FlowDemand {
  std::string id;
  double rate_vps{0.0};  // Poisson rate (period="exp(rate)"); NaN when the flow is not Poisson.
  double begin_s{0.0};
  double end_s{0.0};
  double limit_vps{0.0};  // q_max of its vehicle type at its departure speed.
  double depart_speed_mps{0.0};

  // Vehicles expected over [start, start + duration]: the rate times the overlap with
  // [begin, end] (the expectation of the Poisson count).
  [[nodiscard]] double Due(double start_s, double duration_s) const;
};

// The run's demand: its two flows and, when rates were configured, the route file written for it.
struct RunDemand {
  std::string source_route_file;  // The scenario's route file holding the flows.
  bool rewritten{false};          // True: route_text is the run's route file.
  std::string route_text;
  // The scenario's other route files, passed to SUMO beside the run's one.
  std::vector<std::string> other_route_files;
  FlowDemand main;
  FlowDemand ramp;
};

// How the rates' errors name their source: the config keys, or the flags that set them.
struct DemandSources {
  std::string main_flow{"demand.main_flow_vps"};
  std::string ramp_flow{"demand.ramp_flow_vps"};
};

// Reads the route and network files the `sumocfg` names, describes the two flows and applies
// the configured rates. With a rate set, throws ConfigError naming the flag or key for a rate
// above its flow's q_max, a flow id no route file holds, or files it cannot read. With none,
// only describes: nullopt when the files do not hold both flows or cannot be read. Bad fields
// (Validate) throw either way.
[[nodiscard]] std::optional<RunDemand> PrepareDemand(const std::string& sumocfg,
                                                     const DemandConfig& demand,
                                                     const DemandSources& sources = {});

// summary.json's "demand": the scenario's route file, whether it was rewritten, and per flow
// its id, rate (veh/s and veh/h), insertion limit, departure speed and vehicles due.
[[nodiscard]] nlohmann::json ToJson(const RunDemand& d, double start_s, double duration_s);

}  // namespace mergemu::config
