// The actuate phase: what the control phase hands it (one acceleration per driven vehicle), the
// check every command passes before it is sent (the speed v + a dt that realises it under the
// ballistic update, brought into [0, v_max], a non-finite acceleration replaced by a fallback
// deceleration), and the sending itself (speed mode 32 once per vehicle, then setSpeed).
#pragma once

#include <limits>
#include <span>

#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/step_view.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

// The acceleration the control phase chose for one vehicle (m/s^2).
struct Command {
  const RoadSlot* slot{nullptr};
  double accel_mps2{0.0};
};

struct CheckedCommand {
  double speed_mps{0.0};
  double accel_mps2{0.0};  // What the sent speed realises.
  bool clamped{false};
  bool fallback{false};
};

// The speed to send so that the ballistic update realises `accel_mps2`, brought into
// [0, v_max]; a non-finite acceleration is replaced by `fallback_mps2`.
[[nodiscard]] CheckedCommand CheckCommand(double speed_mps, double accel_mps2, double step_length_s,
                                          double max_speed_mps, double fallback_mps2);

struct ActuationLimits {
  double max_speed_mps{0.0};  // The controller's v_max.
  double fallback_mps2{0.0};  // Replaces a non-finite acceleration.
  // The coordinator's acceleration bounds [planner.min_accel_mps2, planner.max_accel_mps2]: a
  // command outside them is sent as it is, and counted (RunMetrics::accel_bound_violations).
  double min_accel_mps2{-std::numeric_limits<double>::infinity()};
  double max_accel_mps2{std::numeric_limits<double>::infinity()};
};

// Counts `accel_mps2` in metrics.accel_bound_violations when it lies more than
// kAccelBoundTolerance outside [limits.min_accel_mps2, limits.max_accel_mps2], and keeps the one
// furthest out in metrics.accel_bound_worst_mps2.
void CountBoundViolation(double accel_mps2, const ActuationLimits& limits, RunMetrics& metrics);

// Sends every command in order. A vehicle's commanded acceleration is kept (for the next step's
// realised-against-commanded check and the trajectory row) when SUMO took it; a vanished one is
// skipped and counted, like clamped and fallback commands, in `metrics`.
void SendCommands(sumo::Simulation& sim, std::span<const Command> commands,
                  const ActuationLimits& limits, double now_s, double step_s, RunMetrics& metrics);

}  // namespace mergemu::runtime
