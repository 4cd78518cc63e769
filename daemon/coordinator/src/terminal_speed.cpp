#include "mergemu/coordinator/terminal_speed.hpp"

#include <algorithm>
#include <cmath>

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

std::vector<double> TerminalSpeedCandidates(double drawn_mps, double step_mps, double lowest_mps,
                                            double max_speed_mps) {
  std::vector<double> candidates{drawn_mps};
  if (!(step_mps > 0.0)) return candidates;
  std::vector<double> grid;
  // Stepped down from v_max, so v_max itself is always a candidate.
  for (double v = max_speed_mps; v >= lowest_mps - 1e-9; v -= step_mps) grid.push_back(v);
  std::sort(grid.begin(), grid.end(),
            [&](double a, double b) { return std::abs(a - drawn_mps) < std::abs(b - drawn_mps); });
  candidates.insert(candidates.end(), grid.begin(), grid.end());
  return candidates;
}

}  // namespace mergemu::coordinator
