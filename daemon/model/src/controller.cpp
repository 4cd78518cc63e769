#include "mergemu/model/controller.hpp"

#include <cmath>

#include "mergemu/model/interaction.hpp"

namespace mergemu::model {

double Potential(const ControllerParams& p, double spacing_m) {
  const double lambda = p.interaction_range_m;
  const double l = p.min_spacing_m;
  if (spacing_m >= lambda) return 0.0;
  if (spacing_m <= l) return std::numeric_limits<double>::infinity();
  const double d = lambda - spacing_m;
  return d * d * d / (spacing_m - l);
}

double PotentialSlope(const ControllerParams& p, double spacing_m) {
  const double lambda = p.interaction_range_m;
  const double l = p.min_spacing_m;
  // kNoNeighbour (+inf) lands here too, which is what makes the form uniform.
  if (spacing_m >= lambda) return 0.0;
  if (spacing_m <= l) return -std::numeric_limits<double>::infinity();
  const double d = lambda - spacing_m;
  const double e = spacing_m - l;
  return -d * d * (2.0 * spacing_m + lambda - 3.0 * l) / (e * e);
}

double Smoothing(const ControllerParams& p, double x_mps2) {
  const double eps = p.smoothing_mps2;
  if (x_mps2 <= -eps) return 0.0;
  if (x_mps2 < 0.0) return (x_mps2 + eps) * (x_mps2 + eps) / (2.0 * eps);
  return 0.5 * eps + x_mps2;
}

double GainShape(const ControllerParams& p, double x_mps2) {
  const double v_star = p.desired_speed_mps;
  const double v_max = p.max_speed_mps;
  return v_max * Smoothing(p, x_mps2) / (v_star * (v_max - v_star)) - x_mps2 / v_star;
}

double CruiseAcceleration(const ControllerParams& p, double speed_mps, double mu,
                          double gap_ahead_m, double gap_behind_m) {
  const double x = PotentialSlope(p, gap_ahead_m) - PotentialSlope(p, gap_behind_m);
  return ForceFromInteraction(p, speed_mps, mu, x);
}

void PlatoonAccelerations(const ControllerParams& p,
                          const Eigen::Ref<const Eigen::VectorXd>& position_m,
                          const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                          const Eigen::Ref<const Eigen::VectorXd>& mu,
                          Eigen::Ref<Eigen::VectorXd> accel_mps2) {
  const Eigen::Index n = position_m.size();
  // Each gap's slope is used twice (by the leader and by the follower): compute it once.
  double slope_ahead = 0.0;  // V'(s_1) := 0, nobody ahead of the leader.
  for (Eigen::Index i = 0; i < n; ++i) {
    const double slope_behind =
        (i + 1 < n) ? PotentialSlope(p, position_m(i) - position_m(i + 1)) : 0.0;
    accel_mps2(i) = ForceFromInteraction(p, speed_mps(i), mu(i), slope_ahead - slope_behind);
    slope_ahead = slope_behind;
  }
}

}  // namespace mergemu::model
