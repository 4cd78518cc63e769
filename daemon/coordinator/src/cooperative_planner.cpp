// PlanCooperativeMerge (cooperation.hpp): candidates, one closed-loop prediction each.
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "mergemu/coordinator/cooperation.hpp"
#include "mergemu/model/controller.hpp"

namespace mergemu::coordinator {

namespace {

// How much an already scheduled plan may miss t_min against a new prediction (s): the same
// vehicles' prediction moves by round-off from one step to the next.
constexpr double kScheduledSlack = 1e-3;
// Where the main road's own prediction already leaves the acceleration bounds (a vehicle
// returning to v* from far below it, two close vehicles under V'), a candidate may go this much
// further (m/s^2): the excess is the seed controller's, not the merge's.
constexpr double kAccelSlackMps2 = 0.5;
// A candidate within this of the last one tried at an earlier step is that one again (s).
constexpr double kResumeSlackS = 1e-6;

// Every real vehicle on its side of the slot, t_min + margin from t_f; accelerations within the
// planner's bounds (or, where the main road's own prediction already leaves them, no further
// out: a close pair of real vehicles is not the merge's doing); every scheduled plan still t_min
// from the real crossings.
bool Accept(const PlannerParams& planner, const CooperationParams& p,
            const model::PlatoonState& road, const CooperativePrediction& base,
            const CooperativePrediction& pred, const std::vector<VirtualVehicle>& vehicles) {
  if (pred.status != PredictionStatus::kPredicted) return false;
  // With the merge's comfort, its bound in place of the planner's (never wider than those).
  const bool comfort = p.merge_comfort_mps2 > 0.0;
  const double floor_mps2 =
      comfort ? std::max(planner.min_accel_mps2, -p.merge_comfort_mps2) : planner.min_accel_mps2;
  const double ceiling_mps2 =
      comfort ? std::min(planner.max_accel_mps2, p.merge_comfort_mps2) : planner.max_accel_mps2;
  const double lowest = std::min(floor_mps2, base.min_accel_mps2 - kAccelSlackMps2);
  const double highest = std::max(ceiling_mps2, base.max_accel_mps2 + kAccelSlackMps2);
  if (pred.min_accel_mps2 < lowest - kRoundOff || pred.max_accel_mps2 > highest + kRoundOff) {
    return false;
  }
  const auto n = static_cast<int>(road.position_m.size());
  for (std::size_t k = 0; k < vehicles.size(); ++k) {
    const VirtualVehicle& v = vehicles[k];
    const double tf = v.plan.end_time_s();
    const bool newest = k + 1 == vehicles.size();
    const double gap = newest ? planner.min_time_gap_s + p.check_margin_s
                              : planner.min_time_gap_s - kScheduledSlack;
    for (int j = 0; j < n; ++j) {
      if (road.position_m(j) >= 0.0) continue;  // Crossed already: in the request's times.
      const auto& a = pred.arrival_time_s[static_cast<std::size_t>(j)];
      if (j < v.slot ? !(a && *a <= tf - gap) : (a && *a < tf + gap)) return false;
    }
  }
  return true;
}

struct Candidate {
  double tf_s;
  double terminal_speed_mps;
  int slot;
};

// The vehicle a merge at c lands behind, at t_f: the slot's real leader as predicted then
// (position, speed, and its braking: not its push, which ends at t_f), or with the merge's
// comfort set the ramp vehicle scheduled to merge into the same slot just before, when it is
// nearer (on its free-road response from its own t_f, StateAt). Empty when there is none.
struct LeaderAtMerge {
  double ahead_m;
  double speed_mps;
  double accel_mps2;
};
std::optional<LeaderAtMerge> LeaderOf(const PlannerParams& planner, const CooperationParams& p,
                                      const CooperativePrediction& pred,
                                      const std::vector<VirtualVehicle>& scheduled,
                                      const Candidate& c) {
  std::optional<LeaderAtMerge> out;
  const Eigen::Index leader = c.slot - 1;
  if (leader >= 0 && leader < pred.probe_position_m.size()) {
    out = LeaderAtMerge{pred.probe_position_m(leader), pred.probe_speed_mps(leader),
                        std::min(pred.probe_accel_mps2(leader), 0.0)};
  }
  if (!(p.merge_comfort_mps2 > 0.0)) return out;
  const VirtualVehicle* before = nullptr;
  for (const VirtualVehicle& v : scheduled) {
    const double tf = v.plan.end_time_s();
    if (v.on_road || v.slot != c.slot || !(tf < c.tf_s)) continue;
    if (before == nullptr || tf > before->plan.end_time_s()) before = &v;
  }
  if (before != nullptr) {
    const VirtualState s = StateAt(p, *before, c.tf_s, MergedAccelerationCut(p, planner));
    if (!out || s.position_m < out->ahead_m) out = LeaderAtMerge{s.position_m, s.speed_mps, 0.0};
  }
  return out;
}

// The merged vehicle at t_f, at v_f on the merge point, behind its leader (LeaderOf): the
// braking guard's cap there is within u_min (a merge at 34 m/s 47 m behind a leader at 25 m/s
// asks -7 m/s^2 of it), or within -merge_comfort_mps2 when that is set (a merge 2 s behind a
// slower ramp vehicle is braked at once). With the braking guard off, nothing to check.
bool CanBrakeBehindItsLeader(const model::ControllerParams& controller, const PlannerParams& planner,
                             const CooperationParams& p, const std::optional<LeaderAtMerge>& l,
                             double terminal_speed_mps) {
  if (!l) return true;
  const double cap = BrakingGuardAcceleration(controller, p, l->ahead_m, terminal_speed_mps,
                                              l->speed_mps, l->accel_mps2);
  const double limit = p.merge_comfort_mps2 > 0.0
                           ? std::max(planner.min_accel_mps2, -p.merge_comfort_mps2)
                           : planner.min_accel_mps2;
  return cap >= limit - kRoundOff;
}

// The request's terminal speed, then the alternatives (the caller's order).
std::vector<double> TerminalSpeeds(const CooperativeRequest& r) {
  std::vector<double> speeds{r.merge.terminal_speed_mps};
  speeds.insert(speeds.end(), r.terminal_speeds_mps.begin(), r.terminal_speeds_mps.end());
  return speeds;
}

// The first terminal speed whose cubic to tf meets the bounds, the order, the rear-end gap and
// the lateral gap to the other ramp plans there.
std::optional<double> SpeedFor(const PlannerParams& planner, const CooperativeRequest& r,
                               double tf_s) {
  MergeRequest request = r.merge;
  const auto feasible = [&](double v_f) {
    request.terminal_speed_mps = v_f;
    return CheckMergeTime(planner, request, tf_s).Feasible();
  };
  // In TerminalSpeeds' order, without building that list for every candidate time.
  if (feasible(r.merge.terminal_speed_mps)) return r.merge.terminal_speed_mps;
  for (double v_f : r.terminal_speeds_mps) {
    if (feasible(v_f)) return v_f;
  }
  return std::nullopt;
}

// The share of a gap's deficit the leader gives, from the speed change the cooperative term can
// cause on each side: the controller settles where -k (v - v*) + x = 0 with k = mu + g(x), so a
// push of a_c moves the leader a_c / (mu + g(a_c)) above v* and holds the follower
// a_c / (mu + g(-a_c)) below it (g raises k for x > 0, which keeps v below v_max).
double LeaderShare(const model::ControllerParams& c, const CooperationParams& p, double mu) {
  if (!(p.max_push_mps2 > 0.0)) return 0.5;
  const double up = p.max_push_mps2 / (mu + model::GainShape(c, p.max_push_mps2));
  const double down = p.max_push_mps2 / (mu + model::GainShape(c, -p.max_push_mps2));
  return up / (up + down);
}

// One merge time per slot whose gap in the base prediction lies (partly) in [t0, t0 + window]:
// in a gap of at least 2 (t_min + margin) the earliest time in it; in a narrower one the time that
// splits the missing room between leader and follower by what each can give (LeaderShare).
// The slot's leader is the last real vehicle predicted to cross before the gap.
std::vector<Candidate> SlotCandidates(const PlannerParams& planner, const CooperationParams& p,
                                      const model::ControllerParams& controller,
                                      const CooperativeRequest& r,
                                      const CooperativePrediction& base, double t0_s) {
  std::vector<Candidate> out;
  const double gap = planner.min_time_gap_s + p.check_margin_s;
  const double latest = t0_s + p.window_s;
  const auto n = static_cast<int>(r.road.position_m.size());
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double ahead_s = -kInf;  // The slot's leader's predicted crossing.
  for (int k = 0; k <= n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (k < n && r.road.position_m(k) >= 0.0) continue;  // Past the merge point: ahead.
    const double behind_s = k < n && base.arrival_time_s[i] ? *base.arrival_time_s[i] : kInf;
    const double lo = ahead_s + gap;   // The earliest t_f the leader allows untouched.
    const double hi = behind_s - gap;  // The latest one the follower allows untouched.
    double tf = lo;
    if (lo > hi) {
      const double mu = k < n ? r.mu(k) : r.mu(std::max(k - 1, 0));
      tf = lo - LeaderShare(controller, p, mu) * (lo - hi);
    }
    tf = std::clamp(tf, t0_s, latest);
    if (tf < behind_s && ahead_s < latest) {
      if (const auto v_f = SpeedFor(planner, r, tf)) out.push_back({tf, *v_f, k});
    }
    if (behind_s == kInf || behind_s > latest + gap) break;
    ahead_s = behind_s;
  }
  return out;
}

// The grid t0 + m step, each with its slot in the base prediction.
std::vector<Candidate> GridCandidates(const PlannerParams& planner, const CooperationParams& p,
                                      const CooperativeRequest& r,
                                      const CooperativePrediction& base, double t0_s) {
  std::vector<Candidate> out;
  for (int m = 0; m < p.max_candidates && m * p.candidate_step_s <= p.window_s; ++m) {
    const double tf = t0_s + m * p.candidate_step_s;
    if (const auto v_f = SpeedFor(planner, r, tf)) {
      out.push_back({tf, *v_f, SlotFor(r.road, base.arrival_time_s, tf)});
    }
  }
  return out;
}

// The natural plan, the slots' times and the grid, earliest first (the natural plan first among
// equal times): a late natural gap is no better than an earlier one the main road opens, which
// the guards make hold.
std::vector<Candidate> Candidates(const PlannerParams& planner, const CooperationParams& p,
                                  const model::ControllerParams& controller,
                                  const CooperativeRequest& r, const CooperativePrediction& base,
                                  double t0_s, const MergePlan& natural, double natural_speed_mps) {
  std::vector<Candidate> out;
  if (natural.Planned()) {
    const double tf = natural.merge_time_s();
    out.push_back({tf, natural_speed_mps, SlotFor(r.road, base.arrival_time_s, tf)});
  }
  const std::vector<Candidate> slots = SlotCandidates(planner, p, controller, r, base, t0_s);
  out.insert(out.end(), slots.begin(), slots.end());
  const std::vector<Candidate> grid = GridCandidates(planner, p, r, base, t0_s);
  out.insert(out.end(), grid.begin(), grid.end());
  std::stable_sort(out.begin(), out.end(),
                   [](const Candidate& a, const Candidate& b) { return a.tf_s < b.tf_s; });
  return out;
}

double LatestScheduled(const std::vector<VirtualVehicle>& scheduled) {
  double latest = -std::numeric_limits<double>::infinity();
  for (const VirtualVehicle& v : scheduled) latest = std::max(latest, v.plan.end_time_s());
  return latest;
}

// The natural plan (in the gaps the main road has: the first terminal speed that has one), the
// free plan (as if the main road made room at once) and the grid's start t0.
struct MergeStarts {
  MergePlan natural;
  double natural_speed_mps{0.0};
  MergePlan free;
  double t0_s{std::numeric_limits<double>::infinity()};
};

MergeStarts StartsOf(const PlannerParams& planner, const CooperativeRequest& request,
                     const CooperativePrediction& base) {
  MergeStarts out;
  const MergeRequest& merge = request.merge;
  MergeRequest with_road = merge;
  for (double t : base.KnownTimes()) with_road.main_arrival_times_s.push_back(t);
  out.natural_speed_mps = merge.terminal_speed_mps;
  bool drawn_planned = false;
  MergeRequest empty = merge;
  const std::vector<double> speeds = TerminalSpeeds(request);
  for (std::size_t k = 0; k < speeds.size(); ++k) {
    with_road.terminal_speed_mps = empty.terminal_speed_mps = speeds[k];
    if (!out.natural.Planned()) {
      out.natural = PlanMerge(planner, with_road);
      out.natural_speed_mps = speeds[k];
    }
    const MergePlan f = PlanMerge(planner, empty);
    // The grid starts at the first terminal speed's free merge (a faster v_f merges earlier,
    // which leaves the main road less time), else at the earliest of the others.
    if (f.Planned() && k == 0) {
      out.t0_s = f.merge_time_s();
      drawn_planned = true;
    } else if (f.Planned() && !drawn_planned) {
      out.t0_s = std::min(out.t0_s, f.merge_time_s());
    }
    if (!out.free.Planned() || f.Planned()) out.free = f;
  }
  return out;
}

// One candidate: the main road predicted with its virtual vehicle in place; true (and `out`
// filled with the plan) when accepted.
bool TryCandidate(const PlannerParams& planner, const CooperationParams& p,
                  const model::ControllerParams& controller, const model::HorizonOptions& horizon,
                  const CooperativeRequest& request, const CooperativePrediction& base,
                  const Candidate& c, double latest_scheduled_s, CooperativePlan& out,
                  bool may_slow = true);

// With the merge's comfort set, a candidate refused by it is tried once more at the same t_f
// with the fastest terminal speed below its own that the braking guard's cap admits behind the
// leader the refused prediction found, and that meets the planner's checks (one closed-loop
// prediction more): a merge 2 s behind a slower leader is better made slower than later, or
// from the hold line.
bool TrySlower(const PlannerParams& planner, const CooperationParams& p,
               const model::ControllerParams& controller, const model::HorizonOptions& horizon,
               const CooperativeRequest& request, const CooperativePrediction& base,
               const Candidate& c, const std::optional<LeaderAtMerge>& leader,
               double latest_scheduled_s, CooperativePlan& out) {
  if (!(p.merge_comfort_mps2 > 0.0) || !leader) return false;
  MergeRequest merge = request.merge;
  std::optional<double> best;
  for (const double v_f : TerminalSpeeds(request)) {
    if (!(v_f < c.terminal_speed_mps) || (best && v_f <= *best)) continue;
    if (!CanBrakeBehindItsLeader(controller, planner, p, leader, v_f)) continue;
    merge.terminal_speed_mps = v_f;
    if (CheckMergeTime(planner, merge, c.tf_s).Feasible()) best = v_f;
  }
  if (!best) return false;
  ++out.closed_loop_runs;
  return TryCandidate(planner, p, controller, horizon, request, base, {c.tf_s, *best, c.slot},
                      latest_scheduled_s, out, /*may_slow=*/false);
}

bool TryCandidate(const PlannerParams& planner, const CooperationParams& p,
                  const model::ControllerParams& controller, const model::HorizonOptions& horizon,
                  const CooperativeRequest& request, const CooperativePrediction& base,
                  const Candidate& c, double latest_scheduled_s, CooperativePlan& out,
                  bool may_slow) {
  const MergeRequest& merge = request.merge;
  const double now = merge.time_s;
  const double tf = c.tf_s;
  const VirtualVehicle vehicle = MakeVirtualVehicle(
      controller,
      CubicTrajectory::Through(now, merge.position_m, merge.speed_mps, tf, 0.0,
                               c.terminal_speed_mps),
      c.slot, now);
  std::vector<VirtualVehicle> vehicles = request.scheduled;
  vehicles.push_back(vehicle);
  const double stop =
      std::max(tf, latest_scheduled_s) + planner.min_time_gap_s + p.check_margin_s + 1.0;
  CooperativePrediction pred = PredictCooperativeArrivals(
      controller, p, planner, horizon, request.road, request.mu, vehicles, now, stop, tf);
  const std::optional<LeaderAtMerge> leader = LeaderOf(planner, p, pred, request.scheduled, c);
  if (!Accept(planner, p, request.road, base, pred, vehicles) ||
      !CanBrakeBehindItsLeader(controller, planner, p, leader, c.terminal_speed_mps)) {
    return may_slow && TrySlower(planner, p, controller, horizon, request, base, c, leader,
                                 latest_scheduled_s, out);
  }
  MergeRequest checked = merge;
  checked.terminal_speed_mps = c.terminal_speed_mps;
  for (double t : pred.KnownTimes()) checked.main_arrival_times_s.push_back(t);
  const MergeTimeCheck check = CheckMergeTime(planner, checked, tf);
  if (!check.Feasible()) return false;
  out.plan.status = PlanStatus::kPlanned;
  out.plan.trajectory = vehicle.plan;
  out.plan.check = check;
  out.vehicle = vehicle;
  out.terminal_speed_mps = c.terminal_speed_mps;
  out.prediction = std::move(pred);
  return true;
}

}  // namespace

CooperativePlan PlanCooperativeMerge(const PlannerParams& planner, const CooperationParams& p,
                                     const model::ControllerParams& controller,
                                     const model::HorizonOptions& horizon,
                                     const CooperativeRequest& request) {
  CooperativePlan out;
  const MergeRequest& merge = request.merge;
  const double now = merge.time_s;
  const CooperativePrediction base =
      request.base
          ? *request.base
          : PredictCooperativeArrivals(controller, p, planner, horizon, request.road, request.mu,
                                       request.scheduled, now, now + horizon.horizon_s);
  if (!request.base) ++out.closed_loop_runs;
  if (base.status == PredictionStatus::kInvalidInput) {
    out.plan.status = PlanStatus::kInvalidInput;
    out.plan.message = "main road: " + base.message;
    return out;
  }
  const MergeStarts starts = StartsOf(planner, request, base);
  if (!std::isfinite(starts.t0_s)) {
    out.plan = starts.free;  // No terminal speed admits a merge at all: its verdict.
    return out;
  }
  const MergePlan& natural = starts.natural;
  const double latest = LatestScheduled(request.scheduled);
  model::HorizonOptions candidate_horizon = horizon;
  candidate_horizon.time_step_s = p.time_step_s;
  // The natural plan (first) is always tried: it needs the least of the main road.
  int budget = p.max_candidates + (natural.Planned() ? 1 : 0);
  // The step's share: a search that needs more goes on at the next step after the last tried.
  // At least one candidate a call, so that a resumed search always moves on.
  int step_budget = std::max(1, p.max_predictions_per_step - out.closed_loop_runs);
  std::vector<Candidate> tried;
  for (const Candidate& c :
       Candidates(planner, p, controller, request, base, starts.t0_s, natural,
                  starts.natural_speed_mps)) {
    if (c.tf_s <= request.resume_after_tf_s + kResumeSlackS) continue;
    const bool repeated = std::any_of(tried.begin(), tried.end(), [&](const Candidate& t) {
      return t.slot == c.slot && std::abs(t.tf_s - c.tf_s) < 1e-6;
    });
    if (repeated) continue;
    if (budget-- <= 0) break;
    if (step_budget-- <= 0) {
      out.out_of_budget = true;
      break;
    }
    tried.push_back(c);
    out.last_tried_tf_s = c.tf_s;
    ++out.closed_loop_runs;
    if (TryCandidate(planner, p, controller, candidate_horizon, request, base, c, latest, out)) {
      out.natural = natural.Planned() && std::abs(natural.merge_time_s() - c.tf_s) < 1e-6;
      return out;
    }
  }
  out.plan.status = PlanStatus::kInfeasible;
  out.plan.reason = Infeasibility::kLateralGap;
  if (out.out_of_budget) {
    out.plan.message = "the step's " + std::to_string(p.max_predictions_per_step) +
                       " closed-loop predictions ran out; the search goes on after t_f = " +
                       std::to_string(out.last_tried_tf_s) + " s";
    return out;
  }
  out.plan.message = "no candidate merge time opened a gap of t_min on both sides (" +
                     std::to_string(out.closed_loop_runs) + " closed-loop predictions)";
  return out;
}

}  // namespace mergemu::coordinator
