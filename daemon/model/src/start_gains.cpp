#include "mergemu/model/start_gains.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "mergemu/model/controller.hpp"

namespace mergemu::model {

namespace {

// F_i(0; mu) = c_i - mu d_i for every vehicle: c is the force at mu = 0 (seed eq. (2) through
// PlatoonAccelerations), d_i = v_i - v*. False when a force is not finite.
bool StartForces(const ControllerParams& p, const PlatoonState& state, Eigen::VectorXd& c,
                 Eigen::VectorXd& d) {
  const Eigen::Index n = state.position_m.size();
  c.resize(n);
  PlatoonAccelerations(p, state.position_m, state.speed_mps, Eigen::VectorXd::Zero(n), c);
  d = state.speed_mps.array() - p.desired_speed_mps;
  return c.allFinite();
}

double ViolationAt(const Eigen::VectorXd& c, const Eigen::VectorXd& d, const AccelBounds& b,
                   double mu) {
  // Each vehicle's F_i(0) is moved by its own bounds' distance from the common ones, as the
  // optimiser's evaluations carry a comfort vehicle's F (optimizer.cpp).
  double max_f = -std::numeric_limits<double>::infinity();
  double min_f = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const double f = c(i) - mu * d(i);
    max_f = std::max(max_f, f + b.max_mps2 - b.MaxFor(i));
    min_f = std::min(min_f, f + b.min_mps2 - b.MinFor(i));
  }
  return std::max(0.0, max_f - b.max_mps2) + std::max(0.0, b.min_mps2 - min_f);
}

}  // namespace

double GainInterval::Project(double mu) const {
  return Empty() ? mu : std::clamp(mu, lo_mu, hi_mu);
}

GainInterval StartFeasibleGains(const ControllerParams& p, const AccelBounds& bounds,
                                double mu_min, double mu_max, const PlatoonState& state) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Eigen::VectorXd c;
  Eigen::VectorXd d;
  if (!StartForces(p, state, c, d)) return {kNaN, kNaN};
  GainInterval out{mu_min, mu_max};
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    if (d(i) == 0.0) {
      if (c(i) < bounds.MinFor(i) || c(i) > bounds.MaxFor(i)) return {1.0, 0.0};
      continue;
    }
    // a_min <= c - mu d <= a_max (vehicle i's own bounds): for d > 0,
    // (c - a_max) / d <= mu <= (c - a_min) / d; the inequalities turn over for d < 0.
    const double at_max = (c(i) - bounds.MaxFor(i)) / d(i);
    const double at_min = (c(i) - bounds.MinFor(i)) / d(i);
    out.lo_mu = std::max(out.lo_mu, std::min(at_max, at_min));
    out.hi_mu = std::min(out.hi_mu, std::max(at_max, at_min));
  }
  return out;
}

StartViolation LeastStartViolation(const ControllerParams& p, const AccelBounds& bounds,
                                   double mu_min, double mu_max, const PlatoonState& state) {
  StartViolation out;
  Eigen::VectorXd c;
  Eigen::VectorXd d;
  if (!StartForces(p, state, c, d)) {
    out.violation_mps2 = std::numeric_limits<double>::infinity();
    return out;
  }
  // The kinks of v0: the range ends, each F_i(0) at a bound, each pair F_i(0) = F_j(0).
  std::vector<double> kinks{mu_min, mu_max};
  const Eigen::Index n = c.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    if (d(i) == 0.0) continue;
    kinks.push_back((c(i) - bounds.MaxFor(i)) / d(i));
    kinks.push_back((c(i) - bounds.MinFor(i)) / d(i));
    for (Eigen::Index j = i + 1; j < n; ++j) {
      if (d(i) == d(j)) continue;
      kinks.push_back((c(i) - c(j)) / (d(i) - d(j)));
      // Where the carried values of a comfort vehicle and another meet (ViolationAt).
      for (const double shift : {bounds.MaxFor(j) - bounds.MaxFor(i),
                                 bounds.MinFor(j) - bounds.MinFor(i)}) {
        if (shift != 0.0) kinks.push_back((c(i) - c(j) + shift) / (d(i) - d(j)));
      }
    }
  }
  out.mu = mu_min;
  out.violation_mps2 = ViolationAt(c, d, bounds, mu_min);
  for (const double mu : kinks) {
    if (!(mu >= mu_min && mu <= mu_max)) continue;
    const double v = ViolationAt(c, d, bounds, mu);
    if (v < out.violation_mps2) {
      out.mu = mu;
      out.violation_mps2 = v;
    }
  }
  const double h = kStartViolationUniqueness_mu;
  const bool left = out.mu - h < mu_min || ViolationAt(c, d, bounds, out.mu - h) > out.violation_mps2;
  const bool right = out.mu + h > mu_max || ViolationAt(c, d, bounds, out.mu + h) > out.violation_mps2;
  out.unique = out.violation_mps2 > 0.0 && left && right;
  return out;
}

bool DecoupledOverHorizon(const ControllerParams& p, double horizon_s, double mu_min,
                          const PlatoonState& state) {
  const double k = mu_min + GainShape(p, 0.0);
  const double reach_s = -std::expm1(-k * horizon_s) / k;  // (1 - exp(-k T)) / k
  for (Eigen::Index i = 1; i < state.position_m.size(); ++i) {
    const double gap_m = state.position_m(i - 1) - state.position_m(i);
    const double closing_mps = std::max(0.0, state.speed_mps(i) - state.speed_mps(i - 1));
    if (!(gap_m - closing_mps * reach_s > p.interaction_range_m)) return false;
  }
  return true;
}

double SmallestDecoupledGain(const ControllerParams& p, double horizon_s, double mu_min,
                             double mu_max, const PlatoonState& state) {
  if (DecoupledOverHorizon(p, horizon_s, mu_min, state)) return mu_min;
  if (!DecoupledOverHorizon(p, horizon_s, mu_max, state)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // Invariant: coupled at lo, decoupled at hi.
  double lo = mu_min;
  double hi = mu_max;
  while (hi - lo > kDecoupledGainTolerance_mu) {
    const double mid = 0.5 * (lo + hi);
    (DecoupledOverHorizon(p, horizon_s, mid, state) ? hi : lo) = mid;
  }
  return hi;
}

double ClosedFormGain(const ControllerParams& p, double horizon_s, double mu_min, double mu_max,
                      const GainInterval& start, const PlatoonState& state, double mu) {
  if (std::isnan(mu)) return mu;
  const double mu_c = SmallestDecoupledGain(p, horizon_s, mu_min, mu_max, state);
  // Of the decoupled gains only those of the start interval meet the bounds, and J grows with
  // mu there: its lowest one is the best of them.
  if (mu > mu_c && !start.Empty()) {
    const double best = std::max(mu_c, start.lo_mu);
    if (best <= start.hi_mu && best < mu) mu = best;
  }
  return start.Project(mu);
}

}  // namespace mergemu::model
