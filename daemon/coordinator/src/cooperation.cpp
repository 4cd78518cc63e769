#include "mergemu/coordinator/cooperation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "mergemu/model/controller.hpp"
#include "mergemu/model/interaction.hpp"

namespace mergemu::coordinator {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Finite(double v) { return std::isfinite(v); }

// The real vehicles' state of one RK4 stage and the virtual vehicles at its time.
struct Stage {
  Eigen::VectorXd x;
  Eigen::VectorXd v;
};

bool InOmega(const model::ControllerParams& c, const Stage& s) {
  for (Eigen::Index i = 0; i < s.x.size(); ++i) {
    if (!Finite(s.x(i)) || !Finite(s.v(i)) || s.v(i) < 0.0 || s.v(i) > c.max_speed_mps) {
      return false;
    }
    if (i > 0 && s.x(i - 1) - s.x(i) <= c.min_spacing_m) return false;
  }
  return true;
}

}  // namespace

std::optional<common::FieldError> CooperationParams::Validate() const {
  if (!Finite(max_push_mps2) || max_push_mps2 < 0.0) {
    return common::Invalid("max_push_mps2", max_push_mps2, "a finite value >= 0");
  }
  if (!Finite(width_m) || width_m <= 0.0) {
    return common::Invalid("width_m", width_m, "a finite value > 0");
  }
  if (!Finite(time_margin_s) || time_margin_s < 0.0) {
    return common::Invalid("time_margin_s", time_margin_s, "a finite value >= 0");
  }
  if (!Finite(ramp_in_s) || ramp_in_s < 0.0) {
    return common::Invalid("ramp_in_s", ramp_in_s, "a finite value >= 0");
  }
  // A merged vehicle's entry (VirtualVehicles) lasts 30 s after its merge; the push must be
  // full by then, or it would jump.
  if (!Finite(merged_push_ramp_in_s) || merged_push_ramp_in_s < 0.0 ||
      merged_push_ramp_in_s > 30.0) {
    return common::Invalid("merged_push_ramp_in_s", merged_push_ramp_in_s, "a value in [0, 30] s");
  }
  if (!Finite(check_margin_s) || check_margin_s < 0.0) {
    return common::Invalid("check_margin_s", check_margin_s, "a finite value >= 0");
  }
  if (!Finite(time_step_s) || time_step_s <= 0.0 || time_step_s > 1.0) {
    return common::Invalid("time_step_s", time_step_s, "a value in (0, 1] s");
  }
  if (!Finite(window_s) || window_s < 0.0 || window_s > 600.0) {
    return common::Invalid("window_s", window_s, "a value in [0, 600] s");
  }
  if (!Finite(candidate_step_s) || candidate_step_s <= 0.0) {
    return common::Invalid("candidate_step_s", candidate_step_s, "a finite value > 0");
  }
  if (!Finite(guard_rate_per_s) || guard_rate_per_s < 0.0 || guard_rate_per_s > 10.0) {
    return common::Invalid("guard_rate_per_s", guard_rate_per_s, "a value in [0, 10] 1/s");
  }
  if (!Finite(yield_decel_mps2) || yield_decel_mps2 < 0.0) {
    return common::Invalid("yield_decel_mps2", yield_decel_mps2, "a finite value >= 0");
  }
  if (!Finite(yield_min_speed_mps) || yield_min_speed_mps < 0.0) {
    return common::Invalid("yield_min_speed_mps", yield_min_speed_mps, "a finite value >= 0");
  }
  if (!Finite(safety_decel_mps2) || safety_decel_mps2 < 0.0) {
    return common::Invalid("safety_decel_mps2", safety_decel_mps2, "a finite value >= 0");
  }
  if (!Finite(safety_margin_m) || safety_margin_m < 0.0) {
    return common::Invalid("safety_margin_m", safety_margin_m, "a finite value >= 0");
  }
  if (!Finite(safety_rate_per_s) || safety_rate_per_s <= 0.0 || safety_rate_per_s > 10.0) {
    return common::Invalid("safety_rate_per_s", safety_rate_per_s, "a value in (0, 10] 1/s");
  }
  if (!Finite(merge_comfort_mps2) || merge_comfort_mps2 < 0.0) {
    return common::Invalid("merge_comfort_mps2", merge_comfort_mps2,
                           "a finite value >= 0 (0: off)");
  }
  if (max_candidates < 1 || max_candidates > 1000) {
    return common::Invalid("max_candidates", max_candidates, "an integer in [1, 1000]");
  }
  if (max_predictions_per_step < 1 || max_predictions_per_step > 1000) {
    return common::Invalid("max_predictions_per_step", max_predictions_per_step,
                           "an integer in [1, 1000]");
  }
  return std::nullopt;
}

