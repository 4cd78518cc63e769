// The mu network's versioned weights file (net/weights/*.json): the network, the model it was
// trained for and a content hash, read strictly.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/common/name_value.hpp"
#include "mergemu/config/json_archive.hpp"
#include "mergemu/model/params.hpp"
#include "mergemu/net/mu_network.hpp"

namespace mergemu::config {

inline constexpr const char* kNetFormat = "mergemu-mu-network";
inline constexpr int kNetVersion = 1;

// The model the network was trained for; predictions are only meaningful for the same values.
struct NetTrainedFor {
  model::ControllerParams controller;
  model::HorizonOptions horizon;
  model::AccelBounds acceleration_bounds;
  model::OptimizerOptions optimizer;  // mu_min / mu_max fix the output normalisation.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(controller));
    a->Visit(MERGEMU_NVP(horizon));
    a->Visit(MERGEMU_NVP(acceleration_bounds));
    a->Visit(MERGEMU_NVP(optimizer));
  }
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
// The JSON of a weights file's text (ConfigError "weights file" = FILE when it is not JSON).
[[nodiscard]] nlohmann::json ParseWeightsJson(const std::string& text, const std::string& file);
// As LoadNetFile, from the file's text; `file` names it in errors.
[[nodiscard]] NetFile ParseNetFile(const std::string& text, const std::string& file);
void SaveNetFile(const std::string& file, const NetFile& net_file);

// ConfigError naming the first field where the run's parameters differ from those trained for.
void CheckTrainedFor(const NetTrainedFor& trained, const model::ControllerParams& controller,
                     const model::HorizonOptions& horizon, const model::AccelBounds& bounds,
                     const model::OptimizerOptions& optimizer);

}  // namespace mergemu::config
