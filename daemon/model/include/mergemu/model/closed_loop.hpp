// The closed loop of seed eq. (1) with the controller of seed eq. (2), integrated over
// [0, T] by fixed-step RK4 (docs/model.md, reading of the seed, item 6: dt = 0.01 s; J by RK4 quadrature by default,
// or by the trapezoid rule over the RK4 grid, see CostRule). The continuous solution stays in the
// state space Omega of seed eq. (7) (all s_i > L, 0 <= v_i <= v_max); a step whose RK4 result would
// leave it is split in halves (up to HorizonOptions::max_step_halvings deep), so a completed run
// stays in Omega too.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mergemu/model/params.hpp"

namespace mergemu::model {

// Positions (m, any common reference point, strictly decreasing: leader first) and speeds (m/s).
struct PlatoonState {
  Eigen::VectorXd position_m;
  Eigen::VectorXd speed_mps;
};

// What is wrong with an initial state: the offending field and element, its value, and what
// was expected. Empty field means no problem.
struct StateProblem {
  std::string field;
  int index{-1};
  double value{0.0};
  std::string expected;
  [[nodiscard]] bool Ok() const { return field.empty(); }
};

// Checks that the state lies in Omega: n >= 1, equal lengths, finite values, every spacing > L
// and every speed in [0, v_max].
[[nodiscard]] StateProblem CheckState(const ControllerParams& p, const PlatoonState& state);

enum class RunStatus {
  kCompleted,       // [0, T] integrated, every sample in Omega.
  kLeftStateSpace,  // A step could not be kept in Omega even after max_step_halvings splits.
  kInvalidInput,    // The initial state or the gains were unusable; see the message.
};

// One vehicle held to tighter bounds than the others (AccelBounds::comfort_vehicle): a run's
// extremes of F then count its F_c moved by up_mps2 = max_mps2 - MaxFor(c) >= 0 on the upper
// side and by down_mps2 = min_mps2 - MinFor(c) <= 0 on the lower, so that comparing them with
// the common bounds says whether every vehicle met its own (optimizer.hpp, CostEvaluation).
struct CarriedVehicle {
  int index{-1};  // -1: none; the extremes are F's own.
  double up_mps2{0.0};
  double down_mps2{0.0};
};
[[nodiscard]] CarriedVehicle CarriedOf(const AccelBounds& bounds);

// Figures over every accepted (sub)step point of the run, t = 0 included.
struct RunSummary {
  double cost{0.0};  // J = integral of sum_i F_i^2 dt, in (m/s^2)^2 s.
  // F's extremes, with the carried vehicle's F moved as CarriedVehicle says.
  double max_accel_mps2{0.0};
  double min_accel_mps2{0.0};
  double min_spacing_m{0.0};  // +inf for a single vehicle.
  double min_speed_mps{0.0};
  double max_speed_mps{0.0};
  long steps{0};        // Grid steps integrated.
  long extra_steps{0};  // Additional steps created by splitting.
  double reached_time_s{0.0};
};

// Samples on the dt grid, one row per time and one column per vehicle.
struct Trajectory {
  std::vector<double> time_s;
  Eigen::MatrixXd position_m;
  Eigen::MatrixXd speed_mps;
  Eigen::MatrixXd accel_mps2;
};

struct RunResult {
  RunStatus status{RunStatus::kInvalidInput};
  std::string message;
  RunSummary summary;
  Trajectory trajectory;  // Filled only when requested.
  [[nodiscard]] bool Completed() const { return status == RunStatus::kCompleted; }
};

// Integrates the platoon from `initial` with one gain per vehicle (mu.size() == n, all > 0).
// With `command_cut`, the loop as the daemon runs it with cooperation on: every F_i is cut to
// [min_mps2, max_mps2] before it acts (v_i' = clamp(F_i)) and J integrates clamp(F_i)^2, so
// the run's extremes never leave the cut; without it, seed eq. (1)-(2) as printed. `carried`:
// the vehicle whose own bounds the extremes carry (its index below n, or -1).
[[nodiscard]] RunResult SimulateClosedLoop(const ControllerParams& p, const HorizonOptions& horizon,
                                           const PlatoonState& initial, const Eigen::VectorXd& mu,
                                           bool record_trajectory = false,
                                           const std::optional<AccelBounds>& command_cut = {},
                                           const CarriedVehicle& carried = {});

}  // namespace mergemu::model
