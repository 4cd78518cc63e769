// Demand as configuration: the Poisson rates of a scenario's main-road and ramp flows (config
// section "demand", `mergemu run --main-flow/--ramp-flow`). The daemon reads the scenario's
// route file, checks each requested rate against what SUMO can insert, and writes a route file
// for the run with the rates in place (passed to SUMO with --route-files and recorded in the
// summary). docs/daemon.md, "Demand".
//
// Insertion limit. SUMO inserts a vehicle at the start of its lane only when the gap to the one
// ahead is at least minGap plus the car-following model's secure gap, which at equal speeds is
// v tau (Krauss). At departure speed v (lane speed times the mean speed factor) consecutive
// fronts are then at least length + minGap + v tau apart, so no flow can exceed
//
//     q_max = v / (length + minGap + v tau)   [veh/s].
//
// Bronx main road: v = 30 m/s, length 5 m, minGap 45 m, tau 0.1 s: q_max = 0.566 veh/s; ramp:
// v = 22.5 m/s, 5 m, 15 m, tau 1 s: 0.529 veh/s. A Poisson flow close to q_max queues at
// insertion (SUMO's "waiting" vehicles), which the served-demand figures count as due.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace mergemu::config {

// Presets of the main road's rate (veh/s), docs/daemon.md.
inline constexpr double kSparseMainFlowVps = 0.2;    // 720 veh/h, the scenario's own.
inline constexpr double kModerateMainFlowVps = 0.3;  // 1,080 veh/h.
inline constexpr double kPeakMainFlowVps = 0.4;      // 1,440 veh/h (peak is 0.4-0.5).

struct DemandConfig {
  // nullopt: the scenario's own rate. Set: a Poisson rate in veh/s, 0 removes the flow.
  std::optional<double> main_flow_vps;
  std::optional<double> ramp_flow_vps;
  std::string main_flow_id{"main"};  // The <flow> ids in the scenario's route file.
  std::string ramp_flow_id{"ramp"};
  // Where each rate came from, for messages ("demand.main_flow_vps" or "--main-flow").
  std::string main_flow_source{"demand.main_flow_vps"};
  std::string ramp_flow_source{"demand.ramp_flow_vps"};
};

void FromJson(const nlohmann::json& j, const std::string& path, DemandConfig& out);
[[nodiscard]] nlohmann::json ToJson(const DemandConfig& d);

// q_max above; 0 when the inputs are not positive and finite.
[[nodiscard]] double InsertionLimitVps(double length_m, double min_gap_m, double tau_s,
                                       double speed_mps);

// One flow of the route file as SUMO will run it.
struct FlowDemand {
  std::string id;
  double rate_vps{0.0};  // Poisson rate (period="exp(rate)").
  double begin_s{0.0};
  double end_s{0.0};
  double limit_vps{0.0};  // q_max of its vehicle type on its first lane.
  double depart_speed_mps{0.0};
};

// The run's demand: the route file written for it and its two flows.
struct RunDemand {
  std::string source_route_file;  // The scenario's.
  std::string route_text;         // With the configured rates.
  FlowDemand main;
  FlowDemand ramp;
  // Vehicles the flow is expected to insert over [start, start + duration]: rate times the
  // overlap with [begin, end].
  [[nodiscard]] static double Due(const FlowDemand& f, double start_s, double duration_s);
};

// Reads the scenario's route and network files named in `sumocfg`, applies the configured
// rates and checks them. Throws ConfigError naming the flag or key (its source) for a rate that
// is negative, not finite or above q_max, or a flow id the route file lacks; nullopt when the
// route file has neither flow and none was configured (a scenario without Poisson flows).
[[nodiscard]] std::optional<RunDemand> PrepareDemand(const std::string& sumocfg,
                                                     const DemandConfig& demand);

// Checks a rate on its own (negative or not finite), naming `source`.
void CheckFlowValue(double rate_vps, const std::string& source);

[[nodiscard]] nlohmann::json ToJson(const RunDemand& d, double start_s, double duration_s);

}  // namespace mergemu::config
