#include "mergemu/coordinator/road_control.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::coordinator {
namespace {

// The merge's comfort on the accelerating side: a vehicle that merged from the ramp returns to
// v* at no more than MergedAccelerationCut. The braking side is the cooperative planner's check
// at t_f; this side needs no check, since accelerating less never closes the gap to the leader
// and the vehicle behind keeps its own guards. Without merge_comfort_mps2 the cut is u_max,
// which CooperativeAccelerations has applied already.
void CutMergedVehicles(const CoordinatorParams& params, const MainRoadInput& in,
                       Eigen::VectorXd& accel_mps2) {
  if (!params.cooperation.enabled || !(params.cooperation.merge_comfort_mps2 > 0.0)) return;
  const double cut = MergedAccelerationCut(params.cooperation, params.planner);
  const auto n = std::min<std::size_t>(in.main_plans.size(), accel_mps2.size());
  for (std::size_t i = 0; i < n; ++i) {
    const RampPlanState* merged = in.main_plans[i];
    if (merged == nullptr || !merged->plan) continue;
    double& a = accel_mps2(static_cast<Eigen::Index>(i));
    if (std::isfinite(a)) a = std::min(a, cut);  // A non-finite force is the caller's to refuse.
  }
}

}  // namespace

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
  CutMergedVehicles(params, in, accel_mps2);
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
