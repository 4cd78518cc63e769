// Helpers shared by the coordinator tests: an independent, densely sampled check of every merge
// constraint along a planned trajectory, seeded random scenes, and main roads from lists.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "mergemu/coordinator/planner.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/sampling.hpp"

namespace mergemu::coordinator::testing {

// A main road from its positions (m from the merge point, leader first) and speeds (m/s).
inline model::PlatoonState Road(std::vector<double> x, std::vector<double> v) {
  model::PlatoonState s;
  s.position_m = Eigen::Map<Eigen::VectorXd>(x.data(), static_cast<Eigen::Index>(x.size()));
  s.speed_mps = Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  return s;
}

// The worst value of each constraint over `samples` + 1 evenly spaced times of [t0, t_f], each as
// a margin (>= 0 when met): computed from the evaluators, not from the planner's analysis.
struct SampledMargins {
  double min_speed{std::numeric_limits<double>::infinity()};  // v - v_min.
  double max_speed{std::numeric_limits<double>::infinity()};  // v_max - v.
  double min_accel{std::numeric_limits<double>::infinity()};  // u - u_min.
  double max_accel{std::numeric_limits<double>::infinity()};  // u_max - u.
  double rear_end{std::numeric_limits<double>::infinity()};   // x_k - x - s_bar - rho v.
  double lateral{std::numeric_limits<double>::infinity()};    // |t_f - t_j| - t_min.
  double order{std::numeric_limits<double>::infinity()};      // t_f - max t_k^f.

  // Met up to the planner's round-off allowance.
  [[nodiscard]] bool AllMet(double allowance) const {
    return min_speed > -allowance && max_speed >= -allowance && min_accel >= -allowance &&
           max_accel >= -allowance && rear_end >= -allowance && lateral >= -allowance &&
           order > 0.0;
  }
};

// Position of a scheduled ramp vehicle at t: its cubic up to its t_f, then its terminal speed.
inline double PlannedPosition(const CubicTrajectory& k, double t) {
  if (t <= k.end_time_s()) return k.Position(t);
  return k.Position(k.end_time_s()) + k.Speed(k.end_time_s()) * (t - k.end_time_s());
}

inline SampledMargins SampleConstraints(const PlannerParams& p, const MergeRequest& r,
                                        const CubicTrajectory& c, int samples = 20000) {
  SampledMargins m;
  const CubicTrajectory* lead = nullptr;
  for (const CubicTrajectory& k : r.ramp_plans) {
    if (lead == nullptr || k.end_time_s() > lead->end_time_s()) lead = &k;
  }
  const double t0 = c.start_time_s(), tf = c.end_time_s();
  for (int s = 0; s <= samples; ++s) {
    const double t = t0 + (tf - t0) * s / samples;
    const double v = c.Speed(t), u = c.Accel(t);
    m.min_speed = std::min(m.min_speed, v - p.min_speed_mps);
    m.max_speed = std::min(m.max_speed, p.max_speed_mps - v);
    m.min_accel = std::min(m.min_accel, u - p.min_accel_mps2);
    m.max_accel = std::min(m.max_accel, p.max_accel_mps2 - u);
    if (lead != nullptr) {
      m.rear_end = std::min(m.rear_end, PlannedPosition(*lead, t) - c.Position(t) -
                                            p.standstill_gap_m - p.time_headway_s * v);
    }
  }
  for (double tj : r.main_arrival_times_s) {
    m.lateral = std::min(m.lateral, std::abs(tf - tj) - p.min_time_gap_s);
  }
  for (const CubicTrajectory& k : r.ramp_plans) {
    m.lateral = std::min(m.lateral, std::abs(tf - k.end_time_s()) - p.min_time_gap_s);
    m.order = std::min(m.order, tf - k.end_time_s());
  }
  return m;
}

// The plan a request would get at t_f, built directly from the cubic.
inline CubicTrajectory CubicAt(const MergeRequest& r, double tf) {
  return CubicTrajectory::Through(r.time_s, r.position_m, r.speed_mps, tf, 0.0,
                                  r.terminal_speed_mps);
}

}  // namespace mergemu::coordinator::testing
