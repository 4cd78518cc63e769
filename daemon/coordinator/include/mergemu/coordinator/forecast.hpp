// The main road's arrival prediction kept between steps and reused while the road follows it.
//
// The main road is driven by the same closed loop the prediction integrates (seed eqs. (1)-(2)),
// so a prediction made at t_p still holds at a later t as long as the road is the same vehicles,
// in the same order, with the same gains, and each vehicle's read state lies within a tolerance of
// the state the prediction gave it at t. The loop actuates the controller's acceleration held over
// each step (a zero-order hold) where the model integrates it continuously, and SUMO may refuse
// a speed: both show as a drift between the read and the predicted state, and past the
// tolerance the prediction is made again. A position error dx at speed v moves an arrival by about
// dx / v: 0.05 m at 10 m/s is 5 ms, against the t_min of seconds the planner keeps between
// arrivals.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mergemu/coordinator/arrivals.hpp"
#include "mergemu/model/closed_loop.hpp"

namespace mergemu::coordinator {

struct ForecastTolerance {
  double position_m{0.05};
  double speed_mps{0.05};
};

class MainRoadForecast {
 public:
  // Keeps a prediction made at `made_at_s` for the road whose vehicles are `keys` (any stable
  // identity, one per vehicle in the platoon's order) driven with gains `mu`. Only a prediction
  // over the whole horizon with its trajectory is kept; any other clears what was kept.
  void Keep(ArrivalPrediction prediction, std::span<const std::uint64_t> keys,
            const Eigen::VectorXd& mu, double made_at_s);

  void Clear() { kept_ = false; }

  // The kept arrival times (absolute, s) of the vehicles still before the merge point in `road`,
  // in the platoon's order, when `road` at `now_s` follows the kept prediction (same keys, same
  // gains, now_s on its time grid within its trajectory, every position and speed within
  // `tolerance`); otherwise empty.
  [[nodiscard]] std::optional<std::vector<double>> Follow(const model::PlatoonState& road,
                                                          std::span<const std::uint64_t> keys,
                                                          const Eigen::VectorXd& mu, double now_s,
                                                          const ForecastTolerance& tolerance) const;

 private:
  [[nodiscard]] std::optional<Eigen::Index> RowAt(double now_s) const;

  bool kept_{false};
  ArrivalPrediction prediction_;
  std::vector<std::uint64_t> keys_;
  Eigen::VectorXd mu_;
  double made_at_s_{0.0};
};

}  // namespace mergemu::coordinator