double SettleRate(const model::ControllerParams& controller, double mu) {
  return mu + model::GainShape(controller, 0.0);
}

VirtualVehicle MakeVirtualVehicle(const model::ControllerParams& controller,
                                  const CubicTrajectory& plan, int slot, double start_s) {
  return {plan, slot, start_s, controller.desired_speed_mps,
          SettleRate(controller, model::kBaselineMu)};
}

double MergedAccelerationCut(const CooperationParams& p, const PlannerParams& planner) {
  if (!p.enabled) return kInf;
  return p.merge_comfort_mps2 > 0.0 ? std::min(planner.max_accel_mps2, p.merge_comfort_mps2)
                                    : planner.max_accel_mps2;
}

double MergedPushWeight(const CooperationParams& p, const VirtualState* own_merge) {
  if (own_merge == nullptr || own_merge->plan == nullptr || !(p.merged_push_ramp_in_s > 0.0)) {
    return 1.0;
  }
  return SmoothStep((own_merge->time_s - own_merge->plan->end_time_s()) / p.merged_push_ramp_in_s);
}

double SmoothStep(double z) {
  if (!(z > 0.0)) return 0.0;
  if (z >= 1.0) return 1.0;
  return z * z * (3.0 - 2.0 * z);
}

double CooperativeSlope(const CooperationParams& p, double gap_m, double range_m) {
  if (!(gap_m < range_m)) return 0.0;  // Beyond the cooperative range (and +inf gaps).
  return -p.max_push_mps2 * SmoothStep((range_m - gap_m) / p.width_m);
}

VirtualState StateAt(const CooperationParams& p, const VirtualVehicle& v, double t_s,
                     double max_accel_mps2) {
  VirtualState s;
  s.slot = v.slot;
  s.weight = p.ramp_in_s > 0.0 ? SmoothStep((t_s - v.start_time_s) / p.ramp_in_s) : 1.0;
  s.time_s = t_s;
  s.plan = &v.plan;
  s.on_road = v.on_road;
  const double tf = v.plan.end_time_s();
  if (v.on_road) {
    s.merged = true;
    return s;
  }
  if (t_s < tf) {
    s.position_m = v.plan.Position(t_s);
    s.time_to_merge_s = tf - t_s;
    s.speed_mps = v.plan.Speed(t_s);
  } else {
    const double v_f = v.plan.Speed(tf);
    const double v_star = v.desired_speed_mps;
    const double k = v.settle_rate_per_s;
    const double u = max_accel_mps2;
    // At u until k (v* - v) = u, at v_1 = v* - u / k after tau_1: the loop's cut.
    double v1 = v_f, tau1 = 0.0;
    if (u > 0.0 && k * (v_star - v_f) > u) {
      v1 = v_star - u / k;
      tau1 = (v1 - v_f) / u;
    }
    const double tau = t_s - tf;
    if (tau < tau1) {
      s.speed_mps = v_f + u * tau;
      s.position_m = v_f * tau + 0.5 * u * tau * tau;
    } else {
      const double x1 = v_f * tau1 + 0.5 * u * tau1 * tau1;
      const double decay = std::exp(-k * (tau - tau1));
      s.speed_mps = v_star + (v1 - v_star) * decay;
      s.position_m = x1 + v_star * (tau - tau1) + (v1 - v_star) * (1.0 - decay) / k;
    }
    s.merged = true;
  }
  return s;
}

