#include "mergemu/coordinator/hold.hpp"

#include <algorithm>

namespace mergemu::coordinator {

double HoldAcceleration(const PlannerParams& planner, const HoldLine& line, double position_m,
                        double speed_mps, double ahead_position_m) {
  const double hold_line = position_m < -line.distance_m ? -line.distance_m : -line.margin_m;
  const double stop = std::min(hold_line, ahead_position_m - planner.standstill_gap_m);
  const double d = stop - position_m;
  const double a = d > 0.0 ? -speed_mps * speed_mps / (2.0 * d) : planner.min_accel_mps2;
  return a < kHoldStartBrakingMps2 ? std::max(a, planner.min_accel_mps2) : 0.0;
}

}  // namespace mergemu::coordinator
