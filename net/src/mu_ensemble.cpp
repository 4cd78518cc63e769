#include "mergemu/net/mu_ensemble.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mergemu::net {

namespace {

std::vector<MuNetwork> Members(std::vector<MuNetworkWeights> weights) {
  if (weights.empty() || weights.size() > kMaxEnsembleMembers) {
    throw std::invalid_argument("members: " + std::to_string(weights.size()) +
                                " networks, expected 1 to " +
                                std::to_string(kMaxEnsembleMembers));
  }
  std::vector<MuNetwork> out;
  out.reserve(weights.size());
  for (std::size_t k = 0; k < weights.size(); ++k) {
    if (const auto error = weights[k].Validate()) {
      throw std::invalid_argument("members[" + std::to_string(k) + "]." + error->Message());
    }
    const Normalisation& first = weights.front().normalisation;
    const Normalisation& n = weights[k].normalisation;
    // A member over another range would average gains of different problems.
    if (n.mu_min != first.mu_min || n.mu_max != first.mu_max) {
      throw std::invalid_argument("members[" + std::to_string(k) +
                                  "].normalisation: its mu range differs from members[0]'s");
    }
    out.emplace_back(std::move(weights[k]));
  }
  return out;
}

}  // namespace

MuEnsemble::MuEnsemble(std::vector<MuNetworkWeights> members)
    : members_(Members(std::move(members))) {}

EnsemblePrediction MuEnsemble::Predict(const model::PlatoonState& zone, int focus) const {
  // One member's gain as it is: exp(ln mu) may differ from mu in the last bit.
  if (members_.size() == 1) {
    const double mu = members_.front().PredictMu(zone, focus);
    return {mu, std::isfinite(mu) ? 0.0 : std::numeric_limits<double>::quiet_NaN()};
  }
  double sum = 0.0;
  double lowest = std::numeric_limits<double>::infinity();
  double highest = -lowest;
  for (const MuNetwork& member : members_) {
    const double mu = member.PredictMu(zone, focus);
    if (!std::isfinite(mu)) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      return {nan, nan};
    }
    // mu >= mu_min > 0 (Validate), so its logarithm is finite.
    const double log_mu = std::log(mu);
    sum += log_mu;
    lowest = std::min(lowest, log_mu);
    highest = std::max(highest, log_mu);
  }
  const double mu = std::exp(sum / static_cast<double>(members_.size()));
  // exp of the mean log can round a hair outside [lowest, highest], so outside the range.
  return {std::clamp(mu, mu_min(), mu_max()), highest - lowest};
}

}  // namespace mergemu::net