double GuardAcceleration(const CooperationParams& p, double delay_s, const VirtualState& s,
                         double x_m, double v_mps) {
  const double k = p.guard_rate_per_s;
  if (s.plan == nullptr || k <= 0.0 || p.yield_decel_mps2 <= 0.0 || x_m >= 0.0) return kInf;
  const double tf = s.plan->end_time_s();
  if (s.time_s > tf + delay_s) return kInf;
  // The point that crosses at t_f + h at v_f: a follower behind it arrives at least h after the
  // ramp vehicle. Not the ramp vehicle's own path: one held at its hold line would hold the
  // follower there too; what matters is the arrival.
  const double v_f = s.plan->Speed(tf);
  const double x_p = v_f * (s.time_s - delay_s - tf);
  const double track = 2.0 * k * (v_f - v_mps) + k * k * (x_p - x_m);
  // The yield fades out over kFadeMps above yield_min_speed_mps: a follower is not stopped for a
  // merge it cannot make room for (one that entered the road after the plan, a plan far ahead);
  // the recheck then finds the conflict and plans the ramp vehicle again.
  constexpr double kFadeMps = 5.0;
  const double floor =
      -p.yield_decel_mps2 * std::clamp((v_mps - p.yield_min_speed_mps) / kFadeMps, 0.0, 1.0);
  return std::max(track, floor);
}

double LeadGuardAcceleration(const CooperationParams& p, double delay_s, const VirtualState& s,
                             double x_m, double v_mps) {
  constexpr double kNoFloor = -std::numeric_limits<double>::infinity();
  const double k = p.guard_rate_per_s;
  if (s.plan == nullptr || k <= 0.0 || p.yield_decel_mps2 <= 0.0) return kNoFloor;
  const double tf = s.plan->end_time_s();
  if (s.time_s >= tf) return kNoFloor;
  // The point that crosses the merge point h before the ramp vehicle at v_f: the leader stays
  // ahead of it (the mirror of the follower's guard), pushed by at most u_y.
  const double v_f = s.plan->Speed(tf);
  const double x_q = v_f * (s.time_s + delay_s - tf);
  const double track = 2.0 * k * (v_f - v_mps) + k * k * (x_q - x_m);
  return std::min(track, p.yield_decel_mps2);
}

double BrakingGuardAcceleration(const model::ControllerParams& controller,
                                const CooperationParams& p, double spacing_m, double v_mps,
                                double leader_v_mps, double leader_a_mps2) {
  const double d = p.safety_decel_mps2;
  if (!(d > 0.0) || !Finite(spacing_m)) return kInf;
  const double margin = spacing_m - controller.min_spacing_m - p.safety_margin_m -
                        (v_mps * v_mps - leader_v_mps * leader_v_mps) / (2.0 * d);
  constexpr double kSlowestMps = 1.0;  // Below it the cap is that of 1 m/s (no division by 0).
  const double v = std::max(v_mps, kSlowestMps);
  const double cap = (d * (leader_v_mps - v_mps) + leader_v_mps * leader_a_mps2 +
                      d * p.safety_rate_per_s * margin) /
                     v;
  // A standing vehicle is never asked to reverse (the state space keeps v >= 0).
  return v_mps > 0.0 ? cap : std::max(cap, 0.0);
}

