// The error-controlled Dormand-Prince integration of the closed loop (IntegratorKind::kDopri5),
// called by SimulateClosedLoop once the inputs are checked.
#pragma once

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

// `initial` and `mu` already checked (SimulateClosedLoop's checks).
void SimulateDopri5(const ControllerParams& p, const HorizonOptions& horizon,
                    const PlatoonState& initial, const Eigen::VectorXd& mu, bool record_trajectory,
                    RunResult& result, const Dopri5Tolerance& tolerance = {});

}  // namespace mergemu::model::detail
