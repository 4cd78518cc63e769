#include "mergemu/runtime/control_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "mergemu/coordinator/arrivals.hpp"
#include "mergemu/coordinator/planner.hpp"
#include "mergemu/coordinator/terminal_speed.hpp"
#include "mergemu/coordinator/zone.hpp"
#include "mergemu/model/controller.hpp"
#include "mergemu/runtime/describe_roads.hpp"

namespace mergemu::runtime {

using Clock = std::chrono::steady_clock;

// A plan is kept while it misses t_min by less than this against a new prediction (s): the
// prediction of the same vehicles moves by round-off from step to step.
constexpr double kReplanSlack = 1e-3;
constexpr double kStandstillSpeed = 0.1;  // m/s

CheckedCommand CheckCommand(double speed_mps, double accel_mps2, double step_length_s,
                            double max_speed_mps, double fallback_mps2) {
  CheckedCommand c;
  double a = accel_mps2;
  if (!std::isfinite(a)) {
    a = fallback_mps2;
    c.fallback = true;
  }
  double v = sumo::SpeedForAcceleration(speed_mps, a, step_length_s);
  if (!(v >= 0.0)) {
    v = 0.0;
    c.clamped = true;
  } else if (v > max_speed_mps) {
    v = max_speed_mps;
    c.clamped = true;
  }
  c.speed_mps = v;
  c.accel_mps2 = (v - speed_mps) / step_length_s;
  return c;
}

ControlLoop::ControlLoop(RuntimeParams params, sumo::Simulation& simulation,
                         const coordinator::GainPolicy& policy, RunObserver* observer)
    : params_(std::move(params)), sim_(simulation), policy_(policy), observer_(observer) {}

sumo::Status ControlLoop::Initialise() {
  DescribedRoads roads;
  const sumo::Status s = DescribeRoads(sim_, params_.road, &roads);
  if (!s.Ok()) return s;
  road_map_ = std::move(roads.map);
  time_s_ = sim_.Current().time_s;
  return {};
}

std::vector<VehicleMetrics> ControlLoop::vehicle_metrics() const {
  std::vector<VehicleMetrics> all = finished_;
  std::vector<const Tracked*> live;
  for (const auto& [id, t] : tracked_) live.push_back(&t);
  std::sort(live.begin(), live.end(),
            [](const Tracked* a, const Tracked* b) { return a->ordinal < b->ordinal; });
  for (const Tracked* t : live) all.push_back(t->metrics);
  return all;
}

std::map<std::string, double> ControlLoop::CurrentGains() const {
  std::map<std::string, double> gains;
  for (const std::string& id : main_order_) {
    const Tracked& t = tracked_.at(id);
    gains[id] = std::isnan(t.mu) ? params_.loop.initial_mu : t.mu;
  }
  return gains;
}

void ControlLoop::Forget(const std::string& id) {
  const auto it = tracked_.find(id);
  if (it == tracked_.end()) return;
  if (it->second.pending_merge >= 0) FinishMerge(it->second.pending_merge);
  finished_.push_back(it->second.metrics);
  tracked_.erase(it);
}

void ControlLoop::FinishMerge(int index) {
  PendingMerge& p = pending_[static_cast<std::size_t>(index)];
  if (p.done) return;
  p.done = true;
  p.record.window_s = std::min(params_.loop.merged_window_s, time_s_ - p.merge_time_s);
  if (const auto it = tracked_.find(p.record.vehicle); it != tracked_.end()) {
    it->second.pending_merge = -1;
  }
  metrics_.merged_peak_abs_accel_max_mps2 =
      std::max(metrics_.merged_peak_abs_accel_max_mps2, p.record.peak_abs_accel_after_mps2);
  merged_peak_sum_ += p.record.peak_abs_accel_after_mps2;
  if (observer_) observer_->OnMerge(p.record);
}

void ControlLoop::FlushMerges() {
  for (std::size_t i = 0; i < pending_.size(); ++i) FinishMerge(static_cast<int>(i));
  const auto done = static_cast<double>(std::count_if(
      pending_.begin(), pending_.end(), [](const PendingMerge& p) { return p.done; }));
  metrics_.merged_peak_abs_accel_mean_mps2 = done > 0 ? merged_peak_sum_ / done : 0.0;
}

void ControlLoop::OnCrossing(const std::string& id, double time_s, bool from_ramp, Tracked& t) {
  // The vehicle that crossed just before this one, and this one as the follower of earlier
  // merges still waiting for theirs.
  const std::optional<Crossing> previous =
      crossings_.empty() ? std::nullopt : std::optional<Crossing>(crossings_.back());
  for (PendingMerge& p : pending_) {
    if (p.done || p.record.gap_to_follower_s || p.record.vehicle == id) continue;
    p.record.gap_to_follower_s = time_s - p.record.actual_merge_time_s;
    p.record.follower = id;
    metrics_.min_merge_time_gap_s =
        std::min(metrics_.min_merge_time_gap_s, *p.record.gap_to_follower_s);
  }
  crossings_.push_back({time_s, id});
  if (!from_ramp) return;

  ++metrics_.merges;
  PendingMerge p;
  p.merge_time_s = time_s;
  MergeRecord& r = p.record;
  r.vehicle = id;
  r.plan_time_s = t.plan_time_s;
  r.planned = t.plan.has_value();
  if (t.plan) r.planned_merge_time_s = t.plan->end_time_s();
  if (!t.plan) ++metrics_.unplanned_merges;
  r.planned_terminal_speed_mps = t.terminal_speed_mps;
  r.drawn_terminal_speed_mps = t.drawn_terminal_speed_mps;
  r.actual_merge_time_s = time_s;
  if (previous) {
    r.gap_to_leader_s = time_s - previous->time_s;
    r.leader = previous->vehicle;
    metrics_.min_merge_time_gap_s = std::min(metrics_.min_merge_time_gap_s, *r.gap_to_leader_s);
  }
  r.policy = policy_.Name();
  t.pending_merge = static_cast<int>(pending_.size());
  pending_.push_back(std::move(p));
}

void ControlLoop::Observe(const sumo::StepData& data, double dt) {
  metrics_.collision_reports += static_cast<std::int64_t>(data.collided.size());
  metrics_.teleports += static_cast<std::int64_t>(data.teleport_started.size());
  metrics_.vanished += static_cast<std::int64_t>(data.vanished.size());
  metrics_.vehicles_arrived += static_cast<std::int64_t>(data.arrived.size());
  for (const std::string& id : data.arrived) Forget(id);
  for (const std::string& id : data.vanished) Forget(id);

  std::vector<std::pair<double, std::string>> main, ramp;
  std::vector<std::string> merged_now;
  for (const sumo::VehicleState& v : data.vehicles) {
    auto [it, inserted] = tracked_.try_emplace(v.id);
    Tracked& t = it->second;
    if (inserted) {
      t.ordinal = next_ordinal_++;
      t.metrics.id = v.id;
      t.metrics.entered_s = data.time_s;
      ++metrics_.vehicles_seen;
    }
    t.metrics.last_seen_s = data.time_s;
    if (!v.on_road) {
      t.commanded_accel_mps2 = kNone;  // A teleport breaks the command's step.
      t.seen_before = false;
      continue;
    }
    // The realised acceleration of the step just done against what was commanded for it; a
    // command sent in the step the speed mode was set may still have been checked by SUMO.
    if (!std::isnan(t.commanded_accel_mps2) && t.speed_mode_time_s < data.time_s - dt - 1e-9) {
      metrics_.max_command_error_mps2 = std::max(metrics_.max_command_error_mps2,
                                                 std::abs(v.accel_mps2 - t.commanded_accel_mps2));
    }
    t.commanded_accel_mps2 = kNone;
    const double a = v.accel_mps2;
    t.metrics.peak_abs_accel_mps2 = std::max(t.metrics.peak_abs_accel_mps2, std::abs(a));
    t.metrics.integral_sq_accel += a * a * dt;
    metrics_.peak_abs_accel_mps2 = std::max(metrics_.peak_abs_accel_mps2, std::abs(a));
    metrics_.integral_sq_accel += a * a * dt;
    if (t.pending_merge >= 0) {
      MergeRecord& r = pending_[static_cast<std::size_t>(t.pending_merge)].record;
      r.peak_abs_accel_after_mps2 = std::max(r.peak_abs_accel_after_mps2, std::abs(a));
      r.max_accel_after_mps2 = std::max(r.max_accel_after_mps2, a);
      r.min_accel_after_mps2 = std::min(r.min_accel_after_mps2, a);
    }

    const Place place = road_map_->Locate(v.road_id, v.lane_position_m);
    if (inserted) {
      t.metrics.first_road = place.road;
      if (place.road == Road::kMain) main_changed_ = true;
    }
    if (place.road == Road::kOther) {
      t.road = Road::kOther;
      t.seen_before = false;
      continue;
    }
    if (t.seen_before && t.position_m < 0.0 && place.position_m >= 0.0 &&
        (t.road == Road::kMain || (t.road == Road::kRamp && place.road == Road::kMain))) {
      // Interpolated within the step: the front crossed x = 0 between the two readings.
      const double fraction = -t.position_m / (place.position_m - t.position_m);
      const double crossing_s = data.time_s - dt + fraction * dt;
      const bool from_ramp = t.road == Road::kRamp;
      if (from_ramp) {
        t.metrics.merged = true;
        // Interpolated speed at the crossing is not known; the first reading after it is.
        merged_now.push_back(v.id);
      }
      OnCrossing(v.id, crossing_s, from_ramp, t);
      if (from_ramp) {
        pending_.back().record.actual_merge_speed_mps = v.speed_mps;
      }
    }
    t.road = place.road;
    t.position_m = place.position_m;
    t.seen_before = true;
    (place.road == Road::kMain ? main : ramp).emplace_back(place.position_m, v.id);
  }

  // Leader first: decreasing position; ties (which cannot happen without an overlap) by id.
  auto order = [](std::vector<std::pair<double, std::string>>& road,
                  std::vector<std::string>& out) {
    std::sort(road.begin(), road.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    out.clear();
    for (const auto& [x, id] : road) out.push_back(id);
  };
  order(main, main_order_);
  order(ramp, ramp_order_);
  for (std::size_t i = 1; i < main.size(); ++i) {
    metrics_.min_spacing_m = std::min(metrics_.min_spacing_m, main[i - 1].first - main[i].first);
  }

  const auto gains_start = Clock::now();
  for (const std::string& id : merged_now) ReassignGains(id);
  metrics_.gains_wall_s += std::chrono::duration<double>(Clock::now() - gains_start).count();

  for (PendingMerge& p : pending_) {
    if (!p.done && data.time_s - p.merge_time_s >= params_.loop.merged_window_s) {
      FinishMerge(static_cast<int>(&p - pending_.data()));
    }
  }
}

void ControlLoop::ReassignGains(const std::string& merged_id) {
  model::PlatoonState road;
  const auto n = static_cast<Eigen::Index>(main_order_.size());
  road.position_m.resize(n);
  road.speed_mps.resize(n);
  const sumo::StepData& data = sim_.Current();
  std::map<std::string, double> speed;
  for (const sumo::VehicleState& v : data.vehicles) speed[v.id] = v.speed_mps;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::string& id = main_order_[static_cast<std::size_t>(i)];
    road.position_m(i) = tracked_.at(id).position_m;
    road.speed_mps(i) = speed.at(id);
  }
  const coordinator::ZoneSelection zone = coordinator::SelectZone(road, params_.coordinator.zone);
  MergeRecord& r = pending_[static_cast<std::size_t>(tracked_.at(merged_id).pending_merge)].record;
  if (zone.indices.empty()) {
    r.gain_status = "empty_zone";
    return;
  }
  const coordinator::GainDecision d = policy_.Assign(zone.state);
  r.gain_status = coordinator::ToString(d.status);
  r.gain_message = d.message;
  r.policy_latency_s = d.compute_time_s;
  if (d.mu.size() != static_cast<Eigen::Index>(zone.indices.size())) return;
  for (std::size_t k = 0; k < zone.indices.size(); ++k) {
    const std::string& id = main_order_[static_cast<std::size_t>(zone.indices[k])];
    const double mu = d.mu(static_cast<Eigen::Index>(k));
    tracked_.at(id).mu = mu;
    r.assigned_vehicles.push_back(id);
    r.assigned_mu.push_back(mu);
  }
}

void ControlLoop::PlanRampVehicles(double now_s) {
  const coordinator::PlannerParams& planner = params_.coordinator.planner;
  auto in_zone = [&](const Tracked& t) {
    return t.position_m >= -planner.ramp_zone_length_m && t.position_m < 0.0;
  };
  bool wants_plan = false;
  bool has_plans = false;
  for (const std::string& id : ramp_order_) {
    const Tracked& t = tracked_.at(id);
    if (!in_zone(t)) continue;
    if (t.plan) {
      has_plans = true;
    } else if (now_s >= t.next_plan_time_s) {
      wants_plan = true;
    }
  }
  // A main-road vehicle that entered after a plan was made was not in its prediction: the
  // plans are checked against the new prediction then.
  const bool recheck = main_changed_ && has_plans;
  main_changed_ = false;
  if (!wants_plan && !recheck) return;

  // The main road's predicted crossings, from the model with every vehicle's own gain, plus
  // the crossings of the last t_min seconds, which still constrain a merge that comes soon.
  const auto n = static_cast<Eigen::Index>(main_order_.size());
  model::PlatoonState road;
  road.position_m.resize(n);
  road.speed_mps.resize(n);
  Eigen::VectorXd mu(n);
  std::map<std::string, double> speed;
  for (const sumo::VehicleState& v : sim_.Current().vehicles) speed[v.id] = v.speed_mps;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Tracked& t = tracked_.at(main_order_[static_cast<std::size_t>(i)]);
    road.position_m(i) = t.position_m;
    road.speed_mps(i) = std::min(speed.at(main_order_[static_cast<std::size_t>(i)]),
                                 params_.controller.max_speed_mps);
    mu(i) = std::isnan(t.mu) ? params_.loop.initial_mu : t.mu;
  }
  std::vector<double> arrivals;
  if (n > 0) {
    const coordinator::ArrivalPrediction prediction = coordinator::PredictArrivals(
        params_.controller, params_.coordinator.prediction, road, mu, now_s);
    if (prediction.status == coordinator::PredictionStatus::kInvalidInput) {
      ++metrics_.infeasible_reasons["main_road_prediction"];
      return;
    }
    arrivals = prediction.KnownTimes();
  }
  for (const Crossing& c : crossings_) {
    if (c.time_s > now_s - planner.min_time_gap_s) arrivals.push_back(c.time_s);
  }

