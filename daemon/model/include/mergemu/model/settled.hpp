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

// The settled state along an even grid of times first_s, first_s + step_s, ... (first_s >= 0),
// in order, each by one multiplication per vehicle: exp(-k_i t) advanced by exp(-k_i step_s),
// where SettledStateAt takes an exp and an expm1 per vehicle and time. It agrees with
// SettledStateAt to rounding (about 1e-12 relative over 10^4 steps: tested); the recorded
// predictions of the main road spend most of their time in this tail.
class SettledGrid {
 public:
  SettledGrid(const ControllerParams& p, const Eigen::Ref<const Eigen::VectorXd>& position_m,
              const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
              const Eigen::Ref<const Eigen::VectorXd>& mu, double first_s, double step_s);
  // The state at the next grid time (the first call: first_s).
  void Next(Eigen::Ref<Eigen::VectorXd> position_out, Eigen::Ref<Eigen::VectorXd> speed_out,
            Eigen::Ref<Eigen::VectorXd> accel_out);

 private:
  double v_star_;
  double first_s_, step_s_;
  long next_{0};  // The next state's index: its time is first_s + next step_s (not a running sum).
  Eigen::VectorXd x0_, e_, k_, decay_, factor_;  // Per vehicle: exp(-k t) and exp(-k step).
};

}  // namespace mergemu::model
