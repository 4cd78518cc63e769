// Parameters of cooperative merging (cooperation.hpp, docs/coordinator.md "Cooperation"):
// config section coordinator.cooperation, keys equal to the field names, SI units in the names.
#pragma once

#include <optional>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"

namespace mergemu::coordinator {

struct CooperationParams {
  // Off by default: measured in docs/results.md ("Demand"), with it the ramp is served at peak
  // demand, but at sparse demand it costs the merged vehicles' smoothness for little delay.
  bool enabled{false};
  double max_push_mps2{2.5};  // a_c: the largest cooperative term.
  double width_m{25.0};       // w: the term rises from 0 to a_c over this much gap.
  double time_margin_s{0.3};  // D = (t_min + margin) v; covers model and SUMO mismatch.
  double ramp_in_s{2.0};      // beta rises from 0 to 1 over this long after the plan.
  // A vehicle that merged from the ramp and is the leader of the next ramp vehicle's slot gets
  // S((t - t_f) / merged_push_ramp_in_s) of its push beta W' (t_f its own merge time). Pushed in
  // full at once, a vehicle that has just merged below v* was asked its return to v*, raised by
  // g(x > 0), plus a_c, and ran into the cut at u_max in most runs at every demand
  // (docs/coordinator.md, "Cooperation"). 0: pushed in full.
  double merged_push_ramp_in_s{10.0};
  // A candidate is accepted when its predicted gaps are at least t_min + this. At 0.1 s a
  // follower yielding to two ramp vehicles of one slot crossed up to 0.2 s short of t_min
  // (docs/results.md, "Demand"); 0.25 s kept every merge at 0.4-0.5 veh/s at t_min.
  double check_margin_s{0.25};
  // Candidate merge times lie in [t_free, t_free + window_s]: one per slot of the main road's
  // predicted crossings, then the grid t_free + m candidate_step_s; at most max_candidates are
  // predicted (one closed-loop run each) besides the natural plan.
  double window_s{15.0};
  double candidate_step_s{0.5};
  int max_candidates{12};
  // At most this many of those predictions in one control step: a search that needs more goes
  // on from its next candidate at the next step (the ramp vehicle keeps its current command),
  // so that one step's planning stays bounded.
  int max_predictions_per_step{4};
  // RK4 step of a candidate's prediction (s): the forces are smooth away from L, and the step
  // is split where they are not, so 0.05 s keeps crossing times to about 1e-5 s.
  double time_step_s{0.05};
  // The follower's guard (cooperation.hpp, "Guard"): the rate k of its critically damped
  // tracking of the ramp vehicle's path delayed by t_min + time_margin_s (1/s), and the largest
  // deceleration it asks for (m/s^2). 0 for either turns the guard off.
  double guard_rate_per_s{0.6};
  double yield_decel_mps2{2.0};
  double yield_min_speed_mps{0.0};  // The guard slows no follower below this (m/s).
  // The main road's braking guard (cooperation.hpp, "Braking guard"): a vehicle keeps the
  // spacing it needs to stop behind its leader braking at safety_decel_mps2 with
  // safety_margin_m to spare beyond L, approached at rate safety_rate_per_s (1/s). 0 for the
  // deceleration turns it off.
  double safety_decel_mps2{3.0};
  double safety_margin_m{2.0};
  double safety_rate_per_s{1.0};
  // The merge's comfort (m/s^2; 0: off): a candidate is accepted only when the braking guard
  // asks the merged vehicle for at most this much braking behind its leader at t_f, and its
  // prediction keeps the main road within [-merge_comfort_mps2, merge_comfort_mps2] wherever the
  // prediction without it already does; and every vehicle merged from the ramp accelerates at
  // most min(merge_comfort_mps2, u_max) on the main road (road_control.hpp). Off, the planner's
  // bounds stand in for all three.
  double merge_comfort_mps2{0.0};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(enabled));
    a->Visit(MERGEMU_NVP(max_push_mps2));
    a->Visit(MERGEMU_NVP(width_m));
    a->Visit(MERGEMU_NVP(time_margin_s));
    a->Visit(MERGEMU_NVP(ramp_in_s));
    a->Visit(MERGEMU_NVP(merged_push_ramp_in_s));
    a->Visit(MERGEMU_NVP(check_margin_s));
    a->Visit(MERGEMU_NVP(window_s));
    a->Visit(MERGEMU_NVP(candidate_step_s));
    a->Visit(MERGEMU_NVP(max_candidates));
    a->Visit(MERGEMU_NVP(max_predictions_per_step));
    a->Visit(MERGEMU_NVP(time_step_s));
    a->Visit(MERGEMU_NVP(guard_rate_per_s));
    a->Visit(MERGEMU_NVP(yield_decel_mps2));
    a->Visit(MERGEMU_NVP(yield_min_speed_mps));
    a->Visit(MERGEMU_NVP(safety_decel_mps2));
    a->Visit(MERGEMU_NVP(safety_margin_m));
    a->Visit(MERGEMU_NVP(safety_rate_per_s));
    a->Visit(MERGEMU_NVP(merge_comfort_mps2));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

}  // namespace mergemu::coordinator
