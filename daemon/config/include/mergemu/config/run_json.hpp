// JSON mappings of a co-simulation run: the scenario, how SUMO is reached, the loop's
// parameters and the run's own options (the gain policy is coordinator.gain); and the run's outputs
// (merge records and the summary as JSON).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/config/demand.hpp"
#include "mergemu/config/json_archive.hpp"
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

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(name));
    a->Visit(MERGEMU_NVP(sumocfg));
    a->Visit(MERGEMU_NVP(road));
  }
  // A name or a sumocfg; the road's own checks.
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// How SUMO is started or joined. The launch options' fields sit beside backend and attach in
// the section ("sumo": {"backend": ..., "binary": ..., "step_length_s": ...}).
struct SumoConfig {
  sumo::Backend backend{sumo::Backend::kLibtraci};
  // Attach to a running sumo on attach_to.host:attach_to.port instead of launching one
  // (libtraci or traci-batched).
  bool attach{false};
  // backend, client_order and num_clients are this section's (ResolvedAttachOptions() fills them
  // in).
  sumo::AttachOptions attach_to;
  sumo::LaunchOptions launch;  // config_file and seed are filled from scenario and run.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(backend));
    a->Visit(MERGEMU_NVP(attach));
    a->Visit(MERGEMU_NVP(attach_to));
    launch.Serialize(a);
  }
  // The checks that need no scenario: a binary, non-empty extra arguments, attach only with
  // libtraci or traci-batched and then the attach options as ResolvedAttachOptions() gives them
  // (LaunchOptions::Validate runs once the scenario is known).
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
  // attach_to with the section's backend, client_order and num_clients: what sumo::Attach takes.
  [[nodiscard]] sumo::AttachOptions ResolvedAttachOptions() const;
};

struct RunOptions {
  double duration_s{600.0};  // Simulated seconds from the start.
  std::uint64_t seed{42};    // SUMO's --seed and the terminal-speed draws.
  std::string out_dir{"runs/latest"};
  bool write_trajectories{true};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(duration_s));
    a->Visit(MERGEMU_NVP(seed));
    a->Visit(MERGEMU_NVP(out_dir));
    a->Visit(MERGEMU_NVP(write_trajectories));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Outputs (trajectories.csv: config/trajectories_csv.hpp).
// merges.jsonl: one record per merge, keys equal to MergeRecord's field names (NaN as null),
// with "format_version"; MergeRecordFromJson reads such a record back strictly (unknown keys and
// another format_version refused, `path` naming the line), for the plots and the report.
inline constexpr int kMergesFormatVersion = 1;
[[nodiscard]] nlohmann::json ToJson(const runtime::MergeRecord& r);
[[nodiscard]] runtime::MergeRecord MergeRecordFromJson(const nlohmann::json& j,
                                                       const std::string& path);
[[nodiscard]] nlohmann::json ToJson(const runtime::RunMetrics& m);
[[nodiscard]] nlohmann::json ToJson(const runtime::VehicleMetrics& v);

// summary.json: what a run was (meta), how it ended, its metrics, the demand, the policy
// switches, the endpoint's counters when it served one, and every vehicle's figures
// (docs/daemon.md).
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
  // The scenario's two flows as the run ran them (null in the summary when it has none); they
  // give the metrics' demand keys (main_flow_vps, ramp_due, ...).
  std::optional<RunDemand> demand;
};
[[nodiscard]] nlohmann::json ToJson(const RunMeta& m);
// The document, "format_version": kSummaryFormatVersion first.
inline constexpr int kSummaryFormatVersion = 1;
[[nodiscard]] nlohmann::json ToJson(const RunSummary& s);
// summary.json read back (the batch's resume, the report, the tests), the one check of its
// format: nothing when `file` does not exist or does not hold a JSON object (torn by a run
// killed while writing it: that run is incomplete). Throws ConfigError naming the file when it
// is not a regular file within kRunDocumentLimitBytes, or its format_version is not
// kSummaryFormatVersion ("FILE format_version = (missing): expected 1 (summary.json as this
// build writes it)").
[[nodiscard]] std::optional<nlohmann::json> ReadRunSummary(const std::string& file);

}  // namespace mergemu::config
