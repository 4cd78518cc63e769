// Served demand: how much of the ramp's demand the merge serves, and at what cost to the main
// road. Fed by the control loop each step; pure bookkeeping, no simulation.
//
//   ramp delay   = (merge time - time of entering the ramp's control zone) - free-flow time,
//                  the free-flow time being the earliest merge the scheduler finds for the
//                  vehicle from its state at zone entry with nothing else on either road;
//   ramp queue   = ramp vehicles in the control zone without a plan (held back), per step;
//   main delay   = per main-road vehicle (one that entered on the main road), the lost time
//                  integral of (1 - v / v*) dt while it is at most `downstream_m` past the merge
//                  point; negative when it drove faster than v*;
//   throughput   = crossings of the merge point (both roads) per hour of simulated time.
//
// Memory stays bounded by the vehicles present plus one number per vehicle that finished.
#pragma once

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

namespace mergemu::runtime {

struct ServedDemandFigures {
  // Ramp vehicles SUMO inserted (first seen on the ramp); those due but still waiting for
  // insertion at the end are the difference to the demand's expected count.
  std::int64_t ramp_departed{0};
  std::int64_t ramp_entered{0};   // Ramp vehicles seen in the control zone.
  std::int64_t ramp_merged{0};    // Of those, merged (crossed the merge point from the ramp).
  std::int64_t ramp_unserved{0};  // Entered and not merged by the end (their delay is censored).
  // NaN without a merge: undefined, not zero.
  double ramp_delay_median_s{0.0};
  double ramp_delay_p95_s{0.0};
  double ramp_delay_max_s{0.0};
  double ramp_queue_mean{0.0};
  std::int64_t ramp_queue_max{0};
  double main_delay_mean_s{0.0};  // NaN without a main-road vehicle.
  double main_delay_p95_s{0.0};
  std::int64_t main_vehicles{0};
  std::int64_t crossings{0};
  double throughput_vph{0.0};
};

class ServedDemand {
 public:
  ServedDemand(double desired_speed_mps, double downstream_m)
      : v_star_mps_(desired_speed_mps), downstream_m_(downstream_m) {}

  // A vehicle first seen on the ramp (inserted there by SUMO).
  void OnRampDeparted() { ++ramp_departed_; }
  // A ramp vehicle seen in the control zone for the first time, with its free-flow time (s).
  void OnRampEntered(const std::string& id, double time_s, double free_flow_s);
  void OnCrossing(const std::string& id, double time_s, bool from_ramp);
  // A main-road vehicle's reading over one step of dt seconds.
  void OnMainStep(const std::string& id, double position_m, double speed_mps, double dt_s);
  // A vehicle left the simulation: its figures are final.
  void OnLeft(const std::string& id);
  // Once per step: how many ramp vehicles in the zone have no plan.
  void OnQueue(std::int64_t held_vehicles);

  [[nodiscard]] ServedDemandFigures Figures(double simulated_s) const;

 private:
  struct Ramp {
    double entered_s{0.0};
    double free_flow_s{0.0};
  };
  double v_star_mps_;
  double downstream_m_;
  std::unordered_map<std::string, Ramp> waiting_;  // In the zone, not merged yet.
  std::unordered_map<std::string, double> main_;   // Present main-road vehicles' lost time.
  std::vector<double> ramp_delays_s_;              // Merged vehicles.
  std::vector<double> main_delays_s_;              // Main-road vehicles that left.
  std::int64_t ramp_departed_{0};
  std::int64_t ramp_entered_{0};
  std::int64_t ramp_left_unserved_{0};
  std::int64_t crossings_{0};
  std::int64_t queue_steps_{0};
  std::int64_t queue_sum_{0};
  std::int64_t queue_max_{0};
};

}  // namespace mergemu::runtime
