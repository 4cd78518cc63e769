#include "mergemu/model/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <boost/math/tools/minima.hpp>

namespace mergemu::model {

CostEvaluation EvaluateCost(const ControllerParams& p, const HorizonOptions& horizon,
                            const AccelBounds& bounds, const PlatoonState& initial, double mu) {
  CostEvaluation e;
  e.mu = mu;
  const Eigen::VectorXd gains = Eigen::VectorXd::Constant(initial.position_m.size(), mu);
  const RunResult run = SimulateClosedLoop(p, horizon, initial, gains);
  e.completed = run.Completed();
  e.cost = run.summary.cost;
  e.max_accel_mps2 = run.summary.max_accel_mps2;
  e.min_accel_mps2 = run.summary.min_accel_mps2;
  if (!e.completed) {
    e.violation_mps2 = std::numeric_limits<double>::infinity();
    e.feasible = false;
    return e;
  }
  e.violation_mps2 = std::max(0.0, e.max_accel_mps2 - bounds.max_mps2) +
                     std::max(0.0, bounds.min_mps2 - e.min_accel_mps2);
  e.feasible = e.violation_mps2 == 0.0;
  return e;
}

const char* ToString(MuStatus status) {
  switch (status) {
    case MuStatus::kOptimal:
      return "optimal";
    case MuStatus::kInfeasible:
      return "infeasible";
    case MuStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

namespace {

// Orders evaluations: any feasible one beats any infeasible one; feasible ones by J,
// infeasible ones by violation (then J, so ties are broken towards gentler runs).
bool Better(const CostEvaluation& a, const CostEvaluation& b) {
  if (a.feasible != b.feasible) return a.feasible;
  if (a.feasible) return a.cost < b.cost;
  if (a.violation_mps2 != b.violation_mps2) return a.violation_mps2 < b.violation_mps2;
  return a.cost < b.cost;
}

}  // namespace

MuSearchResult OptimizeMu(const ControllerParams& p, const HorizonOptions& horizon,
                          const AccelBounds& bounds, const OptimizerOptions& options,
                          const PlatoonState& initial) {
  MuSearchResult result;
  for (const auto& error :
       {p.Validate(), horizon.Validate(), bounds.Validate(), options.Validate()}) {
    if (error) {
      result.message = error->Message();
      return result;
    }
  }
  if (const StateProblem problem = CheckState(p, initial); !problem.Ok()) {
    result.message = problem.field + ": expected " + problem.expected;
    return result;
  }

  auto evaluate = [&](double mu) {
    ++result.evaluations;
    return EvaluateCost(p, horizon, bounds, initial, mu);
  };

  const int m = options.grid_points;
  const double step = (options.mu_max - options.mu_min) / (m - 1);
  std::vector<CostEvaluation> grid;
  grid.reserve(static_cast<std::size_t>(m));
  for (int i = 0; i < m; ++i) {
    // The last point is mu_max exactly, not mu_min + (m - 1) * step with rounding.
    grid.push_back(evaluate(i + 1 == m ? options.mu_max : options.mu_min + i * step));
    if (grid.back().feasible) ++result.feasible_grid_points;
  }
  const auto best_it = std::min_element(grid.begin(), grid.end(), Better);
  const auto k = static_cast<int>(best_it - grid.begin());
  CostEvaluation best = *best_it;
  const bool any_feasible = best.feasible;

  // Brent on the bracket of the best grid point's neighbours. In the feasible case an infeasible
  // probe is pushed above every feasible J, so the search stays inside the feasible piece; in the
  // infeasible case the objective is the violation itself.
  if (options.brent_max_iterations > 0) {
    const double lo = grid[static_cast<std::size_t>(std::max(0, k - 1))].mu;
    const double hi = grid[static_cast<std::size_t>(std::min(m - 1, k + 1))].mu;
    double worst_feasible_cost = 0.0;
    for (const CostEvaluation& e : grid) {
      if (e.feasible) worst_feasible_cost = std::max(worst_feasible_cost, e.cost);
    }
    CostEvaluation refined = best;
    auto objective = [&](double mu) {
      const CostEvaluation e = evaluate(mu);
      if (Better(e, refined)) refined = e;
      if (any_feasible) {
        if (e.feasible) return e.cost;
        const double v = std::isfinite(e.violation_mps2) ? e.violation_mps2 : 1e12;
        return 2.0 * worst_feasible_cost + 1.0 + v;
      }
      return std::isfinite(e.violation_mps2) ? e.violation_mps2 : 1e12;
    };
    std::uintmax_t iterations = static_cast<std::uintmax_t>(options.brent_max_iterations);
    const auto found =
        boost::math::tools::brent_find_minima(objective, lo, hi, options.brent_bits, iterations);
    (void)found;  // `refined` tracks the best probe, which Brent's answer is one of.
    best = refined;
  }

  result.best = best;
  if (best.feasible) {
    result.status = MuStatus::kOptimal;
  } else {
    result.status = MuStatus::kInfeasible;
    result.message =
        "no mu in [mu_min, mu_max] keeps every acceleration within the bounds; "
        "mu minimises the violation";
  }
  return result;
}

}  // namespace mergemu::model
