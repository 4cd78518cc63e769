// The error-controlled Dormand-Prince integration of the closed loop (IntegratorKind::kDopri5),
// called by SimulateClosedLoop once the inputs are checked.
#pragma once

#include <limits>
#include <optional>

#include <Eigen/Core>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::model::detail {

// Absolute error allowed per step on positions (m) and speeds (m/s); measured against the RK4
// reference in docs/model.md.
inline constexpr double kDopri5PositionTolerance_m = 3e-7;
inline constexpr double kDopri5SpeedTolerance_mps = 3e-7;

struct Dopri5Tolerance {
  double position_m{kDopri5PositionTolerance_m};
  double speed_mps{kDopri5SpeedTolerance_mps};
};

// The optimiser's grid screen (optimizer.cpp), at about a third of the steps; its errors against
// the reference (about 1.6e-3 relative in J, 1.3e-2 m/s^2 in the peaks) are measured in
// docs/model.md.
inline constexpr Dopri5Tolerance kScreenTolerance{1e-4, 1e-4};

// A run of the grid screen may stop early once its violation of the acceleration bounds,
// max(0, max F - max_mps2) + max(0, min_mps2 - min F) over the grid points so far, exceeds
// violation_mps2: the violation only grows, so such a run is known to be worse than that.
// It then reports RunStatus::kCompleted with reached_time_s < T and the figures so far
// (J up to then, the extremes so far). +inf: never stop.
// A run may also stop once its J so far exceeds `cost` ((m/s^2)^2 s): J's integrand is a sum
// of squares, so the run's J is known to be above it (the cut loop's grid, optimizer.cpp).
struct Dopri5Cutoff {
  double max_mps2{0.0};
  double min_mps2{0.0};
  double violation_mps2{std::numeric_limits<double>::infinity()};
  double cost{std::numeric_limits<double>::infinity()};
};

// `initial`, `mu` and `carried` already checked (SimulateClosedLoop's checks); `command_cut` and
// `carried` as there.
void SimulateDopri5(const ControllerParams& p, const HorizonOptions& horizon,
                    const PlatoonState& initial, const Eigen::VectorXd& mu, bool record_trajectory,
                    RunResult& result, const Dopri5Tolerance& tolerance = {},
                    const Dopri5Cutoff& cutoff = {},
                    const std::optional<AccelBounds>& command_cut = {},
                    const CarriedVehicle& carried = {});

}  // namespace mergemu::model::detail
