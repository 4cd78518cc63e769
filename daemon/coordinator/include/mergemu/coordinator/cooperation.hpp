// Cooperative merging: the main road makes room for a planned ramp vehicle before it arrives
// (docs/coordinator.md, "Cooperation"). A planned ramp vehicle takes a slot in the main road (the
// real vehicles ahead of the slot cross before its t_f) and its two real neighbours take it into
// their interaction terms of the seed's controller:
//
//   x_i = V'(s_i) - V'(s_{i+1})                     (seed eq. (2), real neighbours, range lambda)
//         + beta W'(g_lead)                         (i is the first real vehicle behind a slot)
//         - beta W'(g_follow)                       (i is the last real vehicle ahead of one)
//   k_i = mu_i + g(x_i),   F_i = -k_i (v_i - v*) + x_i (seed eqs. (2), (4)),
//
// where the gap to the virtual vehicle is its time gap to the merge in metres at v_i (tau =
// t_f - t): g_lead = -x_i - tau v_i for the follower, g_follow = x_i + tau v_i for the leader,
//
//   W'(g) = -a_c S((D_i - g) / w),   S(z) = 3 z^2 - 2 z^3 on [0, 1], 0 below, 1 above,
//   D_i = (t_min + margin) v_i + w   (full push once the time gap is below t_min + margin),
//
// and beta = S((t - t_plan) / ramp_in) so that the term grows smoothly from the plan on. W' is
// C^1, non-positive and bounded by a_c.
//
// Guard. W' makes room early and smoothly but is soft: how much room it opens is the model's
// prediction. The follower of a slot also keeps a hard time gap to the ramp vehicle's plan: with
// h = t_min + margin and P(t) = v_f (t - h - t_f) the point that crosses the merge point h after
// the ramp vehicle at its terminal speed, the follower keeps x_i <= P, so that it is at the merge
// point no earlier than t_f + h. As an exponential control barrier (a double pole at -k on
// e = P - x_i) its acceleration is capped:
//
//   F_i <= max(2 k (v_f - v_i) + k^2 (P - x_i), -u_y clamp((v_i - v_y) / 5 m/s, 0, 1)),
//
// active from the plan until t_f + h while x_i < 0, also after the ramp vehicle merged (then it
// is the follower's real leader). The cap binds only where the follower would otherwise be too
// early; u_y (yield_decel_mps2) bounds what it asks, and it fades out above v_y
// (yield_min_speed_mps): a follower is not stopped for a merge (the recheck replans the ramp
// vehicle behind it instead).
//
// Braking guard. Holding followers back makes the vehicles behind them close in, which the
// seed's V' (range lambda) sees late, near L, where it is unbounded. Every main-road vehicle
// therefore also keeps the spacing it needs to stop behind its leader should both brake at d
// (safety_decel_mps2), with m (safety_margin_m) beyond L to spare:
//
//   b = s - L - m - (v_i^2 - v_l^2) / (2 d),   F_i <= (d (v_l - v_i) + v_l a_l + d k_b b) / v_i,
//
// the first-order barrier b' >= -k_b b (k_b = safety_rate_per_s), with a_l the leader's command
// of the same instant (leader first). In steady traffic (v_i = v_l, a_l = 0) it binds only
// below s = L + m. Both guards are caps: accelerating less never closes a gap to the leader.
// Commands are also cut at the planner's u_max (the seed's return to v* from far below is not
// bounded) and at its u_min except where the braking guard asks for more (V' is unbounded near L
// and large in slow queues; the braking guard, not V', keeps the spacing to stop). The real-real terms are kept unchanged, so spacing
// between real vehicles stays above L as in the seed; x_i enters through g, so speeds stay in
// [0, v_max]; where the seed's own F_i is within the planner's acceleration bounds the
// cooperative F_i is cut to them. After its t_f a virtual vehicle is on the main road: it settles
// from v_f towards v* as the free-road response of seed eq. (2) and its neighbours see it through
// V' like a real vehicle. Pure: plain structs and Eigen.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mergemu/coordinator/arrivals.hpp"
#include "mergemu/coordinator/cooperation_params.hpp"
#include "mergemu/coordinator/cubic.hpp"
#include "mergemu/coordinator/planner.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

// S above.
[[nodiscard]] double SmoothStep(double z);
// W'(s; D) above, in [-a_c, 0].
[[nodiscard]] double CooperativeSlope(const CooperationParams& p, double gap_m, double range_m);

