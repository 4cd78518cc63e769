#include "mergemu/coordinator/arrivals.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::coordinator {

const char* ToString(PredictionStatus s) {
  switch (s) {
    case PredictionStatus::kPredicted:
      return "predicted";
    case PredictionStatus::kPartial:
      return "partial";
    case PredictionStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

std::vector<double> ArrivalPrediction::KnownTimes() const {
  std::vector<double> times;
  for (const auto& t : arrival_time_s) {
    if (t) times.push_back(*t);
  }
  return times;
}

ArrivalPrediction PredictArrivalsOverHorizon(const model::ControllerParams& controller,
                                             const model::HorizonOptions& horizon,
                                             const model::PlatoonState& main_road,
                                             const Eigen::VectorXd& mu, double now_s) {
  ArrivalPrediction prediction;
  const model::RunResult run =
      model::SimulateClosedLoop(controller, horizon, main_road, mu, /*record_trajectory=*/true);
  if (run.status == model::RunStatus::kInvalidInput) {
    prediction.message = run.message;
    return prediction;
  }
  prediction.status = run.Completed() ? PredictionStatus::kPredicted : PredictionStatus::kPartial;
  prediction.message = run.message;
  const model::Trajectory& t = run.trajectory;
  const Eigen::Index n = main_road.position_m.size();
  const auto rows = static_cast<Eigen::Index>(t.time_s.size());
  prediction.arrival_time_s.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (main_road.position_m(i) >= 0.0) continue;
    for (Eigen::Index k = 1; k < rows; ++k) {
      const double x1 = t.position_m(k, i);
      if (x1 < 0.0) continue;
      // Speeds stay >= 0 (seed eq. (7)), so positions never decrease and the crossing is unique.
      const double x0 = t.position_m(k - 1, i);
      const double t0 = t.time_s[static_cast<std::size_t>(k - 1)];
      const double t1 = t.time_s[static_cast<std::size_t>(k)];
      prediction.arrival_time_s[static_cast<std::size_t>(i)] =
          now_s + t0 + (t1 - t0) * (-x0) / (x1 - x0);
      break;
    }
  }
  return prediction;
}

double CoveringHorizonS(const model::HorizonOptions& horizon,
                        const model::PlatoonState& main_road) {
  double longest_s = 0.0;
  for (Eigen::Index i = 0; i < main_road.position_m.size(); ++i) {
    const double x = main_road.position_m(i);
    if (x < 0.0) longest_s = std::max(longest_s, -x / std::max(main_road.speed_mps(i), kCoverSpeedMps));
  }
  const double dt = horizon.time_step_s;
  const double steps = std::ceil((kCoverMargin * longest_s + kCoverExtraS) / dt);
  // k dt is the grid time the whole horizon's run uses for step k, so the samples agree.
  const double covering_s = steps * dt;
  return covering_s < horizon.horizon_s ? covering_s : horizon.horizon_s;
}

ArrivalPrediction PredictArrivals(const model::ControllerParams& controller,
                                  const model::HorizonOptions& horizon,
                                  const model::PlatoonState& main_road, const Eigen::VectorXd& mu,
                                  double now_s) {
  model::HorizonOptions covering = horizon;
  covering.horizon_s = CoveringHorizonS(horizon, main_road);
  if (covering.horizon_s < horizon.horizon_s) {
    ArrivalPrediction first =
        PredictArrivalsOverHorizon(controller, covering, main_road, mu, now_s);
    if (first.status != PredictionStatus::kPredicted) return first;  // Invalid, or left early.
    bool all = true;
    for (std::size_t i = 0; i < first.arrival_time_s.size(); ++i) {
      const double x = main_road.position_m(static_cast<Eigen::Index>(i));
      all = all && (x >= 0.0 || first.arrival_time_s[i].has_value());
    }
    if (all) return first;
  }
  return PredictArrivalsOverHorizon(controller, horizon, main_road, mu, now_s);
}

}  // namespace mergemu::coordinator
