#include "mergemu/model/optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <boost/math/tools/minima.hpp>

#include "dopri5.hpp"
#include "mergemu/model/start_gains.hpp"

namespace mergemu::model {

namespace {

CostEvaluation FromRun(const RunResult& run, const AccelBounds& bounds, double mu) {
  CostEvaluation e;
  e.mu = mu;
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

// dopri5 at the screen tolerance, stopped once its violation exceeds stop_violation_mps2
// (Dopri5Cutoff); the caller has checked the state.
CostEvaluation ScreenCost(const ControllerParams& p, const HorizonOptions& horizon,
                          const AccelBounds& bounds, const PlatoonState& initial, double mu,
                          double stop_violation_mps2) {
  const Eigen::VectorXd gains = Eigen::VectorXd::Constant(initial.position_m.size(), mu);
  RunResult run;
  detail::SimulateDopri5(p, horizon, initial, gains, false, run, detail::kScreenTolerance,
                         {bounds.max_mps2, bounds.min_mps2, stop_violation_mps2}, {},
                         CarriedOf(bounds));
  return FromRun(run, bounds, mu);
}

}  // namespace

CostEvaluation EvaluateCost(const ControllerParams& p, const HorizonOptions& horizon,
                            const AccelBounds& bounds, const PlatoonState& initial, double mu) {
  const Eigen::VectorXd gains = Eigen::VectorXd::Constant(initial.position_m.size(), mu);
  return FromRun(SimulateClosedLoop(p, horizon, initial, gains, false, {}, CarriedOf(bounds)),
                 bounds, mu);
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

// One search's inputs and its count of closed-loop runs.
struct Search {
  const ControllerParams& p;
  const HorizonOptions& horizon;
  const AccelBounds& bounds;
  const OptimizerOptions& options;
  const PlatoonState& initial;
  MuSearchResult& result;

  CostEvaluation Evaluate(double mu) const {
    ++result.evaluations;
    return EvaluateCost(p, horizon, bounds, initial, mu);
  }
  CostEvaluation Screen(double mu, double stop_violation_mps2) const {
    ++result.evaluations;
    return ScreenCost(p, horizon, bounds, initial, mu, stop_violation_mps2);
  }
  // The loop with its commands cut at the bounds; `screen`: dopri5 at the screen tolerance,
  // stopped once its J exceeds stop_cost (then completed, with J so far).
  CostEvaluation EvaluateCut(double mu, bool screen,
                             double stop_cost = std::numeric_limits<double>::infinity()) const {
    ++result.evaluations;
    const Eigen::VectorXd gains = Eigen::VectorXd::Constant(initial.position_m.size(), mu);
    RunResult run;
    if (screen && horizon.integrator == IntegratorKind::kDopri5) {
      detail::Dopri5Cutoff cutoff;
      cutoff.cost = stop_cost;
      detail::SimulateDopri5(p, horizon, initial, gains, false, run, detail::kScreenTolerance,
                             cutoff, bounds, CarriedOf(bounds));
    } else {
      run = SimulateClosedLoop(p, horizon, initial, gains, false, bounds, CarriedOf(bounds));
    }
    return FromRun(run, bounds, mu);
  }
};

// False (with the message set) when an input is unusable.
bool CheckInputs(const Search& s) {
  for (const auto& error :
       {s.p.Validate(), s.horizon.Validate(), s.bounds.Validate(), s.options.Validate()}) {
    if (error) {
      s.result.message = error->Message();
      return false;
    }
  }
  if (const StateProblem problem = CheckState(s.p, s.initial); !problem.Ok()) {
    s.result.message = problem.field + ": expected " + problem.expected;
    return false;
  }
  if (s.bounds.comfort_vehicle >= s.initial.position_m.size()) {
    s.result.message = common::Invalid("comfort_vehicle", s.bounds.comfort_vehicle,
                                       "an index below the zone's " +
                                           std::to_string(s.initial.position_m.size()) +
                                           " vehicles")
                           .Message();
    return false;
  }
  return true;
}

// Margins of the screen's decisions: more than twice its measured worst errors (dopri5.hpp).
constexpr double kScreenPeakMargin_mps2 = 3e-2;
constexpr double kScreenCostMargin = 4e-3;

// With dopri5 the grid is screened at a coarser tolerance, and every point whose standing could
// depend on the screen's error is evaluated again at the full one: points whose peaks lie within
// kScreenPeakMargin_mps2 of a bound (feasibility), runs that did not complete, and the points
// that compete with the best (J within kScreenCostMargin relative, or violation within the peak
// margin). So the feasibility flags and the bracket are those of full-accuracy runs.
//
// A screen run stops as soon as it is out of the running (its violation only grows): once some
// point is feasible by more than the margin, when its violation exceeds the margin (it is then
// infeasible at the full tolerance too, and infeasible points do not compete); before that, when
// its violation exceeds the least so far by more than the margin (it can neither be the least nor
// come within the margin of it). A stopped run keeps its partial figures, a lower bound of its
// violation, so it is confirmed wherever a finished one would be.
std::vector<CostEvaluation> ScanGrid(const Search& s) {
  const OptimizerOptions& o = s.options;
  const int m = o.grid_points;
  const double step = (o.mu_max - o.mu_min) / (m - 1);
  const bool screen = s.horizon.integrator == IntegratorKind::kDopri5;
  std::vector<CostEvaluation> grid;
  grid.reserve(static_cast<std::size_t>(m));
  double least_violation = std::numeric_limits<double>::infinity();
  bool surely_feasible = false;
  for (int i = 0; i < m; ++i) {
    // The last point is mu_max exactly, not mu_min + (m - 1) * step with rounding.
    const double mu = i + 1 == m ? o.mu_max : o.mu_min + i * step;
    const double stop =
        surely_feasible ? kScreenPeakMargin_mps2 : least_violation + kScreenPeakMargin_mps2;
    const CostEvaluation& e = grid.emplace_back(screen ? s.Screen(mu, stop) : s.Evaluate(mu));
    if (!e.completed) continue;
    least_violation = std::min(least_violation, e.violation_mps2);
    surely_feasible =
        surely_feasible || (e.max_accel_mps2 <= s.bounds.max_mps2 - kScreenPeakMargin_mps2 &&
                            e.min_accel_mps2 >= s.bounds.min_mps2 + kScreenPeakMargin_mps2);
  }
  if (!screen) return grid;
  std::vector<bool> accurate(grid.size(), false);
  auto confirm = [&](std::size_t i) {
    if (!accurate[i]) grid[i] = s.Evaluate(grid[i].mu);
    accurate[i] = true;
  };
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const CostEvaluation& e = grid[i];
    if (!e.completed || std::abs(e.max_accel_mps2 - s.bounds.max_mps2) <= kScreenPeakMargin_mps2 ||
        std::abs(e.min_accel_mps2 - s.bounds.min_mps2) <= kScreenPeakMargin_mps2) {
      confirm(i);
    }
  }
  const CostEvaluation best = *std::min_element(grid.begin(), grid.end(), Better);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const CostEvaluation& e = grid[i];
    const bool competes =
        best.feasible
            ? e.feasible && e.cost <= best.cost * (1.0 + kScreenCostMargin)
            : !e.feasible && e.violation_mps2 <= best.violation_mps2 + kScreenPeakMargin_mps2;
    if (competes) confirm(i);
  }
  return grid;
}

// Brent on [lo, hi] from `start`; returns the best probe (never worse than `start`). Where a
// feasible mu is known, an infeasible probe is pushed above every feasible J (penalty_base), so
// the search stays inside the feasible piece; otherwise the objective is the violation itself.
CostEvaluation RefineWithBrent(const Search& s, double lo, double hi, const CostEvaluation& start,
                               double penalty_base) {
  CostEvaluation refined = start;
  const bool any_feasible = start.feasible;
  auto objective = [&](double mu) {
    const CostEvaluation e = s.Evaluate(mu);
    if (Better(e, refined)) refined = e;
    const double v = std::isfinite(e.violation_mps2) ? e.violation_mps2 : 1e12;
    if (!any_feasible) return v;
    return e.feasible ? e.cost : penalty_base + v;
  };
  std::uintmax_t iterations = static_cast<std::uintmax_t>(s.options.brent_max_iterations);
  const auto found =
      boost::math::tools::brent_find_minima(objective, lo, hi, s.options.brent_bits, iterations);
  (void)found;  // `refined` tracks the best probe, which Brent's answer is one of.
  return refined;
}

// InfeasibleRule::kCutLoop: the grid over the cut loop's J, among the gains whose cut loop stays
// in Omega, then Brent on the best point's neighbours, both at dopri5's screen tolerance (its J
// is within about 2e-3 relative, and J is flat at its minimiser), then the answer at full
// accuracy. The cut loop's extremes lie within the bounds by construction, so every completed
// run counts as feasible there. Empty when every grid point left Omega.
// The cut loop's grid is this many times coarser than grid_points (10 points by default): on
// crowded zones its answer's J came within 1.2e-3 relative of the full grid's best point (15
// zones), for 25 fewer runs; the cut loop's J varies slowly in mu where the cut binds.
constexpr int kCutLoopGridDivisor = 4;

std::optional<CostEvaluation> SearchCutLoop(const Search& s) {
  const OptimizerOptions& o = s.options;
  const int m = std::max(3, o.grid_points / kCutLoopGridDivisor);
  const double step = (o.mu_max - o.mu_min) / (m - 1);
  std::vector<CostEvaluation> grid;
  grid.reserve(static_cast<std::size_t>(m));
  // A screen run stops once its J exceeds the best so far by more than the screen's error: it
  // can then be neither the best nor within the margin of it; its J so far is a lower bound.
  double stop = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    const double mu = i + 1 == m ? o.mu_max : o.mu_min + i * step;
    const CostEvaluation& e = grid.emplace_back(s.EvaluateCut(mu, /*screen=*/true, stop));
    if (e.feasible) stop = std::min(stop, e.cost * (1.0 + kScreenCostMargin));
  }
  const auto best_it = std::min_element(grid.begin(), grid.end(), Better);
  if (!best_it->feasible) return std::nullopt;
  const auto k = static_cast<int>(best_it - grid.begin());
  CostEvaluation best = *best_it;
  // Brent's penalty for a probe that leaves Omega: above every J it can meet in the bracket.
  double worst = 0.0;
  for (const CostEvaluation& e : grid) worst = std::max(worst, e.feasible ? e.cost : 0.0);
  if (o.brent_max_iterations > 0) {
    const double lo = grid[static_cast<std::size_t>(std::max(0, k - 1))].mu;
    const double hi = grid[static_cast<std::size_t>(std::min(m - 1, k + 1))].mu;
    auto objective = [&](double mu) {
      const CostEvaluation e = s.EvaluateCut(mu, /*screen=*/true);
      if (Better(e, best)) best = e;
      return e.feasible ? e.cost : 2.0 * worst + 1.0;
    };
    std::uintmax_t iterations = static_cast<std::uintmax_t>(o.brent_max_iterations);
    (void)boost::math::tools::brent_find_minima(objective, lo, hi, o.brent_bits, iterations);
  }
  // The answer's own figures at full accuracy (the search ran at the screen's).
  const CostEvaluation at_best = s.EvaluateCut(best.mu, /*screen=*/false);
  return at_best.feasible ? std::optional<CostEvaluation>(at_best) : std::nullopt;
}

