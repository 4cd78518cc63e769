#include "mergemu/coordinator/terminal_speed.hpp"

#include "mergemu/model/sampling.hpp"

namespace mergemu::coordinator {

double ChooseTerminalSpeed(const TerminalSpeedPolicy& policy, double max_speed_mps,
                           double desired_speed_mps, std::uint64_t vehicle_index) {
  switch (policy.policy) {
    case TerminalSpeedMode::kUniform: {
      model::SplitMix64 rng = model::StreamFor(policy.seed, vehicle_index);
      return rng.Uniform(policy.uniform_min_mps, max_speed_mps);
    }
    case TerminalSpeedMode::kFixed:
      return policy.fixed_mps;
    case TerminalSpeedMode::kMatchMainRoad:
      return desired_speed_mps;
  }
  return desired_speed_mps;
}

}  // namespace mergemu::coordinator
