#include "mergemu/sumo/fake_simulation.hpp"

#include <algorithm>
#include <cmath>

namespace mergemu::sumo {
namespace {

// Half a step of slack so that a time given as a multiple of dt is reached in that step.
constexpr double kTimeSlackSteps = 0.5;

}  // namespace

FakeSimulation::FakeSimulation(FakeNetwork network, double step_length_s, double start_time_s)
    : network_(std::move(network)), step_length_s_(step_length_s), start_time_s_(start_time_s) {
  for (const PathSegment& e : network_.edges) edges_[e.edge_id] = e;
  for (const FakeNetwork::Via& via : network_.vias) edges_[via.internal.edge_id] = via.internal;
  current_.time_s = start_time_s_;
}

bool FakeSimulation::Reached(double now_s, double time_s) const {
  return now_s + kTimeSlackSteps * step_length_s_ >= time_s;
}

Status FakeSimulation::DescribeRoute(const std::vector<std::string>& edge_ids,
                                     std::vector<PathSegment>* segments) {
  segments->clear();
  if (!running_) return {StatusCode::kClosed, "DescribeRoute: the simulation is not running"};
  for (std::size_t k = 0; k < edge_ids.size(); ++k) {
    const auto it = edges_.find(edge_ids[k]);
    if (it == edges_.end()) {
      segments->clear();
      return {StatusCode::kInvalidArgument,
              "edges[" + std::to_string(k) + "] = \"" + edge_ids[k] + "\": unknown edge"};
    }
    PathSegment segment = it->second;
    segment.internal = false;
    segments->push_back(segment);
    if (k + 1 == edge_ids.size()) break;
    for (const FakeNetwork::Via& via : network_.vias) {
      if (via.from == edge_ids[k] && via.to == edge_ids[k + 1]) {
        PathSegment internal = via.internal;
        internal.internal = true;
        segments->push_back(internal);
        break;
      }
    }
  }
  return {};
}

Status FakeSimulation::AddVehicle(const FakeVehicleSpec& spec) {
  auto invalid = [](const std::string& m) { return Status{StatusCode::kInvalidArgument, m}; };
  if (spec.id.empty()) return invalid("id = \"\": expected a vehicle id");
  for (const Vehicle& v : vehicles_) {
    if (v.spec.id == spec.id) return invalid("id = \"" + spec.id + "\": expected a new id");
  }
  if (spec.edges.empty()) return invalid("edges = []: expected at least one edge");
  if (!std::isfinite(spec.depart_speed_mps) || spec.depart_speed_mps < 0.0 ||
      !std::isfinite(spec.depart_time_s) || !std::isfinite(spec.free_accel_mps2) ||
      !std::isfinite(spec.length_m) || spec.length_m <= 0.0) {
    return invalid("vehicle \"" + spec.id + "\": expected finite numbers, speed >= 0, length > 0");
  }
  std::vector<PathSegment> segments;
  Status described = DescribeRoute(spec.edges, &segments);
  if (!described.Ok()) return described;
  std::string message;
  std::optional<RoadPath> route = RoadPath::Make(std::move(segments), &message);
  if (!route) return invalid(message);
  if (spec.depart_position_m < 0.0 || spec.depart_position_m > route->segments().front().length_m) {
    return invalid("depart_position_m: expected a position on edge \"" + spec.edges.front() + "\"");
  }
  Vehicle vehicle;
  vehicle.spec = spec;
  vehicle.route = std::move(*route);
  vehicles_.push_back(std::move(vehicle));
  return {};
}

void FakeSimulation::ScheduleVanish(const std::string& id, double time_s) {
  for (Vehicle& v : vehicles_) {
    if (v.spec.id == id) v.vanish_at_s = time_s;
  }
}

void FakeSimulation::ScheduleTeleport(const std::string& id, double start_s, double end_s) {
  for (Vehicle& v : vehicles_) {
    if (v.spec.id == id) {
      v.teleport_start_s = start_s;
      v.teleport_end_s = end_s;
    }
  }
}

void FakeSimulation::ScheduleConnectionLoss(double time_s) { lose_at_s_ = time_s; }

void FakeSimulation::SetEndTime(double time_s) { end_at_s_ = time_s; }

int FakeSimulation::SpeedModeOf(const std::string& id) const {
  for (const Vehicle& v : vehicles_) {
    if (v.spec.id == id) return v.speed_mode;
  }
  return kSpeedModeDefault;
}

Status FakeSimulation::Step() {
  if (!running_) {
    return last_error_.Ok() ? Status{StatusCode::kClosed, "the simulation is not running"}
                            : last_error_;
  }
  const double now = TimeAt(step_ + 1);
  if (lose_at_s_ && Reached(now, *lose_at_s_)) {
    running_ = false;
    last_error_ = {StatusCode::kConnectionLost, "fake: connection lost (scripted)"};
    return last_error_;
  }
  if (end_at_s_ && now > *end_at_s_ + kTimeSlackSteps * step_length_s_) {
    running_ = false;
    last_error_ = {StatusCode::kSimulationEnded, "fake: end time reached"};
    return last_error_;
  }
  ++step_;
  const double dt = step_length_s_;

  StepData next;
  next.time_s = now;
  next.vanished = std::move(removed_);
  removed_.clear();

  AdvanceActive(now, dt, next);
  DepartDue(now, next);
  for (const std::size_t index : active_) next.vehicles.push_back(StateOf(vehicles_[index]));
  int waiting = 0;
  for (const Vehicle& v : vehicles_) waiting += v.departed ? 0 : 1;
  next.expected_vehicles = static_cast<int>(active_.size()) + waiting;
  counters_.vanished_vehicles += static_cast<std::int64_t>(next.vanished.size());
  ++counters_.steps;
  current_ = std::move(next);
  return {};
}

void FakeSimulation::AdvanceActive(double now, double dt, StepData& next) {
  std::vector<std::size_t> still;
  still.reserve(active_.size());
  for (const std::size_t index : active_) {
    Vehicle& v = vehicles_[index];
    if (v.vanish_at_s && Reached(now, *v.vanish_at_s)) {
      v.gone = true;
      next.vanished.push_back(v.spec.id);
      continue;
    }
    if (v.teleporting) {
      if (v.teleport_end_s && Reached(now, *v.teleport_end_s)) {
        v.teleporting = false;
        next.teleport_ended.push_back(v.spec.id);
      }
      still.push_back(index);
      continue;
    }
    const double v_next =
        v.commanded_mps ? *v.commanded_mps : std::max(0.0, v.v_mps + v.spec.free_accel_mps2 * dt);
    v.a_mps2 = (v_next - v.v_mps) / dt;
    v.x_m += 0.5 * (v.v_mps + v_next) * dt;
    v.v_mps = v_next;
    if (v.x_m >= v.route.length_m()) {
      v.gone = true;
      next.arrived.push_back(v.spec.id);
      continue;
    }
    if (v.teleport_start_s && Reached(now, *v.teleport_start_s)) {
      v.teleporting = true;
      v.teleport_start_s.reset();
      next.teleport_started.push_back(v.spec.id);
    }
    still.push_back(index);
  }
  active_ = std::move(still);
}

void FakeSimulation::DepartDue(double now, StepData& next) {
  for (std::size_t index = 0; index < vehicles_.size(); ++index) {
    Vehicle& v = vehicles_[index];
    if (v.departed || !Reached(now, v.spec.depart_time_s)) continue;
    v.departed = true;
    v.x_m = v.spec.depart_position_m;
    v.v_mps = v.spec.depart_speed_mps;
    v.a_mps2 = 0.0;
    next.departed.push_back(v.spec.id);
    active_.push_back(index);
  }
}

VehicleState FakeSimulation::StateOf(const Vehicle& v) const {
  VehicleState s;
  s.id = v.spec.id;
  s.route_id = v.spec.route_id;
  s.speed_mps = v.v_mps;
  s.accel_mps2 = v.a_mps2;
  s.length_m = v.spec.length_m;
  s.on_road = !v.teleporting;
  if (v.teleporting) {
    s.lane_position_m = -1073741824.0;  // SUMO's INVALID_DOUBLE_VALUE.
  } else {
    double start = 0.0;
    for (const PathSegment& segment : v.route.segments()) {
      if (v.x_m < start + segment.length_m || &segment == &v.route.segments().back()) {
        s.road_id = segment.edge_id;
        s.lane_position_m = v.x_m - start;
        const auto origin = network_.origins_m.find(segment.edge_id);
        const auto [x0, y0] =
            origin == network_.origins_m.end() ? std::pair{0.0, 0.0} : origin->second;
        constexpr double kRadians = 0.017453292519943295;  // pi / 180
        s.x_m = x0 + s.lane_position_m * std::cos(segment.start_heading_deg * kRadians);
        s.y_m = y0 + s.lane_position_m * std::sin(segment.start_heading_deg * kRadians);
        break;
      }
      start += segment.length_m;
    }
  }
  return s;
}

CommandStatus FakeSimulation::Record(const std::string& id, Command::Kind kind, double value,
                                     Vehicle** vehicle) {
  Command command{current_.time_s, id, kind, value, CommandStatus::kOk};
  *vehicle = nullptr;
  if (!running_) {
    command.status = CommandStatus::kNotRunning;
  } else {
    for (Vehicle& v : vehicles_) {
      if (v.spec.id == id && v.departed && !v.gone) *vehicle = &v;
    }
    if (*vehicle == nullptr) {
      command.status = CommandStatus::kVanished;
      ++counters_.vanished_commands;
    }
  }
  commands_.push_back(command);
  return command.status;
}

CommandStatus FakeSimulation::SetSpeedMode(const std::string& id, int mode) {
  Vehicle* v = nullptr;
  const CommandStatus status = Record(id, Command::Kind::kSpeedMode, mode, &v);
  if (v != nullptr) v->speed_mode = mode;
  return status;
}

CommandStatus FakeSimulation::SetSpeed(const std::string& id, double speed_mps) {
  if (!std::isfinite(speed_mps) || speed_mps < 0.0) return CommandStatus::kInvalidArgument;
  Vehicle* v = nullptr;
  const CommandStatus status = Record(id, Command::Kind::kSpeed, speed_mps, &v);
  if (v != nullptr) v->commanded_mps = speed_mps;
  return status;
}

CommandStatus FakeSimulation::ReleaseSpeed(const std::string& id) {
  Vehicle* v = nullptr;
  const CommandStatus status = Record(id, Command::Kind::kReleaseSpeed, -1.0, &v);
  if (v != nullptr) v->commanded_mps.reset();
  return status;
}

CommandStatus FakeSimulation::SetColor(const std::string& id, Color /*color*/) {
  Vehicle* v = nullptr;
  return Record(id, Command::Kind::kColor, 0.0, &v);
}

CommandStatus FakeSimulation::Remove(const std::string& id) {
  Vehicle* v = nullptr;
  const CommandStatus status = Record(id, Command::Kind::kRemove, 0.0, &v);
  if (v != nullptr) {
    v->gone = true;
    const std::size_t index = static_cast<std::size_t>(v - vehicles_.data());
    active_.erase(std::remove(active_.begin(), active_.end(), index), active_.end());
    removed_.push_back(id);
  }
  return status;
}

Status FakeSimulation::Close() {
  running_ = false;
  last_error_ = {StatusCode::kClosed, "the simulation was closed"};
  return {};
}

}  // namespace mergemu::sumo
