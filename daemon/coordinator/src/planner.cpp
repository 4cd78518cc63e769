#include "mergemu/coordinator/planner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <utility>

namespace mergemu::coordinator {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using Interval = std::pair<double, double>;  // Closed [first, second].
using Intervals = std::vector<Interval>;

// Messages are assembled on a stream: numbers at 10 digits, and no chains of std::string
// operator+ (which trip GCC 12's -Wrestrict false positive under -O2).
template <typename... Parts>
std::string Cat(const Parts&... parts) {
  std::ostringstream out;
  out.precision(10);
  (out << ... << parts);
  return out.str();
}

// The minimum of c0 + c1 t + c2 t^2 + c3 t^3 on [lo, hi]: the ends and the interior roots of
// the derivative, with the cancellation-free form of the quadratic formula.
double CubicMinimum(double c0, double c1, double c2, double c3, double lo, double hi) {
  auto f = [&](double t) { return ((c3 * t + c2) * t + c1) * t + c0; };
  double m = std::min(f(lo), f(hi));
  const double a = 3.0 * c3, b = 2.0 * c2, c = c1;
  auto consider = [&](double r) {
    if (r > lo && r < hi) m = std::min(m, f(r));
  };
  if (a == 0.0) {
    if (b != 0.0) consider(-c / b);
    return m;
  }
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return m;
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  consider(q / a);
  if (q != 0.0) consider(c / q);
  return m;
}

// The speed range of a cubic over [t0, tf]: the ends (v0 and v_f exactly, as prescribed) and the
// extremum of the quadratic v when it lies inside.
std::pair<double, double> SpeedRange(const CubicTrajectory& c, double vf_mps) {
  const double v0 = c.start_speed_mps();
  double lo = std::min(v0, vf_mps), hi = std::max(v0, vf_mps);
  const double alpha = c.jerk_mps3(), beta = c.start_accel_mps2();
  if (alpha != 0.0) {
    const double tau = -beta / alpha;
    if (tau > 0.0 && tau < c.end_time_s() - c.start_time_s()) {
      const double v = v0 - 0.5 * beta * beta / alpha;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  return {lo, hi};
}

// min over [t0, tf] of x_k - x - s_bar - rho v for the preceding plan k, extended past its t_f at
// its terminal speed. Both pieces are cubics in tau = t - t0.
double RearEndMargin(const PlannerParams& p, const CubicTrajectory& own, const CubicTrajectory& k) {
  const double t0 = own.start_time_s();
  const double T = own.end_time_s() - t0;
  const double alpha = own.jerk_mps3(), beta = own.start_accel_mps2();
  const double x0 = own.start_position_m(), v0 = own.start_speed_mps();
  const double rho = p.time_headway_s;
  const double tau_k = k.end_time_s() - t0;
  double margin = kInf;
  if (tau_k > 0.0) {
    const double c0 = k.Position(t0) - x0 - p.standstill_gap_m - rho * v0;
    const double c1 = k.Speed(t0) - v0 - rho * beta;
    const double c2 = 0.5 * (k.Accel(t0) - beta - rho * alpha);
    const double c3 = (k.jerk_mps3() - alpha) / 6.0;
    margin = std::min(margin, CubicMinimum(c0, c1, c2, c3, 0.0, std::min(T, tau_k)));
  }
  if (T > tau_k) {
    const double xk = k.Position(k.end_time_s()), vk = k.Speed(k.end_time_s());
    const double c0 = xk - vk * tau_k - x0 - p.standstill_gap_m - rho * v0;
    const double c1 = vk - v0 - rho * beta;
    const double c2 = -0.5 * (beta + rho * alpha);
    const double c3 = -alpha / 6.0;
    margin = std::min(margin, CubicMinimum(c0, c1, c2, c3, std::max(0.0, tau_k), T));
  }
  return margin;
}

// The kinematic figures of the plan of duration T, without the schedule.
struct Kinematics {
  double min_speed_mps;
  double max_speed_mps;
  double start_accel_mps2;
  double end_accel_mps2;
};

Kinematics KinematicsFor(const MergeRequest& r, double duration_s) {
  const CubicTrajectory c = CubicTrajectory::Through(0.0, r.position_m, r.speed_mps, duration_s,
                                                     0.0, r.terminal_speed_mps);
  const auto [lo, hi] = SpeedRange(c, r.terminal_speed_mps);
  return {lo, hi, c.start_accel_mps2(), c.jerk_mps3() * duration_s + c.start_accel_mps2()};
}

bool MaxSpeedOk(const PlannerParams& p, const MergeRequest& r, double duration_s) {
  return KinematicsFor(r, duration_s).max_speed_mps <= p.max_speed_mps + kRoundOff;
}

bool MinSpeedOk(const PlannerParams& p, const MergeRequest& r, double duration_s) {
  return KinematicsFor(r, duration_s).min_speed_mps > p.min_speed_mps - kRoundOff;
}

// Removes the open interval (a, b) from every closed interval of `set`.
Intervals Subtract(const Intervals& set, double a, double b) {
  Intervals out;
  for (const auto& [lo, hi] : set) {
    if (b <= lo || a >= hi) {
      out.emplace_back(lo, hi);
      continue;
    }
    if (a >= lo) out.emplace_back(lo, a);
    if (b <= hi) out.emplace_back(b, hi);
  }
  return out;
}

Intervals ClipBelow(const Intervals& set, double lower) {
  Intervals out;
  for (const auto& [lo, hi] : set) {
    if (hi >= lower) out.emplace_back(std::max(lo, lower), hi);
  }
  return out;
}

std::string Describe(const Intervals& set) {
  if (set.empty()) return "(none)";
  std::ostringstream out;
  out.precision(10);
  for (std::size_t i = 0; i < set.size(); ++i) {
    out << (i > 0 ? " u [" : "[") << set[i].first << ", " << set[i].second << "]";
  }
  return out.str();
}

// The durations T the speed and acceleration bounds allow, as sorted closed intervals. With
// D = -x0, B = v_f + 2 v0, C = 2 v_f + v0 and s = 1/T the end accelerations are
// u(t0) = 6 D s^2 - 2 B s and u(t_f) = 2 C s - 6 D s^2 (quadratics in s); the speed extremes are
// monotone in T (each v(t0 + sigma T) grows with the mean speed D / T), so the speed bounds give
// one interval [T_lo, T_hi] around T_mid = 2 D / (v0 + v_f), where the profile is linear.
Intervals KinematicDurations(const PlannerParams& p, const MergeRequest& r, std::string* why) {
  const double D = -r.position_m;
  const double v0 = r.speed_mps, vf = r.terminal_speed_mps;
  const double t_mid = 2.0 * D / (v0 + vf);
  const double tol = 0.25 * p.tolerance_s;
  if (!MaxSpeedOk(p, r, t_mid) || !MinSpeedOk(p, r, t_mid)) {
    *why = "the linear speed profile violates the speed bounds";
    return {};
  }
  // v_max: the maximum speed is at least the mean speed D / T, which is 2 v_max at the bracket's
  // lower end, so that end is infeasible and t_mid is feasible.
  double lo = D / (2.0 * p.max_speed_mps), hi = t_mid;
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    (MaxSpeedOk(p, r, mid) ? hi : lo) = mid;
  }
  const double t_lo = hi;
  // v_min: the speed dips below zero for long enough T; double until it fails.
  lo = t_mid;
  hi = 2.0 * t_mid;
  for (int i = 0; i < 200 && MinSpeedOk(p, r, hi); ++i) {
    lo = hi;
    hi *= 2.0;
  }
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    (MinSpeedOk(p, r, mid) ? lo : hi) = mid;
  }
  const double t_hi = lo;

  const double B = vf + 2.0 * v0, C = 2.0 * vf + v0;
  const double a_min = p.min_accel_mps2, a_max = p.max_accel_mps2;
  // u(t0) <= a_max and u(t_f) >= a_min: T at least the inverse of the positive root.
  const double t_a1 = 6.0 * D / (B + std::sqrt(B * B + 6.0 * D * a_max));
  const double t_a4 = 6.0 * D / (C + std::sqrt(C * C - 6.0 * D * a_min));
  Intervals set;
  const double start = std::max({t_lo, t_a1, t_a4});
  if (start <= t_hi) set.emplace_back(start, t_hi);
  // u(t0) >= a_min fails between the two positive roots (when real), and so does u(t_f) <= a_max.
  if (const double disc = B * B + 6.0 * D * a_min; disc > 0.0) {
    const double sq = std::sqrt(disc);
    set = Subtract(set, 6.0 * D / (B + sq), (B + sq) / -a_min);
  }
  if (const double disc = C * C - 6.0 * D * a_max; disc > 0.0) {
    const double sq = std::sqrt(disc);
    set = Subtract(set, 6.0 * D / (C + sq), (C + sq) / a_max);
  }
  if (set.empty()) {
    *why =
        Cat("the speed bounds allow t_f - t0 in [", t_lo, ", ", t_hi,
            "] s, and the acceleration bounds [", a_min, ", ", a_max, "] m/s^2 exclude all of it");
  }
  return set;
}

MergePlan Fail(PlanStatus status, Infeasibility reason, std::string message) {
  MergePlan plan;
  plan.status = status;
  plan.reason = reason;
  plan.message = std::move(message);
  return plan;
}

}  // namespace