// A planned ramp vehicle and its slot: `slot` real vehicles (of the platoon, leader first) are
// ahead of it. Virtual vehicles of one slot are ordered by t_f (first in, first out).
struct VirtualVehicle {
  CubicTrajectory plan;
  int slot{0};
  double start_time_s{0.0};  // When the cooperation began (beta's clock).
  // After t_f the real vehicle it becomes is driven by seed eq. (2); on a free road that is
  // v = v* + (v_f - v*) exp(-k (t - t_f)) with k = mu + g(0) (SettleRate).
  double desired_speed_mps{30.0};
  double settle_rate_per_s{0.5};
  // A ramp vehicle that already merged and is on the main road as a real vehicle (the loop's
  // view): only its guard acts, on the real vehicle behind it (slot = its index + 1).
  bool on_road{false};
};

// k above for a vehicle of gain mu (1/s).
[[nodiscard]] double SettleRate(const model::ControllerParams& controller, double mu);

// A virtual vehicle of `plan` in `slot`, cooperating from start_s, settling as a vehicle of
// gain model::kBaselineMu after its t_f.
[[nodiscard]] VirtualVehicle MakeVirtualVehicle(const model::ControllerParams& controller,
                                                const CubicTrajectory& plan, int slot,
                                                double start_s);

// A virtual vehicle at one instant.
struct VirtualState {
  double position_m{0.0};  // On its plan (from the merge point along the ramp).
  double speed_mps{0.0};
  double time_to_merge_s{0.0};  // t_f - t before its t_f.
  int slot{0};
  double weight{1.0};   // beta.
  bool merged{false};   // Past its t_f: a neighbour through V', not W'.
  bool on_road{false};  // VirtualVehicle::on_road: neither V' nor W', the guard only.
  double time_s{0.0};
  const CubicTrajectory* plan{nullptr};  // The guard's path (null: no guard).
};

// The share of the push a real vehicle gets as the leader of a slot: S((t - t_f) /
// merged_push_ramp_in_s) when own_merge (the on-road entry of its own plan, t_f its merge) is
// given and that parameter is > 0, else 1.
[[nodiscard]] double MergedPushWeight(const CooperationParams& p, const VirtualState* own_merge);

// The leader's guard: a floor (-inf when it does not act) that keeps the last real vehicle ahead
// of a slot ahead of Q(t) = v_f (t + h - t_f), the point crossing h before the ramp vehicle,
// until t_f: max(F_i, min(2 k (v_f - v_i) + k^2 (Q - x_i), u_y)), below the caps that follow.
[[nodiscard]] double LeadGuardAcceleration(const CooperationParams& p, double delay_s,
                                           const VirtualState& s, double x_m, double v_mps);

// The braking guard's cap (above) on a vehicle at v_mps spacing_m behind a leader at
// leader_v_mps accelerating at leader_a_mps2; +inf when turned off.
[[nodiscard]] double BrakingGuardAcceleration(const model::ControllerParams& controller,
                                              const CooperationParams& p, double spacing_m,
                                              double v_mps, double leader_v_mps,
                                              double leader_a_mps2);

// The guard's cap on the acceleration of a follower at (x_m, v_mps) behind virtual vehicle s
// (above); +inf when it does not act (no plan, past t_f + h, follower past the merge point).
[[nodiscard]] double GuardAcceleration(const CooperationParams& p, double delay_s,
                                       const VirtualState& s, double x_m, double v_mps);

// Where the virtual vehicle is at time t: its cubic up to t_f, then the free-road response from
// x = 0 at v_f, k (v* - v) with the loop's cut at max_accel_mps2 (the planner's u_max; +inf for
// none): at u_max until v* - u_max / k, the exponential from there. Without the cut a vehicle
// merging at 3 m/s would be predicted at 15 m/s a second later instead of 6.5.
[[nodiscard]] VirtualState StateAt(const CooperationParams& p, const VirtualVehicle& v, double t_s,
                                   double max_accel_mps2);
// StateAt's max_accel_mps2 for the loop these parameters drive: with cooperation on, u_max (its
// commands are cut there), or min(u_max, merge_comfort_mps2) when that is set (a merged
// vehicle's are cut there); +inf without cooperation.
[[nodiscard]] double MergedAccelerationCut(const CooperationParams& p, const PlannerParams& planner);

// F_i of every real vehicle with the virtual ones in the interaction terms (above). `virtuals`
// sorted by slot, then by position decreasing (the order of t_f). `planner` gives t_min and the
// acceleration bounds: where the seed's own F_i is within them, the cooperative F_i is kept
// within them too (the cooperative part is cut, never the seed's).
void CooperativeAccelerations(const model::ControllerParams& controller, const CooperationParams& p,
                              const PlannerParams& planner,
                              const Eigen::Ref<const Eigen::VectorXd>& position_m,
                              const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                              const Eigen::Ref<const Eigen::VectorXd>& mu,
                              const std::vector<VirtualState>& virtuals,
                              Eigen::Ref<Eigen::VectorXd> accel_mps2);

