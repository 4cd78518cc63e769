// JSON mappings of a co-simulation run: the scenario, how SUMO is reached, the loop's
// parameters and the run's own options (the gain policy is coordinator.gain); and the run's outputs
// (trajectory rows as CSV, merge records and the summary as JSON).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/switchable_policy.hpp"
#include "mergemu/sumo/options.hpp"

namespace mergemu::config {

// Which SUMO network runs. `sumocfg`, when set, wins; otherwise `name` is looked up among the
// scenarios the build made (<build>/scenarios/<name>/<name>.sumocfg).
struct ScenarioConfig {
  std::string name{"bronx_river_parkway"};
  std::string sumocfg;  // Relative paths are taken from the config file's directory.
  runtime::RoadLayout road;
};

// How SUMO is started or joined.
struct SumoConfig {
  sumo::Backend backend{sumo::Backend::kLibtraci};
  // Attach to a running sumo on attach.host:attach.port instead of launching one (libtraci).
  bool attach{false};
  sumo::AttachOptions attach_options;
  sumo::LaunchOptions launch;  // config_file and seed are filled from scenario and run.
};

struct RunOptions {
  double duration_s{600.0};  // Simulated seconds from the start.
  std::uint64_t seed{42};    // SUMO's --seed and the terminal-speed draws.
  std::string out_dir{"runs/latest"};
  bool write_trajectories{true};
  [[nodiscard]] bool IsValid(std::string* message) const;
};

void FromJson(const nlohmann::json& j, const std::string& path, ScenarioConfig& out);
void FromJson(const nlohmann::json& j, const std::string& path, SumoConfig& out);
void FromJson(const nlohmann::json& j, const std::string& path, RunOptions& out);
void FromJson(const nlohmann::json& j, const std::string& path, runtime::LoopParams& out);

[[nodiscard]] nlohmann::json ToJson(const ScenarioConfig& s);
[[nodiscard]] nlohmann::json ToJson(const SumoConfig& s);
[[nodiscard]] nlohmann::json ToJson(const RunOptions& r);
[[nodiscard]] nlohmann::json ToJson(const runtime::LoopParams& l);

// Outputs.
inline constexpr const char* kTrajectoryHeader =
    "t,vehicle,road,position,speed,accel_cmd,mu,edge,lane,lane_position,x,y";
void WriteTrajectoryRow(std::ostream& csv, const runtime::TrajectoryRow& row);
[[nodiscard]] nlohmann::json ToJson(const runtime::MergeRecord& r);
[[nodiscard]] nlohmann::json ToJson(const runtime::RunMetrics& m);
[[nodiscard]] nlohmann::json ToJson(const runtime::VehicleMetrics& v);

// summary.json: what a run was (meta), how it ended, its metrics, the policy switches, the
// endpoint's counters when it served one, and every vehicle's figures (docs/daemon.md).
struct RunMeta {
  std::string mergemu_git_revision;
  std::string sumo_version;
  sumo::Backend backend{sumo::Backend::kLibtraci};
  bool attached{false};
  std::string scenario;
  std::string sumocfg;
  std::string config_hash;                  // "fnv1a64:..." of the canonical config dump.
  std::optional<std::string> weights;       // The network's file, when one was loaded.
  std::optional<std::string> weights_hash;  // Its content hash.
  std::string policy;                       // The first policy's name and label.
  std::string policy_label;
  std::uint64_t seed{0};
  double step_length_s{0.0};
  double duration_s{0.0};
  nlohmann::json config;  // The whole config as run.
};
struct EndpointSummary {
  std::string address;
  std::uint64_t accepted{0};
  std::uint64_t rejected{0};
  std::uint64_t requests{0};
  std::uint64_t bad_requests{0};
  std::uint64_t timeouts{0};
  double serving_wall_s{0.0};
};
struct RunSummary {
  bool complete{false};
  std::string stop_reason;
  double reached_time_s{0.0};
  RunMeta meta;
  runtime::RunMetrics metrics;
  std::vector<runtime::PolicySwitch> policy_switches;
  std::optional<EndpointSummary> endpoint;
  std::vector<runtime::VehicleMetrics> vehicles;
};
[[nodiscard]] nlohmann::json ToJson(const RunMeta& m);
[[nodiscard]] nlohmann::json ToJson(const RunSummary& s);

}  // namespace mergemu::config