const char* ToString(Constraint c) {
  switch (c) {
    case Constraint::kNone:
      return "none";
    case Constraint::kMinSpeed:
      return "min_speed";
    case Constraint::kMaxSpeed:
      return "max_speed";
    case Constraint::kMinAccel:
      return "min_accel";
    case Constraint::kMaxAccel:
      return "max_accel";
    case Constraint::kRearEnd:
      return "rear_end";
    case Constraint::kLateralGap:
      return "lateral_gap";
    case Constraint::kOrder:
      return "order";
  }
  return "unknown";
}

const char* ToString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kPlanned:
      return "planned";
    case PlanStatus::kInfeasible:
      return "infeasible";
    case PlanStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

const char* ToString(Infeasibility r) {
  switch (r) {
    case Infeasibility::kNone:
      return "none";
    case Infeasibility::kOutsideZone:
      return "outside_zone";
    case Infeasibility::kInitialSpeed:
      return "initial_speed";
    case Infeasibility::kTerminalSpeed:
      return "terminal_speed";
    case Infeasibility::kInitialGap:
      return "initial_gap";
    case Infeasibility::kBounds:
      return "bounds";
    case Infeasibility::kOrder:
      return "order";
    case Infeasibility::kLateralGap:
      return "lateral_gap";
    case Infeasibility::kRearEnd:
      return "rear_end";
  }
  return "unknown";
}

