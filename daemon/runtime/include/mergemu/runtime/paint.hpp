// For sumo-gui: every vehicle of the step's view coloured by its role in the loop, shaded by its
// gain (colours.hpp). A colour is sent (one SetColor) only when it differs from the one last sent
// to that vehicle, which TrackedVehicle::painted keeps.
#pragma once

#include "mergemu/runtime/step_view.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

// ramp_zone_length_m: a ramp vehicle without a plan inside the zone is held, before it SUMO's.
void PaintRoles(sumo::Simulation& sim, const StepView& view, double ramp_zone_length_m);

}  // namespace mergemu::runtime