// The closed loop of the real vehicles with the virtual ones moving on their plans, integrated
// by RK4 (horizon.time_step_s, steps split in halves up to horizon.max_step_halvings when a
// result is not finite or leaves Omega) from now_s until now_s + horizon.horizon_s or stop_s,
// whichever is first.
struct CooperativePrediction {
  PredictionStatus status{PredictionStatus::kInvalidInput};
  std::string message;
  std::vector<std::optional<double>> arrival_time_s;  // Per real vehicle, as PredictArrivals.
  double min_spacing_m{0.0};                          // Between real vehicles.
  double min_accel_mps2{0.0};
  double max_accel_mps2{0.0};
  double min_speed_mps{0.0};
  double max_speed_mps{0.0};
  // The real vehicles at probe_time_s when the prediction reached it (empty otherwise):
  // positions (m, from the merge point) and speeds (m/s), linear between the steps, and the
  // accelerations at the start of that step (m/s^2).
  Eigen::VectorXd probe_position_m;
  Eigen::VectorXd probe_speed_mps;
  Eigen::VectorXd probe_accel_mps2;
  [[nodiscard]] std::vector<double> KnownTimes() const;
};

[[nodiscard]] CooperativePrediction PredictCooperativeArrivals(
    const model::ControllerParams& controller, const CooperationParams& p,
    const PlannerParams& planner, const model::HorizonOptions& horizon,
    const model::PlatoonState& road, const Eigen::VectorXd& mu,
    const std::vector<VirtualVehicle>& virtuals, double now_s, double stop_s,
    double probe_time_s = std::numeric_limits<double>::quiet_NaN());

// The slot a merge at tf_s takes: the real vehicles at or past the merge point, and those
// predicted to cross before tf_s, are ahead (arrivals in the platoon's order).
[[nodiscard]] int SlotFor(const model::PlatoonState& road,
                          const std::vector<std::optional<double>>& arrival_time_s, double tf_s);

// One ramp vehicle's cooperative planning request: the merge request (its main_arrival_times_s
// are the crossings that already happened; the main road is given as a state), the main road and
// its gains, and the virtual vehicles already scheduled.
struct CooperativeRequest {
  MergeRequest merge;
  model::PlatoonState road;
  Eigen::VectorXd mu;
  std::vector<VirtualVehicle> scheduled;
  // Terminal speeds to try after merge.terminal_speed_mps, in order (e.g. a grid nearest to it
  // first): a cubic to a fixed v_f meets the bounds only for a narrow band of t_f.
  std::vector<double> terminal_speeds_mps;
  // The main road's prediction with the scheduled virtual vehicles, when the caller has it
  // (PredictCooperativeArrivals over the whole horizon); computed here otherwise.
  std::optional<CooperativePrediction> base;
  // A search resumed from an earlier step: only candidates later than this are tried.
  double resume_after_tf_s{-std::numeric_limits<double>::infinity()};
};

struct CooperativePlan {
  MergePlan plan;                  // Planned, or the reason nothing was found.
  VirtualVehicle vehicle;          // Planned only: the new virtual vehicle.
  bool natural{false};             // Planned in a gap the main road already had.
  double terminal_speed_mps{0.0};  // Planned only: the v_f of the plan.
  int closed_loop_runs{0};
  CooperativePrediction prediction;  // Planned only: with the new virtual vehicle.
  // Not planned because max_predictions_per_step ran out: the search goes on after
  // last_tried_tf_s (CooperativeRequest::resume_after_tf_s) at the next step.
  bool out_of_budget{false};
  double last_tried_tf_s{-std::numeric_limits<double>::infinity()};
};

// The earliest merge time among the candidates {t_nat} U {t_free + m step} (t_nat the plan in
// the main road's predicted gaps, t_free the earliest merge ignoring the main road, over the
// terminal speeds; each t_free + m step with the first terminal speed whose cubic meets the
// planner's bounds there; at most max_candidates predictions) whose
// predicted response, with the new virtual vehicle in place, meets for every real vehicle
// |t_j - t_f| >= t_min + check_margin on the slot's side, keeps every scheduled ramp plan
// >= t_min from the real crossings, and stays within the planner's acceleration bounds. Only
// candidates later than request.resume_after_tf_s are tried, at most max_predictions_per_step
// of them (the base prediction, when computed here, counts); out_of_budget says the search
// stopped there rather than ran out of candidates.
[[nodiscard]] CooperativePlan PlanCooperativeMerge(const PlannerParams& planner,
                                                   const CooperationParams& p,
                                                   const model::ControllerParams& controller,
                                                   const model::HorizonOptions& horizon,
                                                   const CooperativeRequest& request);

}  // namespace mergemu::coordinator
