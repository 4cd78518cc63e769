// The uniform gains that keep the printed law within the bounds at the zone's start (t = 0).
//
// At t = 0 the forces of seed eq. (2) are affine in a uniform mu (docs/model.md, "The gains
// admitted at the start"):
//
//   F_i(0; mu) = c_i - mu (v_i - v*),   c_i = -g(x_i) (v_i - v*) + x_i,
//
// with x_i = V'(s_i) - V'(s_{i+1}) fixed by the initial spacings. So a_min <= F_i(0; mu) <= a_max
// holds for mu on one interval per vehicle (all of R, or none, when v_i = v*), and the gains
// that meet the bounds at t = 0 form the intersection of those intervals with [mu_min, mu_max].
// A gain outside it breaks the bounds at t = 0, so the closed loop run with it is infeasible
// (model::EvaluateCost counts t = 0); when the intersection is empty, no gain in
// [mu_min, mu_max] meets the bounds, which is a proof, not a search. A comfort vehicle
// (AccelBounds::comfort_vehicle) is held to its own bounds, MinFor / MaxFor, here and in the
// violation below, whose F_i(0) it carries onto the common bounds as the optimiser does
// (optimizer.hpp, CostEvaluation). Units: mu in 1/s.
// Pure: plain structs and Eigen types.
#pragma once

#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::model {

struct GainInterval {
  double lo_mu{0.0};
  double hi_mu{0.0};
  // True when no gain is in it (then lo_mu > hi_mu, or NaN for a state whose forces are not
  // finite).
  [[nodiscard]] bool Empty() const { return !(lo_mu <= hi_mu); }
  // mu moved to the nearest gain of the interval; mu itself when the interval is empty.
  [[nodiscard]] double Project(double mu) const;
};

// The gains of [mu_min, mu_max] that keep every F_i(0) within `bounds`. `state` must lie in
// Omega (CheckState); a spacing at or below L gives an empty interval.
[[nodiscard]] GainInterval StartFeasibleGains(const ControllerParams& p, const AccelBounds& bounds,
                                              double mu_min, double mu_max,
                                              const PlatoonState& state);

// The least violation at t = 0 over [mu_min, mu_max]: v0(mu) = max(0, max_i F_i(0; mu) - a_max)
// + max(0, a_min - min_i F_i(0; mu)) is convex and piecewise linear in mu, so its minimum lies
// at a range end or where some F_i(0) crosses a bound or another F_j(0). Every run's violation
// is at least its v0 (the run's figures include t = 0), so when the run at `mu` breaks the
// bounds by no more than v0(mu), `mu` is the least violation of the whole range.
struct StartViolation {
  double mu{0.0};
  double violation_mps2{0.0};  // v0(mu), 0 when some gain meets the bounds at t = 0.
  // No other gain within kStartViolationUniqueness_mu of mu has the same v0 (a flat minimum
  // would leave the choice among equal violations to J, which the start cannot tell).
  bool unique{false};
};
inline constexpr double kStartViolationUniqueness_mu = 1e-6;

[[nodiscard]] StartViolation LeastStartViolation(const ControllerParams& p,
                                                 const AccelBounds& bounds, double mu_min,
                                                 double mu_max, const PlatoonState& state);

// True when no two neighbours can come within lambda over [0, horizon_s] at any gain >= mu_min,
// so that every vehicle relaxes alone: with x_i = 0 (V'(s) = 0 for s >= lambda),
//
//   v_i(t) - v* = e_i exp(-k t),  k = mu + g(0),  e_i = v_i(0) - v*,
//
// the gap to the leader changes by (e_{i-1} - e_i) (1 - exp(-k t)) / k, whose closing part is
// largest at k = mu_min + g(0) and t = T; the test is s_i(0) - max(0, e_i - e_{i-1})
// (1 - exp(-k_min T)) / k_min > lambda for every pair (a first contact with lambda would
// contradict it). Then J(mu) = sum_i e_i^2 k (1 - exp(-2 k T)) / 2 grows with mu and every
// |F_i(t)| = k |e_i| exp(-k t) is largest at t = 0: mu_min is the optimum of seed eq. (8)
// whenever it meets the bounds, and the least violation otherwise. A single vehicle is always
// decoupled. docs/model.md, "The gains admitted at the start".
[[nodiscard]] bool DecoupledOverHorizon(const ControllerParams& p, double horizon_s,
                                        double mu_min, const PlatoonState& state);

// The smallest gain mu_c of [mu_min, mu_max] at which DecoupledOverHorizon holds, or NaN when
// it fails even at mu_max. The test only gets easier as mu grows ((1 - exp(-k T)) / k falls
// with k), so the gains that decouple the zone form the range [mu_c, mu_max]; mu_c is found by
// bisection to within kDecoupledGainTolerance_mu, on the decoupled side. On that range J(mu)
// grows with mu and a gain meets the bounds exactly when it does so at t = 0 (see above), so
// the best of its gains is max(mu_c, lo) of StartFeasibleGains when that is at most hi: no gain
// above it does better, and the optimum of seed eq. (8) lies in [mu_min, that gain].
[[nodiscard]] double SmallestDecoupledGain(const ControllerParams& p, double horizon_s,
                                           double mu_min, double mu_max,
                                           const PlatoonState& state);
inline constexpr double kDecoupledGainTolerance_mu = 1e-9;

// The gain the closed forms give a proposal `mu` (the certified policy's first move, before
// any closed-loop run; docs/network.md, "The certificate"): a proposal above the best decoupled
// gain (SmallestDecoupledGain) becomes that gain, which costs no more than the proposal and
// meets the bounds wherever the proposal does; the result is then moved into the gains that
// meet the bounds at t = 0 (StartFeasibleGains). `start` is StartFeasibleGains of the zone.
// NaN stays NaN.
[[nodiscard]] double ClosedFormGain(const ControllerParams& p, double horizon_s, double mu_min,
                                    double mu_max, const GainInterval& start,
                                    const PlatoonState& state, double mu);

}  // namespace mergemu::model
