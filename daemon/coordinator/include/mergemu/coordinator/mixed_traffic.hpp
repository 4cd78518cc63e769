// The commands of controlled vehicles among vehicles SUMO drives (mixed traffic,
// loop.penetration < 1): the seed's laws assume every neighbour follows eq. (1), and a vehicle
// SUMO drives does not. A SUMO-driven vehicle keeps its own gaps (its minGap and tau), brakes
// up to its emergency deceleration and, on the ramp, merges by SUMO's junction model into gaps
// the controlled vehicles were not planned for; eq. (1)'s repulsion V'(s) then diverges as the
// spacing nears L (docs/daemon.md, "Mixed traffic").
//
// The filter on the law's command a (F_i, or the ramp's cubic or hold law), in order:
//   1. cut to the coordinator's bounds [u_min, u_max] (a = -inf, a gap at or below L: u_min);
//   2. the braking guard toward every vehicle it must stay behind (BrakingGuardAcceleration):
//      the real leader, controlled or not (a controlled leader may itself be braking beyond
//      u_min for a SUMO-driven one), and a ramp vehicle SUMO merges first;
//   3. at most u_min toward a SUMO-driven one nearer than L + safety_margin_m: the guard, a
//      smooth approach to its margin, lets a vehicle close on a leader that accelerates, which
//      side by side at the merge point (spacing below L) is a collision;
//   4. never below floor_mps2 (loop.fallback_decel_mps2, SUMO's emergency deceleration): what
//      lies beyond cannot be realised, and a collision SUMO counts is the honest outcome then.
// The result lies in [floor_mps2, u_max]; below u_min only where a guard asks for it.
#pragma once

#include <span>

#include "mergemu/coordinator/cooperation_params.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

// A vehicle another one must stay behind, measured along the road the two will share:
// positions from the merge point, so a ramp vehicle is projected onto the main road.
struct Obstacle {
  double spacing_m{0.0};   // Its position minus the vehicle's (front to front), m.
  double speed_mps{0.0};
  double accel_mps2{0.0};  // Realised over the last step (0 where unknown).
  bool sumo_driven{false}; // It does not follow the seed's laws.
};

// The filtered command (above), m/s^2. law_accel_mps2 may be +-inf or NaN (NaN and -inf: a
// gap at or below L, taken as u_min before the guards).
[[nodiscard]] double MixedTrafficCommand(const model::ControllerParams& controller,
                                         const CooperationParams& safety,
                                         const PlannerParams& bounds, double floor_mps2,
                                         double law_accel_mps2, double speed_mps,
                                         std::span<const Obstacle> obstacles);

// When a vehicle distance_m before a point reaches it, at speed_mps and accelerating at
// max(accel_mps2, 0) (s): d / v without acceleration, (sqrt(v^2 + 2 a d) - v) / a with it,
// +inf standing without acceleration, 0 at or past the point. A ramp vehicle SUMO drives that
// has started to accelerate towards the merge point is there sooner than its speed says.
[[nodiscard]] double ArrivalTimeS(double distance_m, double speed_mps, double accel_mps2);

}  // namespace mergemu::coordinator