void CooperativeAccelerations(const model::ControllerParams& controller, const CooperationParams& p,
                              const PlannerParams& planner,
                              const Eigen::Ref<const Eigen::VectorXd>& position_m,
                              const Eigen::Ref<const Eigen::VectorXd>& speed_mps,
                              const Eigen::Ref<const Eigen::VectorXd>& mu,
                              const std::vector<VirtualState>& virtuals,
                              Eigen::Ref<Eigen::VectorXd> accel_mps2) {
  const Eigen::Index n = position_m.size();
  const double horizon = planner.min_time_gap_s + p.time_margin_s;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double xi = position_m(i);
    double ahead = i > 0 ? position_m(i - 1) - xi : kInf;
    double behind = i + 1 < n ? xi - position_m(i + 1) : kInf;
    // The nearest unmerged virtual vehicle on each side: the last of slot i (just ahead of i)
    // and the first of slot i + 1 (just behind i). Merged ones are neighbours through V'.
    const VirtualState* lead = nullptr;
    const VirtualState* follow = nullptr;
    const VirtualState* guard = nullptr;  // Slot i's latest t_f.
    const VirtualState* merged_ahead = nullptr;  // Nearer than the real leader, when there is one.
    const VirtualState* own_merge = nullptr;     // Vehicle i's own plan, when it merged from the ramp.
    for (const VirtualState& s : virtuals) {
      if (s.slot == i) {
        if (s.plan && (!guard || s.plan->end_time_s() > guard->plan->end_time_s())) guard = &s;
        if (s.on_road) continue;
        if (s.merged && s.position_m - xi < ahead) {
          ahead = s.position_m - xi;
          merged_ahead = &s;
        } else if (!s.merged) {
          lead = &s;
        }
      } else if (s.slot == i + 1 && s.on_road) {
        own_merge = &s;
      } else if (s.slot == i + 1) {
        if (s.merged)
          behind = std::min(behind, xi - s.position_m);
        else if (follow == nullptr)
          follow = &s;
      }
    }
    const double seed_x =
        model::PotentialSlope(controller, ahead) - model::PotentialSlope(controller, behind);
    double x = seed_x;
    if (p.enabled) {
      // Full push at the gap (t_min + margin) v, none from w beyond it.
      const double range = horizon * speed_mps(i) + p.width_m;
      // The virtual vehicle where vehicle i would be when it merges at i's own speed: the gap to
      // it is i's predicted time gap to the merge, in metres at v_i.
      const double v = std::max(speed_mps(i), 0.0);
      if (lead) {
        x += lead->weight * CooperativeSlope(p, -lead->time_to_merge_s * v - xi, range);
      }
      if (follow) {
        x -= follow->weight * MergedPushWeight(p, own_merge) *
             CooperativeSlope(p, xi + follow->time_to_merge_s * v, range);
      }
    }
    const double v_capped = std::min(speed_mps(i), controller.max_speed_mps);
    const double with = model::ForceFromInteraction(controller, v_capped, mu(i), x);
    double a = with;
    if (x != seed_x) {
      // The cooperative part may not take F_i outside the bounds the seed's F_i keeps: between
      // the two forces, both of which keep v in [0, v_max] (F < 0 at v_max, F > 0 at 0).
      const double seed = model::ForceFromInteraction(controller, v_capped, mu(i), seed_x);
      a = std::clamp(with, std::min(seed, planner.min_accel_mps2),
                     std::max(seed, planner.max_accel_mps2));
    }
    if (p.enabled && guard != nullptr) {
      a = std::min(a, GuardAcceleration(p, horizon, *guard, xi, speed_mps(i)));
    }
    if (p.enabled && follow != nullptr) {  // The caps below (safety first) still apply.
      // At most (v_max - v_i) x 1/s: the floor never takes a vehicle past v_max.
      const double room = controller.max_speed_mps - speed_mps(i);
      a = std::max(a, std::min(LeadGuardAcceleration(p, horizon, *follow, xi, speed_mps(i)), room));
    }
    if (p.enabled) {
      // The seed's repulsion V' grows without bound towards L; held-back vehicles in a slow
      // queue sit well inside lambda, where it asks more than u_min. The braking guard, not V',
      // keeps such a vehicle able to stop behind its leader, so the command is cut at u_min
      // except where the guard asks for more. Leader first: its acceleration of this instant
      // is known.
      a = std::max(a, planner.min_accel_mps2);
      if (merged_ahead != nullptr) {  // A merged virtual vehicle is the leader; its a taken as 0.
        a = std::min(a, BrakingGuardAcceleration(controller, p, ahead, speed_mps(i),
                                                 merged_ahead->speed_mps, 0.0));
      } else if (i > 0) {
        a = std::min(a, BrakingGuardAcceleration(controller, p, position_m(i - 1) - xi,
                                                 speed_mps(i), speed_mps(i - 1), accel_mps2(i - 1)));
      }
      // The main road is held back and released often; the seed's return to v*, k (v* - v), is
      // unbounded in the deficit. Accelerating less than asked never closes a gap to the leader
      // (the vehicle behind has its own guards), so the command is cut at u_max.
      a = std::min(a, planner.max_accel_mps2);
    }
    accel_mps2(i) = a;
  }
}

