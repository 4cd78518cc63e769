#include "mergemu/runtime/run_session.hpp"

#include <cmath>

namespace mergemu::runtime {

RunResult RunSession(const RuntimeParams& params, const SessionOptions& options,
                     const coordinator::GainPolicy& policy, RunObserver* observer,
                     const SessionHooks& hooks) {
  RunResult result;
  sumo::OpenResult opened = options.attach ? sumo::Attach(*options.attach, hooks.stop_requested)
                                           : sumo::Launch(options.backend, options.launch);
  if (!opened.status.Ok()) {
    result.status = opened.status;
    return result;
  }
  sumo::Simulation& sim = *opened.simulation;
  ControlLoop loop(params, sim, policy, observer);
  loop.ColourByRole(options.colour_by_role);
  if (const sumo::Status s = loop.Initialise(); !s.Ok()) {
    result.status = s;
    (void)sim.Close();
    return result;
  }
  result.started = true;
  result.start_time_s = loop.time_s();
  const auto steps = static_cast<std::size_t>(std::llround(options.duration_s / sim.StepLength()));
  if (hooks.on_start) hooks.on_start(loop, sim, steps);

  std::size_t done = 0;
  result.outcome = loop.Run(result.start_time_s + options.duration_s, [&] {
    return hooks.between_steps ? hooks.between_steps(done++) : true;
  });
  if (hooks.on_end) hooks.on_end();
  result.sumo_version = sim.Version();
  result.step_length_s = sim.StepLength();
  (void)sim.Close();

  result.reached_time_s = loop.time_s();
  result.metrics = loop.metrics();
  result.vehicles = loop.vehicle_metrics();
  result.metrics.trips = SummariseTrips(result.vehicles);
  result.status = result.outcome.status;
  return result;
}

}  // namespace mergemu::runtime
