#include "mergemu/coordinator/forecast.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::coordinator {

void MainRoadForecast::Keep(ArrivalPrediction prediction, std::span<const std::uint64_t> keys,
                            const Eigen::VectorXd& mu, double made_at_s) {
  const model::Trajectory& t = prediction.trajectory;
  kept_ = prediction.status == PredictionStatus::kPredicted && t.time_s.size() >= 2 &&
          t.position_m.cols() == static_cast<Eigen::Index>(keys.size());
  if (!kept_) return;
  prediction_ = std::move(prediction);
  keys_.assign(keys.begin(), keys.end());
  mu_ = mu;
  made_at_s_ = made_at_s;
}

// The trajectory's rows are on a uniform grid from 0; a time between rows (a step that is not a
// multiple of the prediction's grid) is not reused rather than interpolated.
std::optional<Eigen::Index> MainRoadForecast::RowAt(double now_s) const {
  const std::vector<double>& time = prediction_.trajectory.time_s;
  const double offset_s = now_s - made_at_s_;
  const double grid_s = time[1] - time[0];
  const long row = std::lround(offset_s / grid_s);
  if (row < 0 || row >= static_cast<long>(time.size())) return std::nullopt;
  if (std::abs(time[static_cast<std::size_t>(row)] - offset_s) > 1e-6 * grid_s) return std::nullopt;
  return static_cast<Eigen::Index>(row);
}

std::optional<std::vector<double>> MainRoadForecast::Follow(
    const model::PlatoonState& road, std::span<const std::uint64_t> keys, const Eigen::VectorXd& mu,
    double now_s, const ForecastTolerance& tolerance) const {
  if (!kept_ || !std::equal(keys.begin(), keys.end(), keys_.begin(), keys_.end())) {
    return std::nullopt;
  }
  if (mu.size() != mu_.size() || mu != mu_) return std::nullopt;
  const std::optional<Eigen::Index> row = RowAt(now_s);
  if (!row) return std::nullopt;
  const model::Trajectory& t = prediction_.trajectory;
  const Eigen::Index n = road.position_m.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!(std::abs(road.position_m(i) - t.position_m(*row, i)) <= tolerance.position_m) ||
        !(std::abs(road.speed_mps(i) - t.speed_mps(*row, i)) <= tolerance.speed_mps)) {
      return std::nullopt;
    }
  }
  std::vector<double> arrivals;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& arrival = prediction_.arrival_time_s[static_cast<std::size_t>(i)];
    if (road.position_m(i) < 0.0 && arrival) arrivals.push_back(*arrival);
  }
  return arrivals;
}

}  // namespace mergemu::coordinator
