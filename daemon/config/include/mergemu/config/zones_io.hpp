// Recorded control zones: `mergemu run --record-zones FILE` writes every zone state a gain was
// assigned for, `mergemu dataset --from FILE...` reads them back to label them with the
// optimiser (on-policy data for the mu network).
//
// JSON Lines. Line 1 is the header {"mergemu_zones": 1, "scenario", "seed", "policy",
// "complete", "controller": {...}}; every further line is one zone:
//   {"scenario", "seed", "time_s", "merged_vehicle", "vehicles": [ids], "position_m": [m],
//    "speed_mps": [m/s], "policy", "mu"}
// leader first, positions from the merge point (negative upstream), speeds as the policy saw
// them; "mu" is the gain the policy assigned (null when it assigned none).
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"
#include "mergemu/runtime/records.hpp"

namespace mergemu::config {

inline constexpr int kZonesFormatVersion = 1;

struct ZonesHeader {
  std::string scenario;
  std::uint64_t seed{0};
  std::string policy;
  bool complete{false};
  model::ControllerParams controller;
};

struct RecordedZone {
  std::string scenario;
  std::uint64_t seed{0};
  double time_s{0.0};
  std::string merged_vehicle;
  std::vector<std::string> vehicles;
  model::PlatoonState state;
  std::string policy;
  double mu{runtime::kNone};
};

struct ZonesFile {
  ZonesHeader header;
  std::vector<RecordedZone> zones;
};

// The header, then one line per merge whose gain was assigned for a non-empty zone.
void WriteZones(std::ostream& out, const ZonesHeader& header,
                const std::vector<runtime::MergeRecord>& merges);

// Reads a zones file strictly. Errors (ConfigError) name the file and line ("FILE:3") and the
// key: a malformed line, a missing or mistyped key, a zone outside the model's state space for
// `controller` (spacings > L, speeds in [0, v_max]), or a header whose controller parameters
// differ from `controller` (the zones were recorded for another parameter set).
[[nodiscard]] ZonesFile ReadZones(const std::string& file,
                                  const model::ControllerParams& controller);

}  // namespace mergemu::config
