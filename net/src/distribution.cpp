#include "mergemu/net/distribution.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mergemu::net {

std::optional<common::FieldError> MergeDistribution::Validate() const {
  using common::Invalid;
  auto finite = [](double v) { return std::isfinite(v); };
  if (vehicles < 2 || vehicles > 10000) {
    return Invalid("vehicles", vehicles, "an integer in [2, 10000]");
  }
  if (!finite(merged_gap_min_m) || merged_gap_min_m <= 0.0) {
    return Invalid("merged_gap_min_m", merged_gap_min_m, "a finite value > 0");
  }
  if (!finite(spacing_min_m) || spacing_min_m < 2.0 * merged_gap_min_m) {
    return Invalid("spacing_min_m", spacing_min_m, "a finite value >= 2 merged_gap_min_m");
  }
  if (!finite(spacing_max_m) || spacing_max_m < spacing_min_m) {
    return Invalid("spacing_max_m", spacing_max_m, "a finite value >= spacing_min_m");
  }
  if (!finite(speed_min_mps) || speed_min_mps < 0.0) {
    return Invalid("speed_min_mps", speed_min_mps, "a finite value >= 0");
  }
  if (!finite(speed_max_mps) || speed_max_mps < speed_min_mps) {
    return Invalid("speed_max_mps", speed_max_mps, "a finite value >= speed_min_mps");
  }
  if (!finite(merged_speed_min_mps) || merged_speed_min_mps < 0.0) {
    return Invalid("merged_speed_min_mps", merged_speed_min_mps, "a finite value >= 0");
  }
  if (!finite(merged_speed_max_mps) || merged_speed_max_mps < merged_speed_min_mps) {
    return Invalid("merged_speed_max_mps", merged_speed_max_mps,
                   "a finite value >= merged_speed_min_mps");
  }
  return std::nullopt;
}

model::PlatoonState SampleMerge(const MergeDistribution& d, std::uint64_t seed,
                                std::uint64_t index) {
  model::SplitMix64 rng = model::StreamFor(seed, index);
  const int main_count = d.vehicles - 1;
  // The main-road vehicles, leader at 0.
  std::vector<double> position(static_cast<std::size_t>(main_count));
  std::vector<double> speed(static_cast<std::size_t>(main_count));
  for (int i = 0; i < main_count; ++i) {
    position[i] = i == 0 ? 0.0 : position[i - 1] - rng.Uniform(d.spacing_min_m, d.spacing_max_m);
    speed[i] = rng.Uniform(d.speed_min_mps, d.speed_max_mps);
  }
  // The merged vehicle's place: slot k puts it before main-road vehicle k (k = main_count:
  // behind the last).
  const int slot = std::min(main_count, static_cast<int>(rng.Uniform(0.0, main_count + 1.0)));
  double merged_position = 0.0;
  if (slot == 0) {
    merged_position = position[0] + rng.Uniform(d.merged_gap_min_m, d.spacing_max_m);
  } else if (slot == main_count) {
    merged_position = position[main_count - 1] - rng.Uniform(d.merged_gap_min_m, d.spacing_max_m);
  } else {
    const double ahead = position[slot - 1];
    const double behind = position[slot];
    merged_position = rng.Uniform(behind + d.merged_gap_min_m, ahead - d.merged_gap_min_m);
  }
  const double merged_speed = rng.Uniform(d.merged_speed_min_mps, d.merged_speed_max_mps);
  position.insert(position.begin() + slot, merged_position);
  speed.insert(speed.begin() + slot, merged_speed);

  model::PlatoonState s;
  s.position_m.resize(d.vehicles);
  s.speed_mps.resize(d.vehicles);
  for (int i = 0; i < d.vehicles; ++i) {
    s.position_m(i) = position[i] - position[0];  // Leader at 0.
    s.speed_mps(i) = speed[i];
  }
  return s;
}

model::PlatoonState Sample(const ZoneDistribution& d, std::uint64_t seed, std::uint64_t index) {
  if (const auto* box = std::get_if<model::BoxDistribution>(&d)) {
    return model::SampleBox(*box, seed, index);
  }
  return SampleMerge(std::get<MergeDistribution>(d), seed, index);
}

}  // namespace mergemu::net