int PrecedingPlan(const MergeRequest& request) {
  int best = -1;
  for (std::size_t i = 0; i < request.ramp_plans.size(); ++i) {
    if (best < 0 || request.ramp_plans[i].end_time_s() >
                        request.ramp_plans[static_cast<std::size_t>(best)].end_time_s()) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

MergeTimeCheck CheckMergeTime(const PlannerParams& p, const MergeRequest& r, double tf_s) {
  MergeTimeCheck check;
  check.min_gap_margin_m = kInf;
  check.min_time_gap_s = kInf;
  double latest_ramp = -kInf;
  for (const CubicTrajectory& k : r.ramp_plans) {
    latest_ramp = std::max(latest_ramp, k.end_time_s());
    check.min_time_gap_s = std::min(check.min_time_gap_s, std::abs(tf_s - k.end_time_s()));
  }
  for (double t : r.main_arrival_times_s) {
    check.min_time_gap_s = std::min(check.min_time_gap_s, std::abs(tf_s - t));
  }
  if (!(tf_s > r.time_s) || !(tf_s > latest_ramp)) {
    check.failed = Constraint::kOrder;
    return check;
  }
  const CubicTrajectory c = CubicTrajectory::Through(r.time_s, r.position_m, r.speed_mps, tf_s, 0.0,
                                                     r.terminal_speed_mps);
  const auto [v_lo, v_hi] = SpeedRange(c, r.terminal_speed_mps);
  check.min_speed_mps = v_lo;
  check.max_speed_mps = v_hi;
  check.start_accel_mps2 = c.start_accel_mps2();
  check.end_accel_mps2 = c.Accel(tf_s);
  if (const int k = PrecedingPlan(r); k >= 0) {
    check.min_gap_margin_m = RearEndMargin(p, c, r.ramp_plans[static_cast<std::size_t>(k)]);
  }
  const double u_lo = std::min(check.start_accel_mps2, check.end_accel_mps2);
  const double u_hi = std::max(check.start_accel_mps2, check.end_accel_mps2);
  if (!(v_lo > p.min_speed_mps - kRoundOff)) {
    check.failed = Constraint::kMinSpeed;
  } else if (!(v_hi <= p.max_speed_mps + kRoundOff)) {
    check.failed = Constraint::kMaxSpeed;
  } else if (!(u_lo >= p.min_accel_mps2 - kRoundOff)) {
    check.failed = Constraint::kMinAccel;
  } else if (!(u_hi <= p.max_accel_mps2 + kRoundOff)) {
    check.failed = Constraint::kMaxAccel;
  } else if (!(check.min_gap_margin_m >= -kRoundOff)) {
    check.failed = Constraint::kRearEnd;
  } else if (!(check.min_time_gap_s >= p.min_time_gap_s - kRoundOff)) {
    check.failed = Constraint::kLateralGap;
  }
  return check;
}

namespace {

// A request the planner refuses before searching: invalid input, outside the zone, a speed out
// of range, or already too close to the preceding ramp vehicle.
std::optional<MergePlan> RefuseRequest(const PlannerParams& p, const MergeRequest& r) {
  if (const auto error = p.Validate()) {
    return Fail(PlanStatus::kInvalidInput, Infeasibility::kNone, error->Message());
  }
  for (const auto& [name, value] : {std::pair{"time", r.time_s},
                                    {"position", r.position_m},
                                    {"speed", r.speed_mps},
                                    {"terminal_speed", r.terminal_speed_mps}}) {
    if (!std::isfinite(value)) {
      return Fail(PlanStatus::kInvalidInput, Infeasibility::kNone,
                  Cat(name, " = ", value, ": expected a finite number"));
    }
  }
  for (double t : r.main_arrival_times_s) {
    if (!std::isfinite(t)) {
      return Fail(PlanStatus::kInvalidInput, Infeasibility::kNone,
                  "main_arrivals: expected finite times");
    }
  }
  for (const CubicTrajectory& k : r.ramp_plans) {
    if (!std::isfinite(k.end_time_s()) || !k.SeedCoefficients().allFinite()) {
      return Fail(PlanStatus::kInvalidInput, Infeasibility::kNone,
                  "ramp_plans: expected finite times and coefficients");
    }
  }

  if (!(r.position_m < 0.0 && r.position_m >= -p.ramp_zone_length_m)) {
    return Fail(PlanStatus::kInfeasible, Infeasibility::kOutsideZone,
                Cat("position = ", r.position_m, " m is outside the ramp control zone [",
                    -p.ramp_zone_length_m, ", 0) m"));
  }
  // Formatted only for a failure: PlanMerge runs for every waiting ramp vehicle it replans.
  const auto speed_range = [&] {
    return Cat("(", p.min_speed_mps, ", ", p.max_speed_mps, "] m/s");
  };
  if (!(r.speed_mps > p.min_speed_mps && r.speed_mps <= p.max_speed_mps)) {
    return Fail(PlanStatus::kInfeasible, Infeasibility::kInitialSpeed,
                Cat("speed = ", r.speed_mps, " m/s is outside ", speed_range()));
  }
  if (!(r.terminal_speed_mps > p.min_speed_mps && r.terminal_speed_mps <= p.max_speed_mps)) {
    return Fail(PlanStatus::kInfeasible, Infeasibility::kTerminalSpeed,
                Cat("terminal_speed = ", r.terminal_speed_mps, " m/s is outside ", speed_range()));
  }
  const int k = PrecedingPlan(r);
  if (k >= 0) {
    const CubicTrajectory& lead = r.ramp_plans[static_cast<std::size_t>(k)];
    const double ahead = lead.end_time_s() > r.time_s
                             ? lead.Position(r.time_s)
                             : lead.Position(lead.end_time_s()) +
                                   lead.Speed(lead.end_time_s()) * (r.time_s - lead.end_time_s());
    const double needed = p.standstill_gap_m + p.time_headway_s * r.speed_mps;
    if (ahead - r.position_m < needed - kRoundOff) {
      return Fail(PlanStatus::kInfeasible, Infeasibility::kInitialGap,
                  Cat("the gap to the preceding ramp vehicle is ", ahead - r.position_m,
                      " m, less than s_bar + rho v0 = ", needed, " m already"));
    }
  }

  return std::nullopt;
}

// The merge times the speed and acceleration bounds, the first-in-first-out order and the
// lateral gap t_min to every scheduled crossing allow, as intervals of absolute time; a failed
// plan saying which rule left none.
std::optional<MergePlan> MergeWindows(const PlannerParams& p, const MergeRequest& r,
                                      Intervals* out) {
  std::string why;
  Intervals windows = KinematicDurations(p, r, &why);
  if (windows.empty()) {
    return Fail(PlanStatus::kInfeasible, Infeasibility::kBounds,
                Cat("no merge time meets the bounds: ", why));
  }
  for (auto& [lo, hi] : windows) {
    lo += r.time_s;
    hi += r.time_s;
  }
  const double latest_bound = windows.back().second;
  double earliest_order = r.time_s;
  for (const CubicTrajectory& plan : r.ramp_plans) {
    earliest_order = std::max(earliest_order, plan.end_time_s());
  }
  windows = ClipBelow(windows, earliest_order);
  if (windows.empty()) {
    return Fail(PlanStatus::kInfeasible, Infeasibility::kOrder,
                Cat("first-in-first-out needs t_f > ", earliest_order,
                    " s, but the speed and acceleration bounds end at t_f = ", latest_bound,
                    " s: the vehicle cannot wait that long"));
  }
  const std::string allowed = Describe(windows);
  std::vector<double> crossings = r.main_arrival_times_s;
  for (const CubicTrajectory& plan : r.ramp_plans) crossings.push_back(plan.end_time_s());
  for (double t : crossings) {
    windows = Subtract(windows, t - p.min_time_gap_s, t + p.min_time_gap_s);
  }
  if (windows.empty()) {
    return Fail(PlanStatus::kInfeasible, Infeasibility::kLateralGap,
                Cat("every t_f the bounds and the order allow, ", allowed,
                    " s, lies within t_min = ", p.min_time_gap_s, " s of one of ", crossings.size(),
                    " scheduled crossings"));
  }

  *out = std::move(windows);
  return std::nullopt;
}

// The earliest feasible t_f of the windows: each window's start, else a scan in steps of
// scan_step_s and a bisection to tolerance_s at the first feasible step.
MergePlan SearchWindows(const PlannerParams& p, const MergeRequest& r, const Intervals& windows) {
  MergePlan plan;
  auto feasible = [&](double tf) {
    ++plan.evaluations;
    return CheckMergeTime(p, r, tf).Feasible();
  };
  Constraint last_failure = Constraint::kNone;
  for (const auto& [w_lo, w_hi] : windows) {
    double found = kInf;
    if (feasible(w_lo)) {
      found = w_lo;
    } else {
      double previous = w_lo;
      while (previous < w_hi) {
        const double next = std::min(w_hi, previous + p.scan_step_s);
        if (feasible(next)) {
          double lo = previous, hi = next;
          while (hi - lo > 0.5 * p.tolerance_s) {
            const double mid = 0.5 * (lo + hi);
            (feasible(mid) ? hi : lo) = mid;
          }
          found = hi;
          break;
        }
        previous = next;
      }
      if (!std::isfinite(found)) last_failure = CheckMergeTime(p, r, w_hi).failed;
    }
    if (std::isfinite(found)) {
      plan.status = PlanStatus::kPlanned;
      plan.trajectory = CubicTrajectory::Through(r.time_s, r.position_m, r.speed_mps, found, 0.0,
                                                 r.terminal_speed_mps);
      plan.check = CheckMergeTime(p, r, found);
      return plan;
    }
  }
  const bool rear_end = last_failure == Constraint::kRearEnd;
  MergePlan failed =
      Fail(PlanStatus::kInfeasible, rear_end ? Infeasibility::kRearEnd : Infeasibility::kBounds,
           rear_end ? Cat("no t_f in ", Describe(windows),
                          " s keeps the rear-end gap x_k - x >= s_bar + rho v to the preceding "
                          "ramp vehicle")
                    : Cat("no t_f in ", Describe(windows), " s meets the ", ToString(last_failure),
                          " constraint"));
  failed.evaluations = plan.evaluations;
  return failed;
}

}  // namespace

MergePlan PlanMerge(const PlannerParams& p, const MergeRequest& r) {
  if (std::optional<MergePlan> refused = RefuseRequest(p, r)) return std::move(*refused);
  Intervals windows;
  if (std::optional<MergePlan> none = MergeWindows(p, r, &windows)) return std::move(*none);
  return SearchWindows(p, r, windows);
}

}  // namespace mergemu::coordinator
