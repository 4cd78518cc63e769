#include "mergemu/coordinator/road_control.hpp"

#include <algorithm>

namespace mergemu::coordinator {

void MainRoadAccelerations(const CoordinatorParams& params,
                           const model::ControllerParams& controller, const MainRoadInput& in,
                           std::vector<VirtualState>& scratch, Eigen::VectorXd& accel_mps2) {
  const model::PlatoonState& road = *in.road;
  scratch.clear();
  std::vector<VirtualVehicle> virtuals;  // The states' plans point into it.
  if (params.cooperation.enabled && road.position_m.size() > 0) {
    virtuals =
        VirtualVehicles(controller, in.ramp, in.keys, road.position_m, in.now_s, in.main_plans);
    for (const VirtualVehicle& w : virtuals) {
      scratch.push_back(StateAt(params.cooperation, w, in.now_s,
                                MergedAccelerationCut(params.cooperation, params.planner)));
    }
  }
  accel_mps2.resize(road.position_m.size());
  // Without virtual vehicles this is seed eq. (2) term for term (the interaction is only the
  // real neighbours' V'); one law for both keeps the two modes from drifting apart.
  CooperativeAccelerations(controller, params.cooperation, params.planner, road.position_m,
                           road.speed_mps, *in.mu, scratch, accel_mps2);
}

RampCommand RampAcceleration(const PlannerParams& planner, const HoldLine& hold,
                             const RampPlanState& state, double position_m, double speed_mps,
                             double ahead_position_m, double now_s, double step_s) {
  if (state.plan) {
    const double t_next = std::min(now_s + step_s, state.plan->end_time_s());
    return {(state.plan->Speed(t_next) - speed_mps) / step_s, false};
  }
  if (position_m < -planner.ramp_zone_length_m) return {};
  return {HoldAcceleration(planner, hold, position_m, speed_mps, ahead_position_m), true};
}

}  // namespace mergemu::coordinator
