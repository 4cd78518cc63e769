// The bare co-simulation loop, timed (a benchmark program, not a test): every step read all
// vehicles and command each one's speed (setSpeed(v + a dt) with a = 0, speed mode 32), on one
// backend; with "plain", the same scenario and duration under `sumo` alone.
//
//   sumo_loop_bench BACKEND SUMOCFG SECONDS [SCALE]   BACKEND: libtraci | libsumo | plain
//
// SCALE multiplies the scenario's demand (sumo --scale) to reach a given number of vehicles.
// SUMO's warnings are off (all checks off and a = 0 make vehicles overlap freely).
// Prints one JSON line: backend, steps, mean vehicles per step, wall seconds (launch to close),
// loop seconds (the steps alone), steps per second.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "mergemu/sumo/simulation.hpp"
#include "process.hpp"

namespace {

using Clock = std::chrono::steady_clock;

mergemu::sumo::LaunchOptions Options(const std::string& config, const std::string& scale) {
  mergemu::sumo::LaunchOptions options;
  options.config_file = config;
  options.sumo_warnings = false;
  options.extra_args = {"--scale", scale};
  return options;
}

int Plain(const std::string& config, double seconds, const std::string& scale) {
  mergemu::sumo::LaunchOptions options = Options(config, scale);
  options.end_time_s = seconds;
  mergemu::sumo::detail::ChildProcess sumo;
  std::string message;
  const auto start = Clock::now();
  if (!sumo.Start(mergemu::sumo::SumoArguments(options, std::nullopt), "", &message)) {
    std::fprintf(stderr, "%s\n", message.c_str());
    return 1;
  }
  sumo.WaitOrKill(3600.0);
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  const long steps = std::lround(seconds / options.step_length_s);
  std::printf("{\"backend\":\"plain\",\"steps\":%ld,\"wall_s\":%.4f,\"steps_per_s\":%.1f}\n", steps,
              wall, steps / wall);
  return sumo.ExitedCleanly() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::fprintf(stderr, "usage: %s libtraci|libsumo|plain SUMOCFG SECONDS [SCALE]\n", argv[0]);
    return 2;
  }
  const std::string scale = argc == 5 ? argv[4] : "1";
  const std::string which = argv[1];
  const std::string config = argv[2];
  const double seconds = std::atof(argv[3]);
  if (which == "plain") return Plain(config, seconds, scale);
  const auto backend = mergemu::sumo::ParseBackend(which);
  if (!backend || !(seconds > 0.0)) {
    std::fprintf(stderr, "backend = %s, seconds = %s: expected libtraci|libsumo and > 0\n", argv[1],
                 argv[3]);
    return 2;
  }
  const mergemu::sumo::LaunchOptions options = Options(config, scale);
  const auto start = Clock::now();
  mergemu::sumo::OpenResult opened = mergemu::sumo::Launch(*backend, options);
  if (!opened.status.Ok()) {
    std::fprintf(stderr, "%s\n", opened.status.message.c_str());
    return 1;
  }
  mergemu::sumo::Simulation& sim = *opened.simulation;
  const auto loop_start = Clock::now();  // After the launch: the loop alone.
  const double dt = sim.StepLength();
  const long steps = std::lround(seconds / dt);
  double vehicle_steps = 0.0;
  for (long k = 0; k < steps; ++k) {
    if (!sim.Step().Ok()) return 1;
    const mergemu::sumo::StepData& step = sim.Current();
    for (const std::string& id : step.departed) {
      (void)sim.SetSpeedMode(id, mergemu::sumo::kSpeedModeAllChecksOff);
    }
    for (const mergemu::sumo::VehicleState& v : step.vehicles) {
      (void)sim.SetSpeed(v.id, mergemu::sumo::SpeedForAcceleration(v.speed_mps, 0.0, dt));
    }
    vehicle_steps += static_cast<double>(step.vehicles.size());
  }
  const double loop = std::chrono::duration<double>(Clock::now() - loop_start).count();
  sim.Close();
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf(
      "{\"backend\":\"%s\",\"steps\":%ld,\"mean_vehicles\":%.1f,\"wall_s\":%.4f,"
      "\"loop_s\":%.4f,\"steps_per_s\":%.1f}\n",
      which.c_str(), steps, vehicle_steps / steps, wall, loop, steps / wall);
  return 0;
}
