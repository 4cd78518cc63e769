// The control phase's laws for one step, both roads:
//
//   main road: F_i of seed eq. (2) for every vehicle with its own gain mu_i, its leader and
//     follower (V' = 0 beyond lambda) and, with cooperation, the planned ramp vehicles as virtual
//     vehicles in its interaction term (cooperation.hpp); speeds enter the law capped at v_max,
//     the controller's state space; with the merge's comfort (cooperation.merge_comfort_mps2)
//     a vehicle merged from the ramp (its plan in main_plans) accelerates at most
//     MergedAccelerationCut;
//   ramp: a planned vehicle its cubic's speed one step ahead, a = (v(t + dt) - v) / dt, with
//     v(t_f) held past t_f (its front not yet on the merge edge); an unplanned one in the control
//     zone the hold law (hold.hpp); one before the zone nothing (SUMO drives it).
//
// Pure: plain structs and Eigen; the caller selects the roads and sends the commands.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mergemu/coordinator/cooperation.hpp"
#include "mergemu/coordinator/hold.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

// The main road this step, leader first, and the ramp as the scheduler sees it.
struct MainRoadInput {
  const model::PlatoonState* road{nullptr};  // Positions from the merge point, speeds as read.
  const Eigen::VectorXd* mu{nullptr};        // One gain per vehicle.
  std::span<const std::uint64_t> keys;       // Stable per vehicle (the virtual slots' keys).
  std::span<const RampVehicle> ramp;         // Most downstream first (virtual vehicles).
  double now_s{0.0};
  std::span<const RampPlanState* const> main_plans;  // Per main-road vehicle (VirtualVehicles).
};

// accel_mps2(i) = F_i above (resized to the road). With cooperation off, or no planned ramp
// vehicle, it is the seed's law alone. `scratch` is reused between calls.
void MainRoadAccelerations(const CoordinatorParams& params,
                           const model::ControllerParams& controller, const MainRoadInput& in,
                           std::vector<VirtualState>& scratch, Eigen::VectorXd& accel_mps2);

// One ramp vehicle's command (m/s^2), empty before the control zone without a plan. `held` is
// set when the hold law gave it. Positions in m from the merge point, negative before it;
// ahead_position_m is the ramp vehicle ahead's (+inf without one).
struct RampCommand {
  std::optional<double> accel_mps2;
  bool held{false};
};
[[nodiscard]] RampCommand RampAcceleration(const PlannerParams& planner, const HoldLine& hold,
                                           const RampPlanState& state, double position_m,
                                           double speed_mps, double ahead_position_m, double now_s,
                                           double step_s);

}  // namespace mergemu::coordinator
