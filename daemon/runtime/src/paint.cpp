#include "mergemu/runtime/paint.hpp"

#include "mergemu/model/params.hpp"
#include "mergemu/runtime/colours.hpp"

namespace mergemu::runtime {

void PaintRoles(sumo::Simulation& sim, const StepView& view, double ramp_zone_length_m) {
  const model::OptimizerOptions range;  // The gains' range, for the shade.
  const auto paint = [&](const RoadSlot& s, Role role) {
    TrackedVehicle& t = *s.vehicle;
    if (!t.controlled) role = Role::kRampSumo;  // SUMO drives it wherever it is.
    const sumo::Color c = RoleColour(role, t.mu, range.mu_min, range.mu_max);
    if (t.painted && t.painted->r == c.r && t.painted->g == c.g && t.painted->b == c.b) return;
    if (sim.SetColor(*s.id, c) == sumo::CommandStatus::kOk) t.painted = c;
  };
  for (const RoadSlot& s : view.main) {
    paint(s, s.vehicle->metrics.merged ? Role::kMerged : Role::kMain);
  }
  for (const RoadSlot& s : view.ramp) {
    if (s.vehicle->schedule.plan) {
      paint(s, Role::kRampPlanned);
    } else {
      paint(s, s.position_m >= -ramp_zone_length_m ? Role::kRampHeld : Role::kRampSumo);
    }
  }
}

}  // namespace mergemu::runtime
