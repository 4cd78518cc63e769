// What a vehicle's trip adds to a run's figures beyond its accelerations: how long a merged
// vehicle takes to settle at v* after its merge, and SUMO's time loss (docs/daemon.md, "Trips").
//
// Settling. A merged vehicle's readings after its merge are held against the band
// |v - v*| <= kSettleBandMps (v* = controller.desired_speed_mps). Its settle time is
//
//   T_settle = t_s - t_m,
//
// t_m its merge (its front crossing the merge point, interpolated within the step) and t_s the
// start of the last stretch it spends within the band up to its last reading: it came within
// the band at t_s and stayed within it for as long as it was observed on the road. The readings
// are the states after each step, the first the one after the crossing; between two readings
// the speed is linear in time (SUMO's ballistic update holds the acceleration over a step), so
// a band edge crossed between them is crossed at the interpolated time. A vehicle within the
// band from its first reading on settles at 0 s. One outside the band at its last reading has
// not settled: it left the network so (`kLeftUnsettled`) or was still on the road when the run
// ended (`kUnsettledAtEnd`); both are counted, neither has a settle time.
//
// Time loss. SUMO's own per vehicle (TraCI's timeLoss, the value its tripinfo output writes):
// the sum over its steps of dt (v_max,i - v) / v_max,i, v_max,i the lane's speed times the
// vehicle's speed factor (capped by its type's maxSpeed). It is negative while a vehicle drives
// faster than its own v_max,i, as a controlled vehicle at v* does when its speed factor puts
// v_max,i below v*.
#pragma once

#include <cstdint>
#include <limits>
#include <span>

namespace mergemu::runtime {

struct VehicleMetrics;

// |v - v*| within this many m/s counts as settled at v*.
inline constexpr double kSettleBandMps = 1.0;

struct SettleTrack {
  double merge_time_s{std::numeric_limits<double>::quiet_NaN()};  // NaN: not merged.
  // The start of the current stretch within the band; NaN while outside it.
  double entered_band_s{std::numeric_limits<double>::quiet_NaN()};
  double last_time_s{std::numeric_limits<double>::quiet_NaN()};  // The last reading's.
  double last_speed_mps{std::numeric_limits<double>::quiet_NaN()};
};

// Starts the track at the merge (t_m, s).
void StartSettling(SettleTrack& track, double merge_time_s);
// Adds the reading (the state's time, s; its speed, m/s) of a step after the merge; nothing
// before StartSettling or for a reading not later than the last.
void AddSettleReading(SettleTrack& track, double desired_speed_mps, double time_s,
                      double speed_mps);

enum class SettleOutcome { kNotMerged, kSettled, kLeftUnsettled, kUnsettledAtEnd };
// `left`: the vehicle left the network (arrived or vanished) before the run ended.
[[nodiscard]] SettleOutcome OutcomeOf(const SettleTrack& track, bool left);
[[nodiscard]] const char* ToString(SettleOutcome outcome);
// T_settle (s); NaN unless the vehicle was within the band at its last reading.
[[nodiscard]] double SettleTime(const SettleTrack& track);

// A run's trip figures over its vehicles (VehicleMetrics::settle, left, arrived, time_loss_s).
struct TripFigures {
  std::int64_t settled_merges{0};
  std::int64_t unsettled_left{0};    // Left the network outside the band.
  std::int64_t unsettled_at_end{0};  // On the road, outside the band, when the run ended.
  // Over the settled merges; NaN with none.
  double settle_time_median_s{std::numeric_limits<double>::quiet_NaN()};
  double settle_time_max_s{std::numeric_limits<double>::quiet_NaN()};
  // Over the vehicles that arrived (reached their route's end, the vehicles tripinfo writes)
  // with a time loss read; NaN with none.
  std::int64_t time_loss_vehicles{0};
  double time_loss_mean_s{std::numeric_limits<double>::quiet_NaN()};
};
[[nodiscard]] TripFigures SummariseTrips(std::span<const VehicleMetrics> vehicles);

}  // namespace mergemu::runtime
