// Mixed traffic and actuation (docs/model.md, "Mixed traffic and actuation lag"). Pure: numbers
// and an id in, a decision or an acceleration out.
//
// Which vehicles are controlled: vehicle `id` is controlled when
//   u(seed, id) < P,   u = the first draw on [0, 1) of model::StreamFor(seed ^ salt, FNV-1a(id)),
// so each vehicle is drawn once, independently of the others and of the order in which SUMO
// inserts them (the same set on every backend); P = 1 controls every vehicle, P = 0 none.
//
// The first-order actuation lag tau between the commanded acceleration u_k and the realised one
// (Plexe's engine lag, Segata et al. 2014), discretised over a step dt as
//   a_k = alpha u_k + (1 - alpha) a_{k-1},   alpha = dt / (tau + dt),
// with a_{k-1} the acceleration SUMO realised over the step just done; tau = 0 gives u_k itself.
//
// A command delay of d control steps (a communication and processing delay): the command the
// controller issues for a vehicle at step k is applied at step k + d, to the vehicle's state of
// then; a step in which none was issued delivers none d steps later. A vehicle that is new to
// control has nothing due for its first d steps and drives SUMO's own car-following model
// meanwhile, as it did before the loop took it (a vehicle that had a command keeps SUMO's hold
// of the last speed sent); d = 0 applies every command at once.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string_view>
#include <utility>

namespace mergemu::runtime {

// True when the vehicle is drawn controlled at penetration P in [0, 1].
[[nodiscard]] bool DrawnControlled(double penetration, std::uint64_t seed, std::string_view id);

// The acceleration to command this step through a first-order lag of `lag_s` (s), from the
// `realised_mps2` of the last step towards `command_mps2`; `command_mps2` itself when lag_s is 0
// or the realised acceleration is not finite.
[[nodiscard]] double LaggedAcceleration(double realised_mps2, double command_mps2, double lag_s,
                                        double step_s);

// The delay line of one vehicle's commands: first in, first out, each command with the step
// it was issued at.
class CommandDelay {
 public:
  // Enters the command issued at `step` (steps increase from call to call).
  void Issue(std::int64_t step, double accel_mps2);
  // The command issued `delay_steps` before `step` if one was (removed from the line); forgets
  // the older ones. Nothing while the line fills.
  [[nodiscard]] std::optional<double> Due(std::int64_t step, int delay_steps);
  [[nodiscard]] std::size_t pending() const { return line_.size(); }

 private:
  std::deque<std::pair<std::int64_t, double>> line_;
};

}  // namespace mergemu::runtime
