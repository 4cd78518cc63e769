// The main road's predicted crossings of the merge point, for the plan phase of the loop
// (control_loop.hpp, step 4):
//   - without cooperation, the model's closed loop with every vehicle's own gain
//     (coordinator::PredictArrivals); the kept prediction is reused while the road follows it
//     (coordinator/forecast.hpp);
//   - with cooperation, the same with the planned ramp vehicles as virtual vehicles on the main
//     road (coordinator::PredictCooperativeArrivals), kept for the cooperative planner.
#pragma once

#include <span>
#include <vector>

#include <Eigen/Core>

#include "mergemu/coordinator/cooperation.hpp"
#include "mergemu/coordinator/forecast.hpp"
#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/step_view.hpp"

namespace mergemu::runtime {

class MainRoadPredictor {
 public:
  // `params` must outlive the predictor.
  explicit MainRoadPredictor(const RuntimeParams& params) : params_(params) {}

  // Appends the predicted crossings (absolute times, s) to `arrivals` and counts the prediction
  // in `metrics`; false when the model refused the state. `mu` is the main road's gains, leader
  // first.
  [[nodiscard]] bool Predict(const StepView& view, const Eigen::VectorXd& mu, bool cooperating,
                             std::vector<double>& arrivals, RunMetrics& metrics);

  // The main road for the cooperative planner after a cooperative Predict of this step, with
  // the recent crossings (s) it must keep t_min from. Valid while `view`, `mu` and this live.
  [[nodiscard]] coordinator::CooperativeRoad CooperativeRoad(
      const StepView& view, const Eigen::VectorXd& mu, std::span<const double> recent_s) const;

 private:
  [[nodiscard]] bool PredictAlone(const StepView& view, const Eigen::VectorXd& mu,
                                  std::vector<double>& arrivals, RunMetrics& metrics);
  [[nodiscard]] bool PredictWithRamp(const StepView& view, const Eigen::VectorXd& mu,
                                     std::vector<double>& arrivals, RunMetrics& metrics);

  const RuntimeParams& params_;
  coordinator::MainRoadForecast forecast_;          // The last prediction, while the road follows.
  coordinator::CooperativePrediction cooperative_;  // This step's, when cooperating.
};

}  // namespace mergemu::runtime
