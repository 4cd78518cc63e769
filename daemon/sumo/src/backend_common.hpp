// What the libtraci and the libsumo backends share, written once as a template over the API
// namespace. Included only by libtraci_simulation.cpp and libsumo_simulation.cpp, each after its
// own SUMO header: libtraci.h defines LIBTRACI and then includes libsumo.h, whose #pragma once
// makes the two flavours impossible in one translation unit.
#pragma once

#ifndef LIBSUMO_NAMESPACE
#error "include <libsumo/libtraci.h> or <libsumo/libsumo.h> before backend_common.hpp"
#endif

#include <cmath>
#include <string>
#include <unordered_map>
#include <vector>

#include "mergemu/sumo/simulation.hpp"

namespace mergemu::sumo::detail {

// SUMO's placeholder for an undefined double (a teleporting vehicle's lane position).
inline bool IsDefined(double value) {
  return std::isfinite(value) && value > libsumo::INVALID_DOUBLE_VALUE / 2.0;
}

// Degrees counter-clockwise from the x axis of the piece of `shape` from point `from` to `to`
// (0 for a shape of fewer than two points).
inline double Heading(const libsumo::TraCIPositionVector& shape, std::size_t from, std::size_t to) {
  const std::vector<libsumo::TraCIPosition>& p = shape.value;
  if (p.size() < 2 || from >= p.size() || to >= p.size()) return 0.0;
  constexpr double kDegrees = 57.29577951308232;  // 180 / pi
  return std::atan2(p[to].y - p[from].y, p[to].x - p[from].x) * kDegrees;
}

// Api names one flavour: struct { using Simulation = ns::Simulation; using Vehicle = ...; }.
template <class Api>
class BackendBase : public Simulation {
 public:
  [[nodiscard]] std::string Version() const override { return version_; }
  [[nodiscard]] double StepLength() const override { return step_length_s_; }
  [[nodiscard]] const StepData& Current() const override { return current_; }
  [[nodiscard]] const Counters& counters() const override { return counters_; }

  [[nodiscard]] Status DescribeRoute(const std::vector<std::string>& edge_ids,
                                     std::vector<PathSegment>* segments) override {
    segments->clear();
    if (!running_) return {StatusCode::kClosed, "DescribeRoute: the simulation is not running"};
    Activate();
    try {
      for (std::size_t k = 0; k < edge_ids.size(); ++k) {
        const std::string& edge = edge_ids[k];
        const int lanes = Api::Edge::getLaneNumber(edge);
        segments->push_back(Segment(edge, edge + "_0", false, lanes));
        if (k + 1 == edge_ids.size()) break;
        const std::string& next = edge_ids[k + 1];
        // The first lane of `edge` with a link into `next` gives the junction's internal lanes.
        std::string via;
        bool connected = false;
        for (int lane = 0; lane < lanes && !connected; ++lane) {
          for (const libsumo::TraCIConnection& link :
               Api::Lane::getLinks(edge + "_" + std::to_string(lane))) {
            if (Api::Lane::getEdgeID(link.approachedLane) == next) {
              via = link.approachedInternal;
              connected = true;
              break;
            }
          }
        }
        if (!connected) {
          return {StatusCode::kInvalidArgument, "edges[" + std::to_string(k + 1) + "] = \"" + next +
                                                    "\": expected an edge reached from \"" + edge +
                                                    "\""};
        }
        // A junction may chain internal lanes (an internal junction halfway across).
        for (int guard = 0; !via.empty() && via.front() == ':' && guard < 16; ++guard) {
          segments->push_back(Segment(Api::Lane::getEdgeID(via), via, true, 1));
          const std::vector<libsumo::TraCIConnection> links = Api::Lane::getLinks(via);
          if (links.empty()) break;
          via = !links.front().approachedInternal.empty() ? links.front().approachedInternal
                                                          : links.front().approachedLane;
        }
      }
    } catch (const libsumo::TraCIException& e) {
      segments->clear();
      return {StatusCode::kInvalidArgument, std::string("DescribeRoute: ") + e.what()};
    } catch (const std::exception& e) {
      segments->clear();
      return Lost(std::string("DescribeRoute: ") + e.what());
    }
    return {};
  }

  [[nodiscard]] CommandStatus SetSpeedMode(const std::string& id, int mode) override {
    return Command([&] { Api::Vehicle::setSpeedMode(id, mode); });
  }

  [[nodiscard]] CommandStatus SetSpeed(const std::string& id, double speed_mps) override {
    // A negative speed would hand control back to SUMO, a NaN would travel into the step.
    if (!std::isfinite(speed_mps) || speed_mps < 0.0) return CommandStatus::kInvalidArgument;
    return Command([&] { Api::Vehicle::setSpeed(id, speed_mps); });
  }

  [[nodiscard]] CommandStatus ReleaseSpeed(const std::string& id) override {
    return Command([&] { Api::Vehicle::setSpeed(id, -1.0); });
  }

  [[nodiscard]] CommandStatus SetColor(const std::string& id, Color color) override {
    return Command([&] {
      Api::Vehicle::setColor(id, libsumo::TraCIColor(color.r, color.g, color.b, color.a));
    });
  }

  [[nodiscard]] CommandStatus Remove(const std::string& id) override {
    return Command([&] {
      Unsubscribe(id);
      Api::Vehicle::remove(id, libsumo::REMOVE_VAPORIZED);
    });
  }

 protected:
  // One segment of DescribeRoute, read from the lane `lane` of edge `edge`.
  static PathSegment Segment(const std::string& edge, const std::string& lane, bool internal,
                             int lanes) {
    const libsumo::TraCIPositionVector shape = Api::Lane::getShape(lane);
    const std::size_t n = shape.value.size();
    return {edge,  Api::Lane::getLength(lane), internal,
            lanes, Heading(shape, 0, 1),       n >= 2 ? Heading(shape, n - 2, n - 1) : 0.0};
  }

