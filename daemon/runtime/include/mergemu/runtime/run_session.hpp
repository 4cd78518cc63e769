// One co-simulation run from start to end: open SUMO (launch a process, load it in this process,
// or attach to a running one), describe the roads to the loop, step until the requested time
// (or SUMO ends, is lost, or the between-steps hook says stop), then close SUMO. What the run
// produced comes back as a RunResult; writing it out and printing it are the caller's.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/runtime/control_loop.hpp"
#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/sumo/options.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

// Where the simulation comes from and how long it runs.
struct SessionOptions {
  sumo::Backend backend{sumo::Backend::kLibtraci};
  std::optional<sumo::AttachOptions> attach;  // Set: join that sumo instead of launching one.
  sumo::LaunchOptions launch;
  double duration_s{600.0};    // Simulated seconds from the simulation's time at the start.
  bool colour_by_role{false};  // ControlLoop::ColourByRole (sumo-gui).
};

// Called on the run's thread; every member may be empty.
struct SessionHooks {
  // Once the loop is initialised, before the first step; `steps` is the number of steps the
  // duration asks for (duration / step length, rounded).
  std::function<void(const ControlLoop& loop, const sumo::Simulation& simulation,
                     std::size_t steps)>
      on_start;
  // Before every step, with the steps taken so far; false stops the run in order.
  std::function<bool(std::size_t steps_done)> between_steps;
  // Polled while attaching (at least every 100 ms, between the retries too); true ends the
  // attach with kClosed.
  std::function<bool()> stop_requested;
  // After the last step, while the simulation is still open (answers still owed to clients).
  std::function<void()> on_end;
};

struct RunResult {
  // False: SUMO could not be opened or the roads could not be described; `status` says why
  // and nothing below is filled.
  bool started{false};
  sumo::Status status;
  LoopOutcome outcome;
  double start_time_s{0.0};
  double reached_time_s{0.0};
  std::string sumo_version;
  double step_length_s{0.0};
  RunMetrics metrics;
  std::vector<VehicleMetrics> vehicles;
};

// Runs one session. `policy` and `observer` (may be null) must outlive the call.
[[nodiscard]] RunResult RunSession(const RuntimeParams& params, const SessionOptions& options,
                                   const coordinator::GainPolicy& policy, RunObserver* observer,
                                   const SessionHooks& hooks = {});

}  // namespace mergemu::runtime
