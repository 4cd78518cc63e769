// JSON mappings of the mu network: the named distributions file (config/distributions.json),
// the versioned weights file (net/weights/*.json) and the data-set files (CSV or JSON Lines)
// written by `mergemu dataset` and read by `mergemu train` / `mergemu evaluate-net`.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"
#include "mergemu/net/distribution.hpp"
#include "mergemu/net/mu_network.hpp"

namespace mergemu::config {

// ---- Distributions -------------------------------------------------------------------------
// {"version": 1, "distributions": {NAME: {"kind": "box" | "merge", ...fields...}, ...}}; the
// fields are those of model::BoxDistribution or net::MergeDistribution (absent ones keep the
// struct defaults).
void FromJson(const nlohmann::json& j, const std::string& path, net::MergeDistribution& out);
[[nodiscard]] nlohmann::json ToJson(const net::MergeDistribution& d);
[[nodiscard]] nlohmann::json ToJson(const net::ZoneDistribution& d);  // With "kind".
[[nodiscard]] net::ZoneDistribution ZoneDistributionFromJson(const nlohmann::json& j,
                                                             const std::string& path);
[[nodiscard]] std::map<std::string, net::ZoneDistribution> LoadDistributions(
    const std::string& file);
// The one called `name`; ConfigError listing the names in the file when it is absent.
[[nodiscard]] net::ZoneDistribution LoadDistribution(const std::string& file,
                                                     const std::string& name);

// ---- Weights -------------------------------------------------------------------------------
inline constexpr const char* kNetFormat = "mergemu-mu-network";
inline constexpr int kNetVersion = 1;

// The model the network was trained for; predictions are only meaningful for the same values.
struct NetTrainedFor {
  model::ControllerParams controller;
  model::HorizonOptions horizon;
  model::AccelBounds acceleration_bounds;
  model::OptimizerOptions optimizer;  // mu_min / mu_max fix the output normalisation.
};

struct NetFile {
  net::MuNetworkWeights weights;
  NetTrainedFor trained_for;
  nlohmann::json training = nlohmann::json::object();  // Recipe, options, figures: free form.
  std::string content_hash;                            // Filled by ToJson / NetFileFromJson.
};

// "fnv1a64:<16 hex digits>" of the canonical dump of `j` (keys sorted) without "content_hash".
[[nodiscard]] std::string ContentHash(const nlohmann::json& j);

// The whole file, content_hash included.
[[nodiscard]] nlohmann::json ToJson(const NetFile& file);
// Strict: format and version, every key, every shape, every value; the content hash must match.
// Errors name the JSON path ("layers.merge[0].weight[3]").
[[nodiscard]] NetFile NetFileFromJson(const nlohmann::json& j);
// Reads FILE (ConfigError "weights file" when unreadable or malformed, errors prefixed by FILE).
[[nodiscard]] NetFile LoadNetFile(const std::string& file);
// As LoadNetFile, from the file's text; `file` names it in errors.
[[nodiscard]] NetFile ParseNetFile(const std::string& text, const std::string& file);
void SaveNetFile(const std::string& file, const NetFile& net_file);

// ConfigError naming the first field where the run's parameters differ from those trained for.
void CheckTrainedFor(const NetTrainedFor& trained, const model::ControllerParams& controller,
                     const model::HorizonOptions& horizon, const model::AccelBounds& bounds,
                     const model::OptimizerOptions& optimizer);

// ---- Data sets -----------------------------------------------------------------------------
// One labelled sample: the initial condition (positions relative to the leader) and what the
// optimiser found for it, plus the baseline mu = 0.5.
struct DataRecord {
  std::uint64_t index{0};  // Sample index of the seed: model::StreamFor(seed, index).
  model::PlatoonState state;
  double mu_star{0.0};
  double cost_star{0.0};
  bool feasible{false};
  std::string status;          // model::ToString(MuStatus).
  double violation_mps2{0.0};  // +inf when the run left the state space (null in JSON).
  double max_accel_mps2{0.0};
  double min_accel_mps2{0.0};
  double cost_0_5{0.0};
  bool feasible_0_5{false};
};

struct DataSet {
  nlohmann::json recipe = nlohmann::json::object();  // Command, seed, distribution, config.
  std::vector<DataRecord> records;
};

enum class DataFormat { kCsv, kJsonLines };
// .csv -> CSV; .jsonl / .ndjson -> JSON Lines; otherwise ConfigError on `flag`.
[[nodiscard]] DataFormat DataFormatFor(const std::string& file, const std::string& flag);

// CSV: "# " + recipe JSON, a header line, then one row per record with 17 significant digits.
// JSON Lines: {"recipe": ...}, then one object per record.
void WriteDataSet(std::ostream& out, DataFormat format, const DataSet& data);
// Errors name the file, the line and the column or key.
[[nodiscard]] DataSet ReadDataSet(const std::string& file);

}  // namespace mergemu::config