  // libtraci switches to this instance's connection; libsumo has only one.
  virtual void Activate() {}
  // libtraci drops the vehicle's subscription so SUMO stops answering it with errors.
  virtual void Unsubscribe(const std::string& /*id*/) {}
  // Describes a dead backend: kSimulationEnded when SUMO exited normally.
  virtual Status Lost(const std::string& what) = 0;

  // Called for each departed vehicle before it is read (libtraci subscribes it here).
  virtual void OnDeparted(const std::string& /*id*/) {}

  // One step's state through plain getters: libsumo's every step (in-process calls cost little),
  // and libtraci's fallback when a subscription answer broke off. Throws only what is fatal.
  void ReadWithGetters() {
    using Sim = typename Api::Simulation;
    using Veh = typename Api::Vehicle;
    ResetLists(Sim::getTime());
    current_.departed = Sim::getDepartedIDList();
    current_.arrived = Sim::getArrivedIDList();
    current_.teleport_started = Sim::getStartingTeleportIDList();
    current_.teleport_ended = Sim::getEndingTeleportIDList();
    current_.collided = Sim::getCollidingVehiclesIDList();
    current_.expected_vehicles = Sim::getMinExpectedNumber();
    for (const std::string& id : current_.arrived) DropKnown(id);
    for (const std::string& id : current_.departed) {
      if (ArrivedNow(id)) continue;  // In and out within one step: nothing to read.
      try {
        Static info{Veh::getRouteID(id), Veh::getLength(id)};
        OnDeparted(id);
        AddKnown(id, std::move(info));
      } catch (const libsumo::TraCIException&) {
        Vanish(id);
      }
    }
    current_.vehicles.reserve(known_.size());
    for (std::size_t k = 0; k < known_.size();) {
      const std::string& id = known_[k];
      try {
        VehicleState s;
        s.road_id = Veh::getRoadID(id);
        s.lane_index = Veh::getLaneIndex(id);
        s.lane_position_m = Veh::getLanePosition(id);
        const libsumo::TraCIPosition xy = Veh::getPosition(id);
        s.x_m = xy.x;
        s.y_m = xy.y;
        s.speed_mps = Veh::getSpeed(id);
        s.accel_mps2 = Veh::getAcceleration(id);
        s.time_loss_s = Veh::getTimeLoss(id);
        const Static& info = statics_.at(id);
        s.id = id;
        s.route_id = info.route_id;
        s.length_m = info.length_m;
        s.on_road = !s.road_id.empty() && IsDefined(s.lane_position_m);
        current_.vehicles.push_back(std::move(s));
        ++k;
      } catch (const libsumo::TraCIException&) {
        const std::string gone = id;
        Vanish(gone);
        Unsubscribe(gone);
        DropKnown(gone);  // known_[k] is now the next vehicle.
      }
    }
  }

  template <class F>
  CommandStatus Command(F&& send) {
    if (!running_) return CommandStatus::kNotRunning;
    Activate();
    try {
      send();
      return CommandStatus::kOk;
    } catch (const libsumo::TraCIException&) {
      ++counters_.vanished_commands;
      return CommandStatus::kVanished;
    } catch (const std::exception& e) {
      last_error_ = Lost(e.what());
      running_ = false;
      return CommandStatus::kNotRunning;
    }
  }

  // Known vehicles in departure order, with what does not change while they drive.
  struct Static {
    std::string route_id;
    double length_m{0.0};
  };
  void AddKnown(const std::string& id, Static info) {
    if (statics_.emplace(id, std::move(info)).second) known_.push_back(id);
  }
  void DropKnown(const std::string& id) {
    if (statics_.erase(id) == 0) return;
    for (auto it = known_.begin(); it != known_.end(); ++it) {
      if (*it == id) {
        known_.erase(it);
        break;
      }
    }
  }
  // `clock_s` is SUMO's clock (getTime()), which runs one step ahead of the state it describes.
  void ResetLists(double clock_s) {
    current_.time_s = clock_s - step_length_s_;
    current_.vehicles.clear();
    current_.departed.clear();
    current_.arrived.clear();
    current_.vanished.clear();
    current_.teleport_started.clear();
    current_.teleport_ended.clear();
    current_.collided.clear();
  }
  [[nodiscard]] bool ArrivedNow(const std::string& id) const {
    for (const std::string& a : current_.arrived) {
      if (a == id) return true;
    }
    return false;
  }
  // Marks the vehicle gone without an arrival.
  void Vanish(const std::string& id) {
    current_.vanished.push_back(id);
    ++counters_.vanished_vehicles;
  }

  // Before a step: SUMO keeps stepping past --end while a client drives it, so the end time is
  // enforced here. True (and the simulation stopped for calls) once the next step would pass it.
  bool EndReached() {
    if (end_time_s_ <= 0.0 || current_.time_s + 1.5 * step_length_s_ < end_time_s_) return false;
    running_ = false;
    last_error_ = {StatusCode::kSimulationEnded,
                   "the end time " + std::to_string(end_time_s_) + " s was reached"};
    return true;
  }

  bool running_{false};    // Takes steps and commands.
  bool connected_{false};  // Holds a simulation (or connection) that Close() must end.
  double end_time_s_{-1.0};
  Status last_error_;
  std::string version_;
  double step_length_s_{0.1};
  StepData current_;
  Counters counters_;
  std::vector<std::string> known_;
  std::unordered_map<std::string, Static> statics_;
};

}  // namespace mergemu::sumo::detail
