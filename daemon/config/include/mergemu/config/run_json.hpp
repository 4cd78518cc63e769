// JSON mappings of a co-simulation run: the scenario, how SUMO is reached, the loop's
// parameters and the run's own options (the gain policy is coordinator.gain); and the run's outputs
// (trajectory rows as CSV, merge records and the summary as JSON).
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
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

// Outputs (docs/daemon.md). Every key and column is the field's name; each format has a version
// (1 was the unversioned format of earlier builds, with other names), and each writer has its
// reader here, which the plots and reports use.
inline constexpr int kSummaryFormatVersion = 2;
inline constexpr int kMergesFormatVersion = 2;        // In every record of merges.jsonl.
inline constexpr int kTrajectoriesFormatVersion = 2;  // In summary.json: the CSV stays plain.

// trajectories.csv: a header, then one row per vehicle and step; empty cells for NaN.
inline constexpr const char* kTrajectoryColumns[] = {
    "time_s", "vehicle", "road", "position_m", "speed_mps", "accel_cmd_mps2", "mu"};
inline constexpr const char* kTrajectoryHeader =
    "time_s,vehicle,road,position_m,speed_mps,accel_cmd_mps2,mu";
void WriteTrajectoryRow(std::ostream& csv, const runtime::TrajectoryRow& row);
// The rows of a trajectories.csv (of the vehicles `keep` accepts, when given), columns found by
// name. ConfigError naming FILE:LINE and the column for a bad header or cell.
[[nodiscard]] std::vector<runtime::TrajectoryRow> ReadTrajectoryCsv(
    const std::string& file, const std::function<bool(std::string_view vehicle)>& keep = {});

// merges.jsonl: one record per line, each with "format_version".
[[nodiscard]] nlohmann::json ToJson(const runtime::MergeRecord& r);
// Strict: the format version, every key present, no other key; null reads as NaN (or an empty
// gap). ConfigError naming `where` and the key.
[[nodiscard]] runtime::MergeRecord MergeRecordFromJson(const nlohmann::json& j,
                                                       const std::string& where);
// Every record of FILE; a torn last line (a run killed while writing it) is left out.
[[nodiscard]] std::vector<runtime::MergeRecord> ReadMergeRecords(const std::string& file);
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
