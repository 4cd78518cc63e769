// The controller's force terms (controller.hpp) with their constants folded once per parameter
// set, for the integrators' inner loop. The values are those of PotentialSlope, GainShape and
// PlatoonAccelerations up to rounding (tested to 1e-12 relative):
//
//   V'(s) = -(lambda - s)^2 (2 s + lambda - 3 L) / (s - L)^2   on (L, lambda), 0 beyond,
//   g(x)  = c_f f(x) - x / v*,  c_f = v_max / (v* (v_max - v*)),
//   F_i   = -(mu_i + g(x_i)) (v_i - v*) + x_i,  x_i = V'(s_i) - V'(s_{i+1}).
//
// With a command cut (SetCut) every finite F_i is replaced by clamp(F_i, min, max), the loop's
// cut of its commands (docs/model.md, "The loop's cuts"); a non-finite F_i (a gap at or below L)
// stays non-finite, so a crossing still shows.
#pragma once

#include <algorithm>
#include <limits>

#include "mergemu/model/params.hpp"

namespace mergemu::model {

class ForceTerms {
 public:
  explicit ForceTerms(const ControllerParams& p)
      : lambda_(p.interaction_range_m),
        l_(p.min_spacing_m),
        lambda_minus_3l_(p.interaction_range_m - 3.0 * p.min_spacing_m),
        v_star_(p.desired_speed_mps),
        eps_(p.smoothing_mps2),
        inv_2eps_(1.0 / (2.0 * p.smoothing_mps2)),
        gain_f_(p.max_speed_mps / (p.desired_speed_mps * (p.max_speed_mps - p.desired_speed_mps))),
        inv_v_star_(1.0 / p.desired_speed_mps) {}

  void SetCut(double min_mps2, double max_mps2) {
    cut_min_ = min_mps2;
    cut_max_ = max_mps2;
  }

  // V'(s); -inf at or below L (and for NaN), so a crossing shows as a non-finite force.
  [[nodiscard]] double Slope(double s) const {
    if (s >= lambda_) return 0.0;
    const double e = s - l_;
    if (!(e > 0.0)) return -std::numeric_limits<double>::infinity();
    const double d = lambda_ - s;
    return -d * d * (2.0 * s + lambda_minus_3l_) / (e * e);
  }

  // g(x) of seed eq. (5).
  [[nodiscard]] double Gain(double x) const {
    double f = 0.0;
    if (x >= 0.0) {
      f = 0.5 * eps_ + x;
    } else if (x > -eps_) {
      f = (x + eps_) * (x + eps_) * inv_2eps_;
    }
    return gain_f_ * f - x * inv_v_star_;
  }

  // a[i] = F_i for n vehicles leader first; returns sum_i F_i^2 (the integrand of J).
  double Accelerations(int n, const double* x, const double* v, const double* mu, double* a) const {
    if (n == 7) return AccelerationsSized<7>(x, v, mu, a);
    double slope_ahead = 0.0;
    double sum_sq = 0.0;
    for (int i = 0; i < n; ++i) {
      const double slope_behind = (i + 1 < n) ? Slope(x[i] - x[i + 1]) : 0.0;
      const double xi = slope_ahead - slope_behind;
      const double f = Cut(-(mu[i] + Gain(xi)) * (v[i] - v_star_) + xi);
      a[i] = f;
      sum_sq += f * f;
      slope_ahead = slope_behind;
    }
    return sum_sq;
  }

  // The same for a size known at compile time, written without branches (selects) so that the
  // compiler vectorises it: the slopes of all gaps first, then the forces.
  template <int N>
  double AccelerationsSized(const double* __restrict x, const double* __restrict v,
                            const double* __restrict mu, double* __restrict a) const {
    // slope[i + 1] = V'(s_{i+1}) for the gap behind vehicle i; slope[0] = slope[N] = 0.
    double slope[N + 1];
    slope[0] = 0.0;
    slope[N] = 0.0;
    for (int i = 0; i + 1 < N; ++i) {
      const double s = x[i] - x[i + 1];
      const double e = s - l_;
      const double d = lambda_ - s;
      const double q = -d * d * (2.0 * s + lambda_minus_3l_) / (e * e);
      const double inside = e > 0.0 ? q : -std::numeric_limits<double>::infinity();
      slope[i + 1] = s >= lambda_ ? 0.0 : inside;
    }
    double sum_sq = 0.0;
    for (int i = 0; i < N; ++i) {
      const double xi = slope[i] - slope[i + 1];
      const double smooth = (xi + eps_) * (xi + eps_) * inv_2eps_;
      const double above = 0.5 * eps_ + xi;
      const double f = xi >= 0.0 ? above : (xi > -eps_ ? smooth : 0.0);
      const double g = gain_f_ * f - xi * inv_v_star_;
      const double force = Cut(-(mu[i] + g) * (v[i] - v_star_) + xi);
      a[i] = force;
      sum_sq += force * force;
    }
    return sum_sq;
  }

  [[nodiscard]] double interaction_range_m() const { return lambda_; }
  [[nodiscard]] double desired_speed_mps() const { return v_star_; }
  // g(0) = c_f eps / 2: the gain's shape where no neighbour is within lambda.
  [[nodiscard]] double GainAtRest() const { return Gain(0.0); }

 private:
  // Without a cut the bounds are infinite and this is the identity; f - f is 0 only for finite f.
  [[nodiscard]] double Cut(double f) const {
    const double c = std::min(std::max(f, cut_min_), cut_max_);
    return f - f == 0.0 ? c : f;
  }

  double lambda_, l_, lambda_minus_3l_, v_star_, eps_, inv_2eps_, gain_f_, inv_v_star_;
  double cut_min_{-std::numeric_limits<double>::infinity()};
  double cut_max_{std::numeric_limits<double>::infinity()};
};

}  // namespace mergemu::model
