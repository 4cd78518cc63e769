// JSON mappings of a co-simulation run: the scenario, how SUMO is reached, the loop's
// parameters and the run's own options (the gain policy is coordinator.gain); and the run's outputs
// (trajectory rows as CSV, merge records and the summary as JSON).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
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
  // (libtraci).
  bool attach{false};
  sumo::AttachOptions attach_to;  // client_order is the launch options'.
  sumo::LaunchOptions launch;     // config_file and seed are filled from scenario and run.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(backend));
    a->Visit(MERGEMU_NVP(attach));
    a->Visit(MERGEMU_NVP(attach_to));
    launch.Serialize(a);
  }
  // The checks that need no scenario: a binary, non-empty extra arguments, attach only with
  // libtraci (LaunchOptions::Validate runs once the scenario is known).
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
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

// Outputs.
inline constexpr const char* kTrajectoryHeader = "t,vehicle,road,position,speed,accel_cmd,mu";
void WriteTrajectoryRow(std::ostream& csv, const runtime::TrajectoryRow& row);
[[nodiscard]] nlohmann::json ToJson(const runtime::MergeRecord& r);
[[nodiscard]] nlohmann::json ToJson(const runtime::RunMetrics& m);
[[nodiscard]] nlohmann::json ToJson(const runtime::VehicleMetrics& v);

}  // namespace mergemu::config
