// An ensemble of mu networks (mu_network.hpp) trained by one recipe from different seeds, and
// the spread of their gains as a measure of doubt (docs/network.md, "Ensembles").
//
// Each member k predicts mu_k in [mu_min, mu_max] for the zone; the ensemble's gain is their
// geometric mean and its spread the log ratio of the largest to the smallest:
//
//   mu = exp( (1/K) sum_k ln mu_k ),     spread = max_k ln mu_k - min_k ln mu_k  (>= 0).
//
// The geometric mean because the shipped members are trained on ln mu (gain_target = log), so
// their errors are relative errors in mu, and averaging them in ln mu averages those errors.
// A spread of 0.1 means the members disagree by about 10 % of the gain; one network is an
// ensemble of one, whose spread is 0.
//
// Every member must give its gain over the same [mu_min, mu_max] (the range the optimiser it
// was trained on searched). Inference costs one prediction per member and allocates nothing.
#pragma once

#include <cstddef>
#include <vector>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/net/mu_network.hpp"

namespace mergemu::net {

// The most members an ensemble holds: inference time grows with each (docs/network.md).
inline constexpr std::size_t kMaxEnsembleMembers = 4;

struct EnsemblePrediction {
  double mu{0.0};      // The geometric mean, in [mu_min, mu_max]; NaN when a member's is.
  double spread{0.0};  // max ln mu_k - min ln mu_k (dimensionless); NaN when a member's mu is.
};

class MuEnsemble {
 public:
  // Throws std::invalid_argument for no member, more than kMaxEnsembleMembers, a member whose
  // weights fail Validate (its message, prefixed "members[k]."), or members whose gain ranges
  // differ.
  explicit MuEnsemble(std::vector<MuNetworkWeights> members);

  // The ensemble's gain and spread for a zone (MuNetwork::PredictMu's contract for `zone`
  // and `focus`). No allocation; const, so one ensemble may be shared by threads.
  [[nodiscard]] EnsemblePrediction Predict(const model::PlatoonState& zone, int focus = -1) const;
  [[nodiscard]] double PredictMu(const model::PlatoonState& zone, int focus = -1) const {
    return Predict(zone, focus).mu;
  }

  [[nodiscard]] std::size_t size() const { return members_.size(); }
  [[nodiscard]] const MuNetwork& member(std::size_t k) const { return members_.at(k); }
  [[nodiscard]] double mu_min() const { return members_.front().weights().normalisation.mu_min; }
  [[nodiscard]] double mu_max() const { return members_.front().weights().normalisation.mu_max; }

 private:
  std::vector<MuNetwork> members_;
};

}  // namespace mergemu::net
