// Fuzz target: any bytes as the text of a weights file (net/weights/*.json). Each input is read
// twice: as written (so the content hash must match) and, when it is a JSON object, with its
// content_hash recomputed, so that mutations reach the shape and value checks behind the hash.
// A ConfigError is the expected answer to bad input; any other exception, a sanitizer report or
// a broken property is a finding. Properties of an accepted file: CheckTrainedFor answers with
// a ConfigError or not at all, net::MuNetwork accepts the weights, one inference gives a gain in
// [mu_min, mu_max] or NaN (finite weights can overflow to inf - inf; runtime::NetworkGainPolicy
// refuses that gain, tests/runtime/network_policy_test.cpp), and ToJson's output is accepted
// again. The same bytes are also read as an ensemble file (config/network_set.hpp) placed in
// the seed corpus's folder, so that its members resolve to the corpus's network files: an
// accepted set builds its net::MuEnsemble, whose gain lies in [mu_min, mu_max] and whose
// spread is >= 0, or both are NaN.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "mergemu/config/config.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/net/mu_ensemble.hpp"
#include "mergemu/net/mu_network.hpp"

namespace {

using mergemu::config::ConfigError;
using mergemu::config::NetFile;

void Use(const NetFile& file) {
  const mergemu::config::Config defaults;
  try {
    mergemu::config::CheckTrainedFor(file.trained_for, defaults.controller, defaults.horizon,
                                     defaults.acceleration_bounds, defaults.optimizer);
  } catch (const ConfigError&) {
  }
  const mergemu::net::MuNetwork network(file.weights);  // Throws only for unchecked weights.
  // A zone of three (fewer than 7: padded) and one of nine (more: windowed).
  for (const int n : {3, 9}) {
    mergemu::model::PlatoonState zone;
    zone.position_m = -25.0 * Eigen::VectorXd::LinSpaced(n, 0.0, n - 1.0);
    zone.speed_mps = Eigen::VectorXd::Constant(n, 28.0);
    const double mu = network.PredictMu(zone);
    const auto& norm = file.weights.normalisation;
    if (!std::isnan(mu) && !(mu >= norm.mu_min && mu <= norm.mu_max)) std::abort();
  }
  try {
    (void)mergemu::config::NetFileFromJson(mergemu::config::ToJson(file));
  } catch (const ConfigError&) {
    std::abort();
  }
}

void UseSet(const mergemu::config::NetworkSet& set) {
  const mergemu::net::MuEnsemble ensemble = set.Ensemble();  // Throws only for unchecked sets.
  mergemu::model::PlatoonState zone;
  zone.position_m = -25.0 * Eigen::VectorXd::LinSpaced(5, 0.0, 4.0);
  zone.speed_mps = Eigen::VectorXd::Constant(5, 28.0);
  const mergemu::net::EnsemblePrediction p = ensemble.Predict(zone);
  if (std::isnan(p.mu) != std::isnan(p.spread)) std::abort();
  if (!std::isnan(p.mu) && !(p.mu >= ensemble.mu_min() && p.mu <= ensemble.mu_max())) {
    std::abort();
  }
  if (!std::isnan(p.spread) && !(p.spread >= 0.0)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    Use(mergemu::config::ParseNetFile(text, "fuzz.json"));
  } catch (const ConfigError&) {
  }
  const std::string beside_members = std::string(MERGEMU_FUZZ_MEMBERS_DIR) + "/fuzz.json";
  try {
    UseSet(mergemu::config::ParseNetworkSet(text, beside_members));
  } catch (const ConfigError&) {
  }
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return 0;
  j["content_hash"] = mergemu::config::ContentHash(j);
  try {
    Use(mergemu::config::NetFileFromJson(j));
  } catch (const ConfigError&) {
  }
  try {
    UseSet(mergemu::config::ParseNetworkSet(j.dump(), beside_members));
  } catch (const ConfigError&) {
  }
  return 0;
}
