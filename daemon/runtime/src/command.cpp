#include "mergemu/runtime/command.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::runtime {

CheckedCommand CheckCommand(double speed_mps, double accel_mps2, double step_length_s,
                            double max_speed_mps, double fallback_mps2) {
  CheckedCommand c;
  double a = accel_mps2;
  if (!std::isfinite(a)) {
    a = fallback_mps2;
    c.fallback = true;
  }
  double v = sumo::SpeedForAcceleration(speed_mps, a, step_length_s);
  if (!(v >= 0.0)) {
    v = 0.0;
    c.clamped = true;
  } else if (v > max_speed_mps) {
    v = max_speed_mps;
    c.clamped = true;
  }
  c.speed_mps = v;
  c.accel_mps2 = (v - speed_mps) / step_length_s;
  return c;
}

void CountBoundViolation(double accel_mps2, const ActuationLimits& limits, RunMetrics& metrics) {
  const auto excess = [&](double a) {
    return std::max(limits.min_accel_mps2 - a, a - limits.max_accel_mps2);
  };
  if (!(excess(accel_mps2) > kAccelBoundTolerance)) return;
  ++metrics.accel_bound_violations;
  double& worst = metrics.accel_bound_worst_mps2;
  if (std::isnan(worst) || excess(accel_mps2) > excess(worst)) worst = accel_mps2;
}

void SendCommands(sumo::Simulation& sim, std::span<const Command> commands,
                  const ActuationLimits& limits, double now_s, double step_s, RunMetrics& metrics) {
  for (const Command& command : commands) {
    const RoadSlot& slot = *command.slot;
    TrackedVehicle& t = *slot.vehicle;
    const CheckedCommand c = CheckCommand(slot.speed_mps, command.accel_mps2, step_s,
                                          limits.max_speed_mps, limits.fallback_mps2);
    metrics.clamped_commands += c.clamped ? 1 : 0;
    metrics.fallback_commands += c.fallback ? 1 : 0;
    // What the control phase asked for; a non-finite command counts as its fallback.
    CountBoundViolation(std::isfinite(command.accel_mps2) ? command.accel_mps2 : c.accel_mps2,
                        limits, metrics);
    if (!t.speed_mode_sent) {
      if (sim.SetSpeedMode(*slot.id, sumo::kSpeedModeAllChecksOff) ==
          sumo::CommandStatus::kVanished) {
        ++metrics.vanished_commands;
        continue;
      }
      t.speed_mode_sent = true;
      t.speed_mode_time_s = now_s;
    }
    const sumo::CommandStatus s = sim.SetSpeed(*slot.id, c.speed_mps);
    if (s == sumo::CommandStatus::kVanished) {
      ++metrics.vanished_commands;
      continue;
    }
    if (s == sumo::CommandStatus::kOk) t.commanded_accel_mps2 = c.accel_mps2;
  }
}

}  // namespace mergemu::runtime