void Conclude(MuSearchResult& result, const CostEvaluation& best) {
  result.best = best;
  if (best.feasible) {
    result.status = MuStatus::kOptimal;
  } else {
    result.status = MuStatus::kInfeasible;
    result.message =
        result.cut_loop
            ? "no mu in [mu_min, mu_max] keeps every acceleration within the bounds; "
              "mu minimises J of the loop with its commands cut at the bounds"
            : "no mu in [mu_min, mu_max] keeps every acceleration within the bounds; "
              "mu minimises the violation";
  }
}

// Where no gain meets the bounds at t = 0 (StartFeasibleGains is empty) no gain is feasible,
// and the least violation is known without a search when the run at the start bound's
// minimiser breaks the bounds no more than at t = 0 (start_gains.hpp): then no gain does
// better. Empty when that does not hold.
std::optional<CostEvaluation> LeastViolationAtStart(const Search& s) {
  const StartViolation v0 = LeastStartViolation(s.p, s.bounds, s.options.mu_min,
                                                s.options.mu_max, s.initial);
  if (!v0.unique) return std::nullopt;
  const CostEvaluation e = s.Evaluate(v0.mu);
  // The run's t = 0 sample is v0 up to round-off (F_i computed in another order).
  constexpr double kSameViolation_mps2 = 1e-9;
  if (!e.completed || e.violation_mps2 > v0.violation_mps2 + kSameViolation_mps2) {
    return std::nullopt;
  }
  return e;
}

