#include "mergemu/model/sampling.hpp"

#include <cmath>

namespace mergemu::model {

std::uint64_t SplitMix64::Next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double SplitMix64::Uniform(double lo, double hi) {
  const double u = static_cast<double>(Next() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

SplitMix64 StreamFor(std::uint64_t seed, std::uint64_t index) {
  // Hash (seed, index) through one generator step each, so neighbouring seeds and indices do
  // not give overlapping streams.
  SplitMix64 mix(seed);
  const std::uint64_t a = mix.Next();
  SplitMix64 mix2(a ^ (index * 0xD1B54A32D192ED03ULL));
  return SplitMix64(mix2.Next());
}

std::optional<common::FieldError> BoxDistribution::Validate() const {
  if (vehicles < 1 || vehicles > 10000) {
    return common::Invalid("vehicles", vehicles, "an integer in [1, 10000]");
  }
  if (!std::isfinite(spacing_min_m) || spacing_min_m <= 0.0) {
    return common::Invalid("spacing_min_m", spacing_min_m, "a finite value > 0");
  }
  if (!std::isfinite(spacing_max_m) || spacing_max_m < spacing_min_m) {
    return common::Invalid("spacing_max_m", spacing_max_m, "a finite value >= spacing_min_m");
  }
  if (!std::isfinite(speed_min_mps) || speed_min_mps < 0.0) {
    return common::Invalid("speed_min_mps", speed_min_mps, "a finite value >= 0");
  }
  if (!std::isfinite(speed_max_mps) || speed_max_mps < speed_min_mps) {
    return common::Invalid("speed_max_mps", speed_max_mps, "a finite value >= speed_min_mps");
  }
  return std::nullopt;
}

PlatoonState SampleBox(const BoxDistribution& box, std::uint64_t seed, std::uint64_t index) {
  SplitMix64 rng = StreamFor(seed, index);
  const int n = box.vehicles;
  PlatoonState s;
  s.position_m.resize(n);
  s.speed_mps.resize(n);
  s.position_m(0) = 0.0;
  for (int i = 0; i < n; ++i) {
    if (i > 0)
      s.position_m(i) = s.position_m(i - 1) - rng.Uniform(box.spacing_min_m, box.spacing_max_m);
    s.speed_mps(i) = rng.Uniform(box.speed_min_mps, box.speed_max_mps);
  }
  return s;
}

}  // namespace mergemu::model
