#include "mergemu/coordinator/mixed_traffic.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mergemu/coordinator/cooperation.hpp"

namespace mergemu::coordinator {

double MixedTrafficCommand(const model::ControllerParams& controller,
                           const CooperationParams& safety, const PlannerParams& bounds,
                           double floor_mps2, double law_accel_mps2, double speed_mps,
                           std::span<const Obstacle> obstacles) {
  // NaN only arises from a gap at or below L (V' = -inf): the most braking the bounds allow.
  const double law = std::isnan(law_accel_mps2) ? bounds.min_accel_mps2 : law_accel_mps2;
  double a = std::clamp(law, bounds.min_accel_mps2, bounds.max_accel_mps2);
  const double tight_m = controller.min_spacing_m + safety.safety_margin_m;
  for (const Obstacle& o : obstacles) {
    const double leader_a = std::isfinite(o.accel_mps2) ? o.accel_mps2 : 0.0;
    a = std::min(a, BrakingGuardAcceleration(controller, safety, o.spacing_m, speed_mps,
                                             o.speed_mps, leader_a));
    // Inside L + margin of a vehicle SUMO drives the guard's smooth return to the margin is not
    // enough: SUMO's model may keep it there (side by side before the merge point) or cut in.
    if (o.sumo_driven && o.spacing_m < tight_m) a = std::min(a, bounds.min_accel_mps2);
  }
  return std::max(a, floor_mps2);
}

double ArrivalTimeS(double distance_m, double speed_mps, double accel_mps2) {
  if (!(distance_m > 0.0)) return 0.0;
  const double v = std::max(speed_mps, 0.0);
  const double a = std::isfinite(accel_mps2) ? std::max(accel_mps2, 0.0) : 0.0;
  // The root of d = v t + a t^2 / 2 in the form without cancellation: d / v at a = 0.
  const double denominator = v + std::sqrt(v * v + 2.0 * a * distance_m);
  return denominator > 0.0 ? 2.0 * distance_m / denominator
                           : std::numeric_limits<double>::infinity();
}

}  // namespace mergemu::coordinator
