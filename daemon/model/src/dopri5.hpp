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

void SimulateDopri5(const ControllerParams& p, const HorizonOptions& horizon,
                    const PlatoonState& initial, const Eigen::VectorXd& mu, bool record_trajectory,
                    RunResult& result);

}  // namespace mergemu::model::detail