// The grid, then Brent on the bracket of the best grid point's neighbours.
CostEvaluation SearchGridAndBrent(const Search& s) {
  const OptimizerOptions& options = s.options;
  const std::vector<CostEvaluation> grid = ScanGrid(s);
  for (const CostEvaluation& e : grid) s.result.feasible_grid_points += e.feasible ? 1 : 0;
  const auto best_it = std::min_element(grid.begin(), grid.end(), Better);
  const auto k = static_cast<int>(best_it - grid.begin());
  CostEvaluation best = *best_it;
  if (options.brent_max_iterations > 0) {
    const int m = options.grid_points;
    const double lo = grid[static_cast<std::size_t>(std::max(0, k - 1))].mu;
    const double hi = grid[static_cast<std::size_t>(std::min(m - 1, k + 1))].mu;
    double worst_feasible_cost = 0.0;
    for (const CostEvaluation& e : grid) {
      if (e.feasible) worst_feasible_cost = std::max(worst_feasible_cost, e.cost);
    }
    best = RefineWithBrent(s, lo, hi, best, 2.0 * worst_feasible_cost + 1.0);
  }
  return best;
}

}  // namespace

MuSearchResult OptimizeMu(const ControllerParams& p, const HorizonOptions& horizon,
                          const AccelBounds& bounds, const OptimizerOptions& options,
                          const PlatoonState& initial) {
  MuSearchResult result;
  const Search s{p, horizon, bounds, options, initial, result};
  if (!CheckInputs(s)) return result;
  // A zone that stays decoupled over the horizon has its optimum at mu_min (start_gains.hpp).
  if (DecoupledOverHorizon(p, horizon.horizon_s, options.mu_min, initial)) {
    const CostEvaluation at_min = s.Evaluate(options.mu_min);
    if (at_min.feasible) {
      Conclude(result, at_min);
      return result;
    }
  }
  const bool cut_rule = options.infeasible_rule == InfeasibleRule::kCutLoop;
  const bool start_infeasible =
      StartFeasibleGains(p, bounds, options.mu_min, options.mu_max, initial).Empty();
  // No gain is feasible: under the cut-loop rule its search decides first, and the least
  // violation is needed only where the cut loop leaves Omega at every gain.
  if (start_infeasible && cut_rule) {
    result.cut_loop = SearchCutLoop(s);
    if (result.cut_loop) {
      Conclude(result, s.Evaluate(result.cut_loop->mu));
      return result;
    }
  }
  std::optional<CostEvaluation> best;
  if (start_infeasible) best = LeastViolationAtStart(s);
  if (!best) best = SearchGridAndBrent(s);
  if (!best->feasible && cut_rule && !start_infeasible) {
    result.cut_loop = SearchCutLoop(s);
    if (result.cut_loop) best = s.Evaluate(result.cut_loop->mu);
  }
  Conclude(result, *best);
  return result;
}