  // First in, first out: a vehicle is planned only once every ramp vehicle ahead of it in the
  // zone has a plan, so no plan ignores a vehicle ahead that is still unscheduled. A plan that
  // now conflicts with a predicted main-road crossing is dropped with every plan behind it.
  bool dropping = false;
  std::vector<const std::string*> to_plan;
  for (const std::string& id : ramp_order_) {
    Tracked& t = tracked_.at(id);
    if (!in_zone(t)) continue;
    if (t.plan && !dropping && recheck) {
      for (double arrival : arrivals) {
        if (std::abs(t.plan->end_time_s() - arrival) < planner.min_time_gap_s - kReplanSlack) {
          dropping = true;
          break;
        }
      }
    }
    if (t.plan && dropping) {
      t.plan.reset();
      ++metrics_.replans;
    }
    if (t.plan) continue;
    if (now_s < t.next_plan_time_s && !dropping) break;
    to_plan.push_back(&id);
  }

  for (const std::string* id : to_plan) {
    Tracked& t = tracked_.at(*id);
    coordinator::MergeRequest request;
    request.time_s = now_s;
    request.position_m = t.position_m;
    // The planner needs v0 > v_min strictly; a held vehicle at rest starts its plan at
    // v_min + kStandstillSpeed, which the first command realises within one step.
    request.speed_mps = std::max(speed.at(*id), planner.min_speed_mps + kStandstillSpeed);
    t.drawn_terminal_speed_mps =
        coordinator::ChooseTerminalSpeed(params_.coordinator.terminal_speed, planner.max_speed_mps,
                                         params_.controller.desired_speed_mps, t.ordinal);
    request.main_arrival_times_s = arrivals;
    for (const std::string& other : ramp_order_) {
      const Tracked& o = tracked_.at(other);
      if (o.plan && &o != &t) request.ramp_plans.push_back(*o.plan);
    }
    // The drawn terminal speed first, then the grid nearest to it.
    std::vector<double> candidates{t.drawn_terminal_speed_mps};
    if (params_.loop.terminal_speed_step_mps > 0.0) {
      std::vector<double> grid;
      const double lowest =
          std::max(planner.min_speed_mps, params_.coordinator.terminal_speed.uniform_min_mps);
      for (double v = planner.max_speed_mps; v >= lowest - 1e-9;
           v -= params_.loop.terminal_speed_step_mps) {
        grid.push_back(v);
      }
      std::sort(grid.begin(), grid.end(), [&](double a, double b) {
        return std::abs(a - t.drawn_terminal_speed_mps) < std::abs(b - t.drawn_terminal_speed_mps);
      });
      candidates.insert(candidates.end(), grid.begin(), grid.end());
    }
    ++metrics_.plans;
    coordinator::MergePlan plan;
    for (double v_f : candidates) {
      request.terminal_speed_mps = v_f;
      plan = coordinator::PlanMerge(planner, request);
      // Reasons that no terminal speed can cure end the search at once.
      if (plan.Planned() || plan.reason == coordinator::Infeasibility::kInitialSpeed ||
          plan.reason == coordinator::Infeasibility::kInitialGap ||
          plan.reason == coordinator::Infeasibility::kOutsideZone ||
          plan.status == coordinator::PlanStatus::kInvalidInput) {
        break;
      }
    }
    if (plan.Planned()) {
      t.plan = plan.trajectory;
      t.plan_time_s = now_s;
      t.terminal_speed_mps = request.terminal_speed_mps;
      if (request.terminal_speed_mps != t.drawn_terminal_speed_mps) {
        ++metrics_.terminal_speed_fallbacks;
      }
    } else {
      ++metrics_.infeasible_plans;
      ++metrics_.infeasible_reasons[coordinator::ToString(plan.reason)];
      t.next_plan_time_s = now_s + params_.loop.replan_interval_s;
      break;  // Those behind wait for this one (first in, first out).
    }
  }
}

