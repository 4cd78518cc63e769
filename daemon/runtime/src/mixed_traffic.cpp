#include "mergemu/runtime/mixed_traffic.hpp"

#include <cmath>

#include "mergemu/model/sampling.hpp"

namespace mergemu::runtime {
namespace {

// Keeps the penetration draws apart from other streams of the same seed.
constexpr std::uint64_t kPenetrationSalt = 0x70656e6574726174ULL;  // "penetrat"

std::uint64_t Fnv1a(std::string_view text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

}  // namespace

bool DrawnControlled(double penetration, std::uint64_t seed, std::string_view id) {
  if (penetration >= 1.0) return true;
  if (!(penetration > 0.0)) return false;
  model::SplitMix64 stream = model::StreamFor(seed ^ kPenetrationSalt, Fnv1a(id));
  return stream.Uniform(0.0, 1.0) < penetration;
}

double LaggedAcceleration(double realised_mps2, double command_mps2, double lag_s, double step_s) {
  // No lag is the command itself, bit for bit (runs without a lag are unchanged).
  if (!(lag_s > 0.0) || !std::isfinite(realised_mps2) || !std::isfinite(command_mps2)) {
    return command_mps2;
  }
  const double alpha = step_s / (lag_s + step_s);
  return alpha * command_mps2 + (1.0 - alpha) * realised_mps2;
}

void CommandDelay::Issue(std::int64_t step, double accel_mps2) {
  line_.emplace_back(step, accel_mps2);
}

std::optional<double> CommandDelay::Due(std::int64_t step, int delay_steps) {
  const std::int64_t issued = step - delay_steps;
  while (!line_.empty() && line_.front().first < issued) line_.pop_front();
  if (line_.empty() || line_.front().first != issued) return std::nullopt;
  const double accel_mps2 = line_.front().second;
  line_.pop_front();
  return accel_mps2;
}

}  // namespace mergemu::runtime
