// The optimisation of the gain (seed eq. (8); docs/model.md, reading of the seed, item 5):
//
//   min over mu in [mu_min, mu_max] of J(mu) = integral_0^T sum_i F_i(t)^2 dt
//   subject to a_min <= F_i(t) <= a_max for every vehicle i and every t in [0, T],
//
// the closed loop run with the same mu for every vehicle (one of them, with a comfort bound,
// within its tighter one: AccelBounds::comfort_vehicle). J is not convex in general and the
// feasible set may be an interval, several pieces or empty, so the search scans a grid first and
// then refines with Brent's method around the best grid point. When no mu meets the bounds
// (seed Remark 2) the result is marked infeasible and carries the mu that minimises the violation
// max(0, max F - a_max) + max(0, a_min - min F), or with InfeasibleRule::kCutLoop the mu that
// minimises J of the loop with its commands cut at the bounds (the loop the daemon runs with
// cooperation on), found by the same grid (screened) and Brent over that loop.
#pragma once

#include <optional>
#include <string>

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::model {

// J and the constraint figures for one uniform mu.
struct CostEvaluation {
  bool completed{false};  // False when the run left the state space: then infeasible.
  double mu{0.0};
  double cost{0.0};
  // The run's extremes of F. With a comfort vehicle c (AccelBounds::comfort_vehicle) its F_c
  // counts as F_c + max_mps2 - MaxFor(c) here (and F_c + min_mps2 - MinFor(c) below;
  // closed_loop.hpp, CarriedVehicle), so these say against the common bounds whether every
  // vehicle met its own.
  double max_accel_mps2{0.0};
  double min_accel_mps2{0.0};
  double violation_mps2{0.0};  // 0 when feasible; +inf when the run did not complete.
  bool feasible{false};
};

[[nodiscard]] CostEvaluation EvaluateCost(const ControllerParams& p, const HorizonOptions& horizon,
                                          const AccelBounds& bounds, const PlatoonState& initial,
                                          double mu);

enum class MuStatus {
  kOptimal,       // The best feasible mu found; `mu` meets the acceleration bounds.
  kInfeasible,    // No mu met the bounds; `mu` minimises the violation instead, or with
                  // InfeasibleRule::kCutLoop the cut loop's J (then cut_loop is set).
  kInvalidInput,  // The state or the options were unusable; see the message.
};

[[nodiscard]] const char* ToString(MuStatus status);

struct MuSearchResult {
  MuStatus status{MuStatus::kInvalidInput};
  std::string message;
  CostEvaluation best;          // At the returned mu, in the uncut loop of seed eq. (1)-(2).
  // InfeasibleRule::kCutLoop where no mu met the bounds: the cut loop at the returned mu (its J
  // is what was minimised). Empty otherwise, and when the cut loop left the state space at
  // every gain (then `mu` is the least violation's).
  std::optional<CostEvaluation> cut_loop;
  int evaluations{0};           // Closed-loop runs spent (grid plus Brent).
  int feasible_grid_points{0};  // OptimizeMuNear: 1 when mu_guess itself is feasible.
};

// The full search: grid, then Brent. With horizon.integrator = rk4_fixed this is the reference
// search, evaluation for evaluation; with dopri5 the grid is screened at a coarser tolerance and
// every grid point whose standing could depend on it is evaluated again (docs/model.md).
// A zone that stays decoupled over the horizon (DecoupledOverHorizon) has its optimum at mu_min:
// one run there when it meets the bounds. Where no gain meets the bounds at t = 0
// (StartFeasibleGains, start_gains.hpp) no gain is
// feasible: the cut-loop rule's search runs first, and the least violation is the start bound's
// minimiser after one run when that run breaks the bounds no more than at t = 0
// (LeastStartViolation); the grid and Brent otherwise.
[[nodiscard]] MuSearchResult OptimizeMu(const ControllerParams& p, const HorizonOptions& horizon,
                                        const AccelBounds& bounds, const OptimizerOptions& options,
                                        const PlatoonState& initial);

// The warm start: Brent on [mu_guess - half_width, mu_guess + half_width] clipped to
// [mu_min, mu_max], from the evaluation at mu_guess, without the grid. kOptimal when some probe
// is feasible (the best feasible probe), else kInfeasible with the least-violation probe (the
// infeasible rule does not apply here). A local answer: it does not look outside the bracket.
[[nodiscard]] MuSearchResult OptimizeMuNear(const ControllerParams& p,
                                            const HorizonOptions& horizon,
                                            const AccelBounds& bounds,
                                            const OptimizerOptions& options,
                                            const PlatoonState& initial, double mu_guess,
                                            double half_width);

}  // namespace mergemu::model
