// Colours of the vehicles in sumo-gui by their role in the loop, shaded by their gain mu
// (docs/daemon.md). Pure: a role and a gain in, a colour out.
//
//   main road (never merged): blue    ramp, planned: green     ramp, held: red
//   merged (main road, came from the ramp): magenta    ramp, driven by SUMO (before its zone or
//   while it waits to be planned again): yellow
//
// A gain shades its colour from dark (mu = mu_min) to full (mu = mu_max):
//   c = base (0.35 + 0.65 s),   s = clamp((mu - mu_min) / (mu_max - mu_min), 0, 1),
// quantised to 20 levels so that a vehicle is recoloured only when its gain moves visibly.
#pragma once

#include <cmath>

#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

enum class Role { kMain, kMerged, kRampPlanned, kRampHeld, kRampSumo };

inline sumo::Color RoleColour(Role role, double mu, double mu_min, double mu_max) {
  sumo::Color base;
  switch (role) {
    case Role::kMain:
      base = {40, 110, 255, 255};
      break;
    case Role::kMerged:
      base = {230, 50, 230, 255};
      break;
    case Role::kRampPlanned:
      return {40, 200, 60, 255};
    case Role::kRampHeld:
      return {235, 40, 40, 255};
    case Role::kRampSumo:
      return {235, 205, 40, 255};
  }
  constexpr double kLevels = 20.0;
  double s = std::isfinite(mu) && mu_max > mu_min ? (mu - mu_min) / (mu_max - mu_min) : 1.0;
  s = std::round(std::fmin(1.0, std::fmax(0.0, s)) * kLevels) / kLevels;
  const double f = 0.35 + 0.65 * s;
  auto scale = [f](std::uint8_t c) { return static_cast<std::uint8_t>(std::lround(c * f)); };
  return {scale(base.r), scale(base.g), scale(base.b), 255};
}

}  // namespace mergemu::runtime
