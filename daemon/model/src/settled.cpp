#include "mergemu/model/settled.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mergemu/model/force_terms.hpp"

namespace mergemu::model {
namespace {

// (1 - exp(-k t)) / k, accurate for small k t.
double Relaxed(double k, double t) { return -std::expm1(-k * t) / k; }

// Distance vehicle i has fallen behind the v* frame by time t: e_i (1 - exp(-k_i t)) / k_i.
double Drift(double e, double k, double t) { return e * Relaxed(k, t); }

// min over [0, T] of s(t) = s0 + Drift(e_a, k_a, t) - Drift(e_b, k_b, t) (a ahead, b behind).
// s'(t) = e_a exp(-k_a t) - e_b exp(-k_b t) vanishes at most once.
double MinSpacing(double s0, double e_a, double k_a, double e_b, double k_b, double T) {
  auto s = [&](double t) { return s0 + Drift(e_a, k_a, t) - Drift(e_b, k_b, t); };
  double lowest = std::min(s0, s(T));
  if (k_a != k_b && e_a != 0.0 && e_b != 0.0 && (e_a > 0.0) == (e_b > 0.0)) {
    const double t = std::log(e_a / e_b) / (k_a - k_b);
    if (t > 0.0 && t < T) lowest = std::min(lowest, s(t));
  }
  return lowest;
}

}  // namespace

SettledTail SettledTailFrom(const ControllerParams& p,
                            const Eigen::Ref<const Eigen::VectorXd>& position_m,
                            const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                            const Eigen::Ref<const Eigen::VectorXd>& mu, double duration_s) {
  const ForceTerms terms(p);
  const double lambda = p.interaction_range_m;
  const double v_star = p.desired_speed_mps;
  const double g0 = terms.GainAtRest();
  const Eigen::Index n = position_m.size();
  SettledTail tail;
  tail.min_spacing_m = std::numeric_limits<double>::infinity();
  // Cheap test first: a spacing already below lambda settles nothing.
  for (Eigen::Index i = 1; i < n; ++i) {
    if (!(position_m(i - 1) - position_m(i) >= lambda)) return tail;
  }
  for (Eigen::Index i = 1; i < n; ++i) {
    const double s = MinSpacing(position_m(i - 1) - position_m(i), speed_mps(i - 1) - v_star,
                                mu(i - 1) + g0, speed_mps(i) - v_star, mu(i) + g0, duration_s);
    if (!(s >= lambda)) return tail;
    tail.min_spacing_m = std::min(tail.min_spacing_m, s);
  }
  tail.applies = true;
  tail.max_accel_mps2 = -std::numeric_limits<double>::infinity();
  tail.min_accel_mps2 = std::numeric_limits<double>::infinity();
  tail.max_speed_mps = -std::numeric_limits<double>::infinity();
  tail.min_speed_mps = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double e = speed_mps(i) - v_star;
    const double k = mu(i) + g0;
    const double decay = std::exp(-k * duration_s);
    tail.cost += 0.5 * k * e * e * -std::expm1(-2.0 * k * duration_s);
    for (const double a : {-k * e, -k * e * decay}) {
      tail.max_accel_mps2 = std::max(tail.max_accel_mps2, a);
      tail.min_accel_mps2 = std::min(tail.min_accel_mps2, a);
    }
    for (const double v : {speed_mps(i), v_star + e * decay}) {
      tail.max_speed_mps = std::max(tail.max_speed_mps, v);
      tail.min_speed_mps = std::min(tail.min_speed_mps, v);
    }
  }
  return tail;
}

void SettledStateAt(const ControllerParams& p, const Eigen::Ref<const Eigen::VectorXd>& position_m,
                    const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                    const Eigen::Ref<const Eigen::VectorXd>& mu, double t_s,
                    Eigen::Ref<Eigen::VectorXd> position_out, Eigen::Ref<Eigen::VectorXd> speed_out,
                    Eigen::Ref<Eigen::VectorXd> accel_out) {
  const double v_star = p.desired_speed_mps;
  const double g0 = ForceTerms(p).GainAtRest();
  for (Eigen::Index i = 0; i < position_m.size(); ++i) {
    const double e = speed_mps(i) - v_star;
    const double k = mu(i) + g0;
    const double decay = std::exp(-k * t_s);
    position_out(i) = position_m(i) + v_star * t_s + Drift(e, k, t_s);
    speed_out(i) = v_star + e * decay;
    accel_out(i) = -k * e * decay;
  }
}

SettledGrid::SettledGrid(const ControllerParams& p,
                         const Eigen::Ref<const Eigen::VectorXd>& position_m,
                         const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                         const Eigen::Ref<const Eigen::VectorXd>& mu, double first_s,
                         double step_s)
    : v_star_(p.desired_speed_mps), first_s_(first_s), step_s_(step_s), x0_(position_m) {
  const double g0 = ForceTerms(p).GainAtRest();
  e_ = speed_mps.array() - v_star_;
  k_ = mu.array() + g0;
  decay_ = (-k_.array() * first_s).exp();
  factor_ = (-k_.array() * step_s).exp();
}

void SettledGrid::Next(Eigen::Ref<Eigen::VectorXd> position_out,
                       Eigen::Ref<Eigen::VectorXd> speed_out,
                       Eigen::Ref<Eigen::VectorXd> accel_out) {
  const double t = first_s_ + static_cast<double>(next_++) * step_s_;
  for (Eigen::Index i = 0; i < x0_.size(); ++i) {
    const double d = decay_(i);
    // e (1 - exp(-k t)) / k: k = mu + g(0) >= mu_min > 0, and 1 - d loses no more than an ulp
    // of the drift's metres at the grid's first time.
    position_out(i) = x0_(i) + v_star_ * t + e_(i) * (1.0 - d) / k_(i);
    speed_out(i) = v_star_ + e_(i) * d;
    accel_out(i) = -k_(i) * e_(i) * d;
    decay_(i) = d * factor_(i);
  }
}

}  // namespace mergemu::model
