// The learned gain (seed Section 3.2): the mu network's prediction for the control zone, the same
// mu for every zone vehicle, as the optimiser it was trained on would give. An ensemble's gain is
// its members' geometric mean, and its spread goes with the decision (GainDecision::spread).
#pragma once

#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/net/mu_ensemble.hpp"

namespace mergemu::runtime {

class NetworkGainPolicy final : public coordinator::GainPolicy {
 public:
  // `network` must outlive the policy.
  explicit NetworkGainPolicy(const net::MuEnsemble& network) : network_(network) {}
  [[nodiscard]] coordinator::GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] const char* Name() const override { return "learned"; }

 private:
  const net::MuEnsemble& network_;
};

}  // namespace mergemu::runtime
