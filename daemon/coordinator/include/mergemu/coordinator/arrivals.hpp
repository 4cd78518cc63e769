// Predicted arrivals of main-road vehicles at the merge point: the closed loop of seed eq. (1)
// with the controller of seed eq. (2) (model::SimulateClosedLoop, each vehicle with its current
// mu) integrated forward from the current state, and each vehicle's arrival taken as the first
// crossing of x = 0, found on the cubic Hermite interpolant of position and speed between the
// two grid samples around it (an error of order |u'| dt^3 / v: below 1e-5 s on a 0.1 s grid,
// tested against a 1 ms grid). The prediction assumes the main road runs undisturbed by the ramp
// vehicles still to merge.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

enum class PredictionStatus {
  kPredicted,     // The whole horizon integrated.
  kPartial,       // The run left the state space early; arrivals up to then are kept.
  kInvalidInput,  // The state or the gains were unusable; see the message.
};

[[nodiscard]] const char* ToString(PredictionStatus s);

struct ArrivalPrediction {
  PredictionStatus status{PredictionStatus::kInvalidInput};
  std::string message;
  // One entry per vehicle, in the platoon's order: the absolute arrival time, or empty when the
  // vehicle is already at or past the merge point (x >= 0) or does not reach it in the horizon.
  std::vector<std::optional<double>> arrival_time_s;
  // The predicted road on the prediction's time grid (times from the state's clock reading),
  // up to where the integration stopped.
  model::Trajectory trajectory;

  // The arrivals that exist, in the platoon's order (the planner's main_arrival_times_s).
  [[nodiscard]] std::vector<double> KnownTimes() const;
};

// The root s in [0, 1] of the cubic Hermite interpolant with values x0 < 0 <= x1 and end slopes
// d0, d1 >= 0 (per unit s) on [0, 1].
[[nodiscard]] double HermiteCrossing(double x0, double d0, double x1, double d1);

// `main_road` has positions in m relative to the merge point (leader first, so decreasing) and
// must lie in the state space of seed eq. (7); mu has one gain per vehicle; now_s is the clock
// reading of the state.
//
// The integration stops early once every vehicle before the merge point has crossed it: it
// first runs over CoveringHorizonS (a whole number of grid steps, so every sample is the one the
// full horizon gives) and only when some vehicle has not arrived by then (and the run stayed in
// the state space) over the whole horizon. The arrivals are those of the whole horizon: bit for
// bit, except a crossing inside the shorter run's last step (cut to end at its horizon), which
// agrees to the integrator's accuracy (below 1e-6 s, tested); the status is kPredicted when
// every arrival was found before the run left the state space.
[[nodiscard]] ArrivalPrediction PredictArrivals(const model::ControllerParams& controller,
                                                const model::HorizonOptions& horizon,
                                                const model::PlatoonState& main_road,
                                                const Eigen::VectorXd& mu, double now_s);

// The same over the whole horizon, always (the reference the early stop is tested against).
[[nodiscard]] ArrivalPrediction PredictArrivalsOverHorizon(
    const model::ControllerParams& controller, const model::HorizonOptions& horizon,
    const model::PlatoonState& main_road, const Eigen::VectorXd& mu, double now_s);

// A horizon within which every vehicle before the merge point normally arrives: kCoverMargin
// times the longest time to the merge point at max(v, kCoverSpeedMps), plus kCoverExtraS,
// rounded up to whole grid steps, at most the horizon.
inline constexpr double kCoverSpeedMps = 5.0;
inline constexpr double kCoverMargin = 1.25;
inline constexpr double kCoverExtraS = 2.0;
[[nodiscard]] double CoveringHorizonS(const model::HorizonOptions& horizon,
                                      const model::PlatoonState& main_road);

}  // namespace mergemu::coordinator