std::vector<double> CooperativePrediction::KnownTimes() const {
  std::vector<double> times;
  for (const auto& t : arrival_time_s) {
    if (t) times.push_back(*t);
  }
  return times;
}

namespace {

class CooperativeLoop {
 public:
  CooperativeLoop(const model::ControllerParams& c, const CooperationParams& p,
                  const PlannerParams& planner, const Eigen::VectorXd& mu,
                  const std::vector<VirtualVehicle>& virtuals, Eigen::Index n)
      : c_(c), p_(p), planner_(planner), mu_(mu), virtuals_(virtuals), states_(virtuals.size()) {
    for (Eigen::VectorXd* v : {&k1v_, &k2v_, &k3v_, &k4v_}) v->resize(n);
    for (Stage* s : {&m_, &next_}) {
      s->x.resize(n);
      s->v.resize(n);
    }
  }

  void Accelerations(double t, const Stage& s, Eigen::VectorXd& out) {
    const double cut = MergedAccelerationCut(p_, planner_);
    for (std::size_t k = 0; k < virtuals_.size(); ++k) states_[k] = StateAt(p_, virtuals_[k], t, cut);
    CooperativeAccelerations(c_, p_, planner_, s.x, s.v, mu_, states_, out);
  }

  // One RK4 step of length h from (t, s) whose first stage's accelerations are k1 (the
  // caller's, at (t, s)), split in halves while the result is not in Omega. Preallocated
  // buffers: no allocation per step (a split step allocates its own).
  bool Step(double t, double h, int halvings, Stage& s, const Eigen::VectorXd& k1) {
    m_.x = s.x + 0.5 * h * s.v;
    m_.v = s.v + 0.5 * h * k1;
    Accelerations(t + 0.5 * h, m_, k2v_);
    next_.x = s.x + h / 6.0 * s.v + h / 3.0 * m_.v;  // Position increments: the stage speeds.
    next_.v = s.v + h / 6.0 * k1 + h / 3.0 * k2v_;
    m_.x = s.x + 0.5 * h * m_.v;
    m_.v = s.v + 0.5 * h * k2v_;
    Accelerations(t + 0.5 * h, m_, k3v_);
    next_.x += h / 3.0 * m_.v;
    next_.v += h / 3.0 * k3v_;
    m_.x = s.x + h * m_.v;
    m_.v = s.v + h * k3v_;
    Accelerations(t + h, m_, k4v_);
    next_.x += h / 6.0 * m_.v;
    next_.v += h / 6.0 * k4v_;
    if (InOmega(c_, next_)) {
      s.x = next_.x;
      s.v = next_.v;
      return true;
    }
    if (halvings <= 0) return false;
    CooperativeLoop half(c_, p_, planner_, mu_, virtuals_, s.x.size());
    if (!half.Step(t, 0.5 * h, halvings - 1, s, k1)) return false;
    Eigen::VectorXd k1_mid(s.x.size());
    half.Accelerations(t + 0.5 * h, s, k1_mid);
    return half.Step(t + 0.5 * h, 0.5 * h, halvings - 1, s, k1_mid);
  }

 private:
  const model::ControllerParams& c_;
  const CooperationParams& p_;
  const PlannerParams& planner_;
  const Eigen::VectorXd& mu_;
  const std::vector<VirtualVehicle>& virtuals_;
  std::vector<VirtualState> states_;
  Eigen::VectorXd k1v_, k2v_, k3v_, k4v_;
  Stage m_, next_;
};

void Record(const model::ControllerParams& c, const Stage& s, const Eigen::VectorXd& a,
            CooperativePrediction& out) {
  for (Eigen::Index i = 0; i < s.x.size(); ++i) {
    out.min_accel_mps2 = std::min(out.min_accel_mps2, a(i));
    out.max_accel_mps2 = std::max(out.max_accel_mps2, a(i));
    out.min_speed_mps = std::min(out.min_speed_mps, s.v(i));
    out.max_speed_mps = std::max(out.max_speed_mps, s.v(i));
    if (i > 0) out.min_spacing_m = std::min(out.min_spacing_m, s.x(i - 1) - s.x(i));
  }
  (void)c;
}

}  // namespace

