// Parameters of cooperative merging (cooperation.hpp, docs/coordinator.md "Cooperation"):
// config section coordinator.cooperation, keys equal to the field names, SI units in the names.
#pragma once

#include <string>

namespace mergemu::coordinator {

// Config section coordinator.cooperation (keys equal to the field names).
struct CooperationParams {
  bool enabled{true};
  double max_push_mps2{2.5};  // a_c: the largest cooperative term.
  double width_m{25.0};       // w: the term rises from 0 to a_c over this much gap.
  double time_margin_s{0.3};  // D = (t_min + margin) v; covers model and SUMO mismatch.
  double ramp_in_s{2.0};      // beta rises from 0 to 1 over this long after the plan.
  double check_margin_s{
      0.1};  // A candidate is accepted when its predicted gaps are >= t_min + this.
  double candidate_step_s{0.5};  // Candidate merge times t_free + m step ...
  int max_candidates{12};        // ... for m < max_candidates (one closed-loop run each).
  // RK4 step of a candidate's prediction (s): the forces are smooth away from L, and the step
  // is split where they are not, so 0.05 s keeps crossing times to about 1e-5 s at a fifth of
  // the cost of the arrival prediction's 0.02 s.
  double time_step_s{0.05};

  [[nodiscard]] bool IsValid(std::string* message) const;
};

}  // namespace mergemu::coordinator
