// The closed loop once the zone has settled: when every spacing stays >= lambda, V' vanishes on
// both sides of every vehicle (x_i = 0), so k_i = mu_i + g(0) is constant and each vehicle
// relaxes alone (the sparse-traffic closed form of docs/model.md). With e_i = v_i(0) - v*,
//
//   v_i(t) = v* + e_i exp(-k_i t),            F_i(t) = -k_i e_i exp(-k_i t),
//   x_i(t) = x_i(0) + v* t + e_i (1 - exp(-k_i t)) / k_i,
//   J over [0, T] = sum_i k_i e_i^2 (1 - exp(-2 k_i T)) / 2.
//
// |F_i| and |v_i - v*| decrease monotonically, so their extremes lie at t = 0 and t = T; the
// spacing s_i(t) has at most one interior extremum (where e_{i-1} exp(-k_{i-1} t) equals
// e_i exp(-k_i t)), so whether it stays >= lambda over [0, T] is decided exactly.
#pragma once

#include <Eigen/Core>

#include "mergemu/model/params.hpp"

namespace mergemu::model {

struct SettledTail {
  bool applies{false};  // Every spacing >= lambda over all of [0, T] (always, for one vehicle).
  double cost{0.0};     // J over [0, T], (m/s^2)^2 s.
  double max_accel_mps2{0.0};
  double min_accel_mps2{0.0};
  double min_spacing_m{0.0};  // +inf for a single vehicle.
  double min_speed_mps{0.0};
  double max_speed_mps{0.0};
};

// The tail from state (position_m, speed_mps), leader first, with gains mu over duration_s.
[[nodiscard]] SettledTail SettledTailFrom(const ControllerParams& p,
                                          const Eigen::Ref<const Eigen::VectorXd>& position_m,
                                          const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                                          const Eigen::Ref<const Eigen::VectorXd>& mu,
                                          double duration_s);

// The settled state after t_s (only meaningful where SettledTailFrom applies).
void SettledStateAt(const ControllerParams& p, const Eigen::Ref<const Eigen::VectorXd>& position_m,
                    const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                    const Eigen::Ref<const Eigen::VectorXd>& mu, double t_s,
                    Eigen::Ref<Eigen::VectorXd> position_out, Eigen::Ref<Eigen::VectorXd> speed_out,
                    Eigen::Ref<Eigen::VectorXd> accel_out);

}  // namespace mergemu::model
