// The bidirectional Control-Lyapunov cruise controller (seed eqs. (2)-(5), (11); Karafyllis,
// Theodosis, Papageorgiou 2022), in the uniform form of docs/model.md (reading of the seed, item 2):
//
//   x_i = V'(s_i) - V'(s_{i+1}),   k_i = mu_i + g(x_i),   F_i = -k_i (v_i - v*) + x_i,
//
// with V'(s) := 0 where there is no neighbour (s = +infinity) or the neighbour is farther than
// lambda. Vehicle 1 (index 0) is the most downstream; s_i = x_{i-1} - x_i. Units: s in m,
// v in m/s, x_i and F_i in m/s^2, mu in 1/s.
#pragma once

#include <limits>

#include <Eigen/Core>

#include "mergemu/model/params.hpp"

namespace mergemu::model {

// The gap to a neighbour that does not exist: V'(+inf) = 0.
inline constexpr double kNoNeighbour = std::numeric_limits<double>::infinity();

// V(s) = (lambda - s)^3 / (s - L) on (L, lambda), 0 for s >= lambda, +inf for s <= L.
// (The seed prints the second case as "lambda >= s"; it is s >= lambda: docs/model.md.)
[[nodiscard]] double Potential(const ControllerParams& p, double spacing_m);

// V'(s) = -(lambda - s)^2 (2 s + lambda - 3 L) / (s - L)^2 on (L, lambda), 0 for s >= lambda,
// -inf for s <= L. Always <= 0.
[[nodiscard]] double PotentialSlope(const ControllerParams& p, double spacing_m);

// f(x) = 0 for x <= -eps, (x + eps)^2 / (2 eps) on (-eps, 0), eps/2 + x for x >= 0.
[[nodiscard]] double Smoothing(const ControllerParams& p, double x_mps2);

// g(x) = v_max f(x) / (v* (v_max - v*)) - x / v*   (seed eq. (5)).
[[nodiscard]] double GainShape(const ControllerParams& p, double x_mps2);

// F_i for one vehicle from its own speed and gain and the gaps to its leader (ahead) and its
// follower (behind), each kNoNeighbour when absent. Not finite when a gap is <= L.
[[nodiscard]] double CruiseAcceleration(const ControllerParams& p, double speed_mps, double mu,
                                        double gap_ahead_m, double gap_behind_m);

// F for a whole platoon ordered leader first: accel_mps2(i) = F_i. positions are any common
// reference point along the lane (only differences are used); mu holds one gain per vehicle.
void PlatoonAccelerations(const ControllerParams& p,
                          const Eigen::Ref<const Eigen::VectorXd>& position_m,
                          const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                          const Eigen::Ref<const Eigen::VectorXd>& mu,
                          Eigen::Ref<Eigen::VectorXd> accel_mps2);

}  // namespace mergemu::model
