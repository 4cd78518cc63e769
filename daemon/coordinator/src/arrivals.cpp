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

// The root in [0, 1] of the cubic Hermite interpolant with p(0) = x0 < 0, p(1) = x1 >= 0 and
// end slopes d0, d1 >= 0 (speeds times the interval): Newton from the chord's root, kept inside
// a bracket that each step narrows, so a slope near zero falls back to bisection.
double HermiteCrossing(double x0, double d0, double x1, double d1) {
  const auto p = [&](double s) {
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * x1 +
           (s3 - s2) * d1;
  };
  const auto dp = [&](double s) {
    const double s2 = s * s;
    return (6 * s2 - 6 * s) * x0 + (3 * s2 - 4 * s + 1) * d0 + (-6 * s2 + 6 * s) * x1 +
           (3 * s2 - 2 * s) * d1;
  };
  double lo = 0.0, hi = 1.0;
  double s = x1 > x0 ? -x0 / (x1 - x0) : 0.5;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double value = p(s);
    if (value < 0.0)
      lo = s;
    else
      hi = s;
    if (hi - lo < 1e-12 || value == 0.0) break;
    const double slope = dp(s);
    const double next = slope > 0.0 ? s - value / slope : 0.5 * (lo + hi);
    s = next > lo && next < hi ? next : 0.5 * (lo + hi);
  }
  return std::clamp(s, 0.0, 1.0);
}

ArrivalPrediction PredictArrivalsOverHorizon(const model::ControllerParams& controller,
                                             const model::HorizonOptions& horizon,
                                             const model::PlatoonState& main_road,
                                             const Eigen::VectorXd& mu, double now_s) {
  ArrivalPrediction prediction;
  model::RunResult run =
      model::SimulateClosedLoop(controller, horizon, main_road, mu, /*record_trajectory=*/true);
  if (run.status == model::RunStatus::kInvalidInput) {
    prediction.message = run.message;
    return prediction;
  }
  prediction.status = run.Completed() ? PredictionStatus::kPredicted : PredictionStatus::kPartial;
  prediction.message = run.message;
  const model::Trajectory& t = run.trajectory;  // Moved into the prediction at the end.
  const Eigen::Index n = main_road.position_m.size();
  const auto rows = static_cast<Eigen::Index>(t.time_s.size());
  prediction.arrival_time_s.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (main_road.position_m(i) >= 0.0 || rows < 2) continue;
    // Speeds stay >= 0 (seed eq. (7)), so positions never decrease and the first sample at or
    // past the merge point is found by bisection.
    const double* x = t.position_m.col(i).data();
    const double* hit = std::lower_bound(x + 1, x + rows, 0.0);
    if (hit == x + rows) continue;
    const auto k = static_cast<std::size_t>(hit - x);
    const double* v = t.speed_mps.col(i).data();
    const double t0 = t.time_s[k - 1];
    const double h = t.time_s[k] - t0;
    prediction.arrival_time_s[static_cast<std::size_t>(i)] =
        now_s + t0 + h * HermiteCrossing(x[k - 1], v[k - 1] * h, x[k], v[k] * h);
  }
  prediction.trajectory = std::move(run.trajectory);
  return prediction;
}

double CoveringHorizonS(const model::HorizonOptions& horizon,
                        const model::PlatoonState& main_road) {
  double longest_s = 0.0;
  for (Eigen::Index i = 0; i < main_road.position_m.size(); ++i) {
    const double x = main_road.position_m(i);
    if (x < 0.0)
      longest_s = std::max(longest_s, -x / std::max(main_road.speed_mps(i), kCoverSpeedMps));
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