void ControlLoop::CountBoundViolation(double accel_mps2) {
  const coordinator::PlannerParams& p = params_.coordinator.planner;
  auto excess = [&](double a) { return std::max(p.min_accel_mps2 - a, a - p.max_accel_mps2); };
  if (!(excess(accel_mps2) > kAccelBoundTolerance)) return;
  ++metrics_.accel_bound_violations;
  double& worst = metrics_.accel_bound_worst_mps2;
  if (std::isnan(worst) || excess(accel_mps2) > excess(worst)) worst = accel_mps2;
}

void ControlLoop::Paint(const std::string& id, Tracked& t, Role role) {
  if (!colour_by_role_) return;
  const model::OptimizerOptions range;  // The gains' range, for the shade.
  const sumo::Color c = RoleColour(role, t.mu, range.mu_min, range.mu_max);
  if (t.painted && t.painted->r == c.r && t.painted->g == c.g && t.painted->b == c.b) return;
  if (sim_.SetColor(id, c) == sumo::CommandStatus::kOk) t.painted = c;
}

void ControlLoop::CommandVehicles(double now_s, double dt) {
  const model::ControllerParams& p = params_.controller;
  std::map<std::string, double> speed;
  std::map<std::string, const sumo::VehicleState*> state;
  for (const sumo::VehicleState& v : sim_.Current().vehicles) {
    speed[v.id] = v.speed_mps;
    state[v.id] = &v;
  }
  // The row of a vehicle, with SUMO's own view of where it is.
  auto row = [&](const std::string& id, Road road, const Tracked& t, double mu) {
    const sumo::VehicleState& s = *state.at(id);
    return TrajectoryRow{
        now_s, id,        road,         t.position_m,      s.speed_mps, t.commanded_accel_mps2,
        mu,    s.road_id, s.lane_index, s.lane_position_m, s.x_m,       s.y_m};
  };

  auto send = [&](const std::string& id, Tracked& t, double v, double a) {
    const CheckedCommand c =
        CheckCommand(v, a, dt, p.max_speed_mps, params_.loop.fallback_decel_mps2);
    const auto start = Clock::now();
    struct Timer {
      Clock::time_point start;
      double& total;
      ~Timer() { total += std::chrono::duration<double>(Clock::now() - start).count(); }
    } timer{start, metrics_.command_wall_s};
    metrics_.clamped_commands += c.clamped ? 1 : 0;
    metrics_.fallback_commands += c.fallback ? 1 : 0;
    CountBoundViolation(std::isfinite(a) ? a : c.accel_mps2);
    if (!t.speed_mode_sent) {
      if (sim_.SetSpeedMode(id, sumo::kSpeedModeAllChecksOff) == sumo::CommandStatus::kVanished) {
        ++metrics_.vanished_commands;
        return;
      }
      t.speed_mode_sent = true;
      t.speed_mode_time_s = now_s;
    }
    const sumo::CommandStatus s = sim_.SetSpeed(id, c.speed_mps);
    if (s == sumo::CommandStatus::kVanished) {
      ++metrics_.vanished_commands;
      return;
    }
    if (s == sumo::CommandStatus::kOk) t.commanded_accel_mps2 = c.accel_mps2;
    return;
  };

  rows_.clear();
  const std::size_t n = main_order_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& id = main_order_[i];
    Tracked& t = tracked_.at(id);
    const double ahead =
        i > 0 ? tracked_.at(main_order_[i - 1]).position_m - t.position_m : model::kNoNeighbour;
    const double behind =
        i + 1 < n ? t.position_m - tracked_.at(main_order_[i + 1]).position_m : model::kNoNeighbour;
    if (std::isnan(t.mu)) t.mu = params_.loop.initial_mu;
    const double v = speed.at(id);
    const double a =
        model::CruiseAcceleration(p, std::min(v, p.max_speed_mps), t.mu, ahead, behind);
    send(id, t, v, a);
    Paint(id, t, t.metrics.merged ? Role::kMerged : Role::kMain);
    rows_.push_back(row(id, Road::kMain, t, t.mu));
  }
  const coordinator::PlannerParams& planner = params_.coordinator.planner;
  double ahead_m = std::numeric_limits<double>::infinity();  // The ramp vehicle ahead's position.
  for (const std::string& id : ramp_order_) {
    Tracked& t = tracked_.at(id);
    const double v = speed.at(id);
    if (t.plan) {
      // The cubic's speed one step ahead; past t_f (the front not yet on the merge edge) the
      // terminal speed is held.
      const double t_next = std::min(now_s + dt, t.plan->end_time_s());
      send(id, t, v, (t.plan->Speed(t_next) - v) / dt);
      Paint(id, t, Role::kRampPlanned);
    } else if (t.position_m >= -planner.ramp_zone_length_m) {
      // Held: keep the speed until braking at -v^2 / (2 d) is needed to stop d before the stop
      // line (hold_margin before the merge point, or s_bar behind the vehicle ahead).
      const double hold_line = t.position_m < -params_.loop.hold_distance_m
                                   ? -params_.loop.hold_distance_m
                                   : -params_.loop.hold_margin_m;
      const double line = std::min(hold_line, ahead_m - planner.standstill_gap_m);
      const double d = line - t.position_m;
      constexpr double kStartBraking = -0.5;  // m/s^2: below this, brake; above, cruise.
      double a = d > 0.0 ? -v * v / (2.0 * d) : planner.min_accel_mps2;
      a = a < kStartBraking ? std::max(a, planner.min_accel_mps2) : 0.0;
      send(id, t, v, a);
      Paint(id, t, Role::kRampHeld);
      ++metrics_.held_vehicle_steps;
    } else {
      Paint(id, t, Role::kRampSumo);
    }
    ahead_m = t.position_m;
    rows_.push_back(row(id, Road::kRamp, t, kNone));
  }
  if (observer_) {
    const auto start = Clock::now();
    observer_->OnStep(rows_);
    metrics_.output_wall_s += std::chrono::duration<double>(Clock::now() - start).count();
  }
}