MuSearchResult OptimizeMuNear(const ControllerParams& p, const HorizonOptions& horizon,
                              const AccelBounds& bounds, const OptimizerOptions& options,
                              const PlatoonState& initial, double mu_guess, double half_width) {
  MuSearchResult result;
  const Search s{p, horizon, bounds, options, initial, result};
  if (!CheckInputs(s)) return result;
  if (!std::isfinite(mu_guess) || !std::isfinite(half_width) || half_width <= 0.0) {
    result.message = "mu_guess and half_width: expected finite values, half_width > 0";
    return result;
  }
  const double guess = std::clamp(mu_guess, options.mu_min, options.mu_max);
  const double lo = std::max(options.mu_min, guess - half_width);
  const double hi = std::min(options.mu_max, guess + half_width);
  const CostEvaluation at_guess = s.Evaluate(guess);
  CostEvaluation start = at_guess;
  // Brent converges to a minimum at a range limit only to within its tolerance (about 6e-5 at
  // 14 bits), never onto it; where the bracket is clipped to a limit, the limit is evaluated.
  for (const double edge : {lo, hi}) {
    if (edge != guess && (edge == options.mu_min || edge == options.mu_max)) {
      const CostEvaluation e = s.Evaluate(edge);
      if (Better(e, start)) start = e;
    }
  }
  result.feasible_grid_points = at_guess.feasible ? 1 : 0;
  CostEvaluation best = start;
  if (options.brent_max_iterations > 0 && hi > lo) {
    // No grid bounds the feasible J here; the guess's own J (doubled) stands in for it, and an
    // infeasible probe still ranks below every feasible one in `Better`.
    best = RefineWithBrent(s, lo, hi, start, 2.0 * std::max(at_guess.cost, start.cost) + 1.0);
  }
  Conclude(result, best);
  return result;
}

}  // namespace mergemu::model
