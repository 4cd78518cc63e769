#include "mergemu/runtime/main_prediction.hpp"

#include <limits>

namespace mergemu::runtime {

bool MainRoadPredictor::Predict(const StepView& view, const Eigen::VectorXd& mu, bool cooperating,
                                std::vector<double>& arrivals, RunMetrics& metrics) {
  if (view.main.empty()) return true;
  return cooperating ? PredictWithRamp(view, mu, arrivals, metrics)
                     : PredictAlone(view, mu, arrivals, metrics);
}

bool MainRoadPredictor::PredictAlone(const StepView& view, const Eigen::VectorXd& mu,
                                     std::vector<double>& arrivals, RunMetrics& metrics) {
  if (auto kept = forecast_.Follow(view.model_road, view.main_keys, mu, view.time_s,
                                   coordinator::ForecastTolerance{})) {
    ++metrics.predictions_reused;
    arrivals.insert(arrivals.end(), kept->begin(), kept->end());
    return true;
  }
  coordinator::ArrivalPrediction prediction = coordinator::PredictArrivals(
      params_.controller, params_.coordinator.prediction, view.model_road, mu, view.time_s);
  ++metrics.predictions;
  if (prediction.status == coordinator::PredictionStatus::kInvalidInput) return false;
  for (const auto& t : prediction.arrival_time_s) {
    if (t) arrivals.push_back(*t);
  }
  forecast_.Keep(std::move(prediction), view.main_keys, mu, view.time_s);
  return true;
}

bool MainRoadPredictor::PredictWithRamp(const StepView& view, const Eigen::VectorXd& mu,
                                        std::vector<double>& arrivals, RunMetrics& metrics) {
  const std::vector<coordinator::VirtualVehicle> virtuals =
      coordinator::VirtualVehicles(params_.controller, view.ramp_vehicles, view.main_keys,
                                   view.main_road.position_m, view.time_s, view.main_plans);
  const coordinator::CoordinatorParams& c = params_.coordinator;
  cooperative_ = coordinator::PredictCooperativeArrivals(
      params_.controller, c.cooperation, c.planner, c.prediction, view.model_road, mu, virtuals,
      view.time_s, std::numeric_limits<double>::infinity());
  ++metrics.predictions;
  if (cooperative_.status == coordinator::PredictionStatus::kInvalidInput) return false;
  for (double t : cooperative_.KnownTimes()) arrivals.push_back(t);
  return true;
}

coordinator::CooperativeRoad MainRoadPredictor::CooperativeRoad(
    const StepView& view, const Eigen::VectorXd& mu, std::span<const double> recent_s) const {
  return {&params_.controller, &view.model_road, &mu, view.main_keys, &cooperative_, recent_s,
          view.main_plans};
}

}  // namespace mergemu::runtime