sumo::Status ControlLoop::StepOnce() {
  const auto t0 = Clock::now();
  const sumo::Status status = sim_.Step();
  const auto t1 = Clock::now();
  metrics_.simulation_wall_s += std::chrono::duration<double>(t1 - t0).count();
  if (!status.Ok()) return status;
  const sumo::StepData& data = sim_.Current();
  const double dt = sim_.StepLength();
  time_s_ = data.time_s;
  ++metrics_.steps;
  Observe(data, dt);
  const auto plan_start = Clock::now();
  PlanRampVehicles(time_s_);
  metrics_.planning_wall_s += std::chrono::duration<double>(Clock::now() - plan_start).count();
  CommandVehicles(time_s_, dt);
  const double controller_s = std::chrono::duration<double>(Clock::now() - t1).count();
  metrics_.controller_wall_s += controller_s;
  metrics_.controller_max_step_s = std::max(metrics_.controller_max_step_s, controller_s);
  return status;
}

LoopOutcome ControlLoop::Run(double end_time_s, const std::function<bool()>& between_steps) {
  const auto start = Clock::now();
  const double start_s = time_s_;
  LoopOutcome outcome;
  const double half_step = 0.5 * sim_.StepLength();
  while (time_s_ + half_step < end_time_s) {
    if (between_steps && !between_steps()) {
      outcome.stop_reason = "stopped on request";
      break;
    }
    const sumo::Status s = StepOnce();
    if (s.code == sumo::StatusCode::kSimulationEnded) {
      outcome.complete = true;
      outcome.stop_reason = "the simulation ended: " + s.message;
      break;
    }
    if (!s.Ok()) {
      outcome.status = s;
      outcome.stop_reason = std::string(sumo::ToString(s.code)) + ": " + s.message;
      break;
    }
  }
  if (outcome.stop_reason.empty()) {
    outcome.complete = true;
    outcome.stop_reason = "reached the end time";
  }
  FlushMerges();
  metrics_.simulated_s = time_s_ - start_s;
  metrics_.wall_s += std::chrono::duration<double>(Clock::now() - start).count();
  const sumo::Counters& c = sim_.counters();
  metrics_.vanished_commands = std::max(metrics_.vanished_commands, c.vanished_commands);
  return outcome;
}

}  // namespace mergemu::runtime
