#include "mergemu/runtime/network_policy.hpp"

#include <chrono>
#include <cmath>
#include <string>

namespace mergemu::runtime {

coordinator::GainDecision NetworkGainPolicy::Assign(const model::PlatoonState& zone) const {
  coordinator::GainDecision d;
  const auto n = zone.position_m.size();
  if (n == 0 || zone.speed_mps.size() != n) {
    d.message = "the zone holds no vehicle";
    return d;
  }
  const auto start = std::chrono::steady_clock::now();
  const net::EnsemblePrediction prediction = network_.Predict(zone);
  const double mu = prediction.mu;
  d.compute_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Weights that pass every check (finite, right shapes) can still overflow to inf - inf on
  // some input; a NaN gain would make every force of the zone NaN. The zone keeps its gains
  // instead (a vehicle without one drives with loop.initial_mu) and the merge record says why.
  if (!std::isfinite(mu)) {
    d.message = "the network's output is not a number for this zone (mu = " + std::to_string(mu) +
                "); the zone keeps its gains";
    return d;
  }
  d.status = coordinator::GainStatus::kAssigned;
  d.source = coordinator::GainSource::kNetwork;
  d.mu = Eigen::VectorXd::Constant(n, mu);
  d.spread = prediction.spread;
  return d;
}

}  // namespace mergemu::runtime
