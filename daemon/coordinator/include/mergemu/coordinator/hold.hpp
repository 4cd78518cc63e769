// The hold law of an unplanned ramp vehicle in the control zone: no vehicle enters the main road
// without a plan, so it keeps its speed until it must brake to stop at the stop line, then brakes
// at the constant deceleration that stops it there,
//
//   a = -v^2 / (2 d),  d = line - x,  line = min(hold line, x_ahead - s_bar),
//
// where the hold line is distance_m before the merge point (margin_m before it once the vehicle
// is past that line) and x_ahead the position of the ramp vehicle ahead (+inf without one).
// Braking starts once the needed deceleration exceeds kHoldStartBrakingMps2 and is bounded below
// by u_min; a vehicle at or past its line brakes at u_min.
#pragma once

#include "mergemu/coordinator/params.hpp"

namespace mergemu::coordinator {

// Above this needed deceleration (m/s^2) the held vehicle cruises (a = 0): braking earlier
// than needed would only slow the ramp down.
inline constexpr double kHoldStartBrakingMps2 = -0.5;

// Where a held vehicle stops: distances before the merge point (m).
struct HoldLine {
  double distance_m{0.0};  // The hold line.
  double margin_m{0.0};    // The stop line once past the hold line.
};

// Positions in m from the merge point along the ramp (negative before it), speed in m/s; the
// result in m/s^2, within [planner.min_accel_mps2, 0].
[[nodiscard]] double HoldAcceleration(const PlannerParams& planner, const HoldLine& line,
                                      double position_m, double speed_mps, double ahead_position_m);

}  // namespace mergemu::coordinator