CooperativePrediction PredictCooperativeArrivals(
    const model::ControllerParams& controller, const CooperationParams& p,
    const PlannerParams& planner, const model::HorizonOptions& horizon,
    const model::PlatoonState& road, const Eigen::VectorXd& mu,
    const std::vector<VirtualVehicle>& virtuals, double now_s, double stop_s,
    double probe_time_s) {
  CooperativePrediction out;
  const Eigen::Index n = road.position_m.size();
  // An empty main road is a valid scene here (nothing to predict), unlike in the model.
  const model::StateProblem problem = n == 0 && road.speed_mps.size() == 0
                                          ? model::StateProblem{}
                                          : model::CheckState(controller, road);
  if (!problem.Ok()) {
    out.message = problem.field + "[" + std::to_string(problem.index) +
                  "] = " + std::to_string(problem.value) + ": expected " + problem.expected;
    return out;
  }
  if (mu.size() != n || !(mu.array() > 0.0).all() || !mu.allFinite()) {
    out.message = "mu: expected one finite gain > 0 per vehicle";
    return out;
  }
  out.arrival_time_s.resize(static_cast<std::size_t>(n));
  out.min_spacing_m = out.min_accel_mps2 = out.min_speed_mps = kInf;
  out.max_accel_mps2 = out.max_speed_mps = -kInf;
  CooperativeLoop loop(controller, p, planner, mu, virtuals, n);
  Stage s{road.position_m, road.speed_mps};
  Eigen::VectorXd a(n), before(n);
  double end_s = std::min(now_s + horizon.horizon_s, stop_s);
  double latest_merge_s = now_s;
  for (const VirtualVehicle& v : virtuals) {
    latest_merge_s = std::max(latest_merge_s, v.plan.end_time_s());
  }
  const double dt = horizon.time_step_s;
  out.status = PredictionStatus::kPredicted;
  for (double t = now_s; t < end_s - 1e-12;) {
    loop.Accelerations(t, s, a);
    Record(controller, s, a, out);
    const double h = std::min(dt, end_s - t);
    before = s.x;
    const Eigen::VectorXd speed_before = s.v;
    if (!loop.Step(t, h, horizon.max_step_halvings, s, a)) {
      out.status = PredictionStatus::kPartial;
      out.message = "the prediction left the state space at t = " + std::to_string(t) + " s";
      return out;
    }
    if (t <= probe_time_s && probe_time_s < t + h + 1e-12) {
      const double w = (probe_time_s - t) / h;
      out.probe_position_m = before + w * (s.x - before);
      out.probe_speed_mps = speed_before + w * (s.v - speed_before);
      out.probe_accel_mps2 = a;
    }
    bool all_crossed = true;
    for (Eigen::Index i = 0; i < n; ++i) {
      auto& arrival = out.arrival_time_s[static_cast<std::size_t>(i)];
      if (s.x(i) < 0.0) all_crossed = false;
      if (arrival || before(i) >= 0.0 || s.x(i) < 0.0) continue;
      arrival = t + h * (-before(i)) / (s.x(i) - before(i));
    }
    t += h;
    // Every crossing is known and every virtual vehicle has merged: nothing left to predict.
    if (all_crossed && t > latest_merge_s) break;
  }
  return out;
}

int SlotFor(const model::PlatoonState& road,
            const std::vector<std::optional<double>>& arrival_time_s, double tf_s) {
  const auto n = static_cast<int>(road.position_m.size());
  int slot = 0;
  while (slot < n) {
    const auto i = static_cast<std::size_t>(slot);
    const bool past = road.position_m(slot) >= 0.0;
    const bool before = i < arrival_time_s.size() && arrival_time_s[i] && *arrival_time_s[i] < tf_s;
    if (!past && !before) break;
    ++slot;
  }
  return slot;
}

}  // namespace mergemu::coordinator
