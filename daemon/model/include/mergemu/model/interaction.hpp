// F_i of the cruise controller from its interaction term (seed eqs. (2), (4)):
//
//   k_i = mu_i + g(x_i),   F_i = -k_i (v_i - v*) + x_i,
//
// shared by the seed's platoon (controller.cpp, x_i from the real neighbours) and the cooperative
// main road (coordinator/cooperation.cpp, x_i with the virtual vehicles' terms added). Units: v
// in m/s, mu in 1/s, x and F in m/s^2.
#pragma once

#include "mergemu/model/controller.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::model {

[[nodiscard]] inline double ForceFromInteraction(const ControllerParams& p, double speed_mps,
                                                 double mu, double x_mps2) {
  const double k = mu + GainShape(p, x_mps2);
  return -k * (speed_mps - p.desired_speed_mps) + x_mps2;
}

}  // namespace mergemu::model
