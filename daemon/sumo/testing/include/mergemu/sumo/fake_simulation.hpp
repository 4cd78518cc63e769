// A scriptable stand-in for SUMO behind the same boundary, for unit tests of the logic above it.
//
// The world is a double integrator on each vehicle's route (edges joined by optional junction
// internal segments). Per step of length dt, a vehicle with a commanded speed u (SetSpeed, held
// until ReleaseSpeed, as in SUMO) moves by the ballistic update
//
//   v' = u,   a = (v' - v) / dt,   x' = x + (v + v') dt / 2,
//
// so a command SetSpeed(v + a dt) is realised exactly; without a command the vehicle keeps its
// free acceleration (0 by default), speed floored at 0. Every lane is lane 0 of its edge. A vehicle
// whose front passes the end of its route arrives. Tests script departures, vanishing (gone without
// an arrival, as when another TraCI client removes it), teleports, a lost connection and an end
// time.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mergemu/sumo/road_path.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::sumo {

struct FakeNetwork {
  std::vector<PathSegment> edges;  // Normal edges: lengths, lane counts and headings.
  struct Via {
    std::string from;
    std::string to;
    PathSegment internal;  // The junction's internal lane between `from` and `to`.
  };
  std::vector<Via> vias;  // A pair of edges without one is joined directly.
  // Where an edge (or internal segment) starts in network coordinates (m); (0, 0) when absent.
  // Each is a straight lane along its start_heading_deg: a vehicle at lane position s is at
  // origin + s (cos h, sin h).
  std::map<std::string, std::pair<double, double>> origins_m;
};

struct FakeVehicleSpec {
  std::string id;
  std::string route_id;
  std::vector<std::string> edges;
  double depart_time_s{0.0};      // Enters in the first step reaching this time.
  double depart_position_m{0.0};  // Front bumper on the first edge.
  double depart_speed_mps{0.0};
  double length_m{5.0};
  double free_accel_mps2{0.0};  // Its acceleration while no speed is commanded.
};

class FakeSimulation final : public Simulation {
 public:
  // What the fake received, in order, for tests to inspect.
  struct Command {
    enum class Kind { kSpeedMode, kSpeed, kReleaseSpeed, kColor, kRemove };
    double time_s{0.0};
    std::string id;
    Kind kind{Kind::kSpeed};
    double value{0.0};  // The speed, or the speed mode.
    CommandStatus status{CommandStatus::kOk};
  };

  FakeSimulation(FakeNetwork network, double step_length_s, double start_time_s = 0.0);

  // kInvalidArgument when the id repeats, the route is empty, unknown or not connected by the
  // network, or a number is out of range.
  [[nodiscard]] Status AddVehicle(const FakeVehicleSpec& spec);
  // The vehicle disappears during the first step reaching time_s, reported as vanished then.
  void ScheduleVanish(const std::string& id, double time_s);
  // The vehicle leaves the road during the first step reaching start_s and comes back at the same
  // route position in the first step reaching end_s, as SUMO reports a teleport.
  void ScheduleTeleport(const std::string& id, double start_s, double end_s);
  // Step() fails with kConnectionLost once the clock would reach time_s.
  void ScheduleConnectionLoss(double time_s);
  // Step() fails with kSimulationEnded once the clock would pass time_s.
  void SetEndTime(double time_s);

  [[nodiscard]] const std::vector<Command>& commands() const { return commands_; }
  // The last speed mode set for the vehicle (SUMO's default 31 when none was).
  [[nodiscard]] int SpeedModeOf(const std::string& id) const;

  [[nodiscard]] Backend backend() const override { return Backend::kFake; }
  [[nodiscard]] std::string Version() const override { return "fake"; }
  [[nodiscard]] double StepLength() const override { return step_length_s_; }
  [[nodiscard]] Status Step() override;
  [[nodiscard]] const StepData& Current() const override { return current_; }
  [[nodiscard]] const Counters& counters() const override { return counters_; }
  [[nodiscard]] Status DescribeRoute(const std::vector<std::string>& edge_ids,
                                     std::vector<PathSegment>* segments) override;
  [[nodiscard]] CommandStatus SetSpeedMode(const std::string& id, int mode) override;
  [[nodiscard]] CommandStatus SetSpeed(const std::string& id, double speed_mps) override;
  [[nodiscard]] CommandStatus ReleaseSpeed(const std::string& id) override;
  [[nodiscard]] CommandStatus SetColor(const std::string& id, Color color) override;
  [[nodiscard]] CommandStatus Remove(const std::string& id) override;
  Status Close() override;

 private:
  struct Vehicle {
    FakeVehicleSpec spec;
    RoadPath route;
    bool departed{false};
    bool gone{false};
    double x_m{0.0};  // Along the route.
    double v_mps{0.0};
    double a_mps2{0.0};
    std::optional<double> commanded_mps;
    int speed_mode{kSpeedModeDefault};
    std::optional<double> vanish_at_s;
    std::optional<double> teleport_start_s;
    std::optional<double> teleport_end_s;
    bool teleporting{false};
  };

  [[nodiscard]] double TimeAt(long step) const { return start_time_s_ + step * step_length_s_; }
  [[nodiscard]] bool Reached(double now_s, double time_s) const;
  CommandStatus Record(const std::string& id, Command::Kind kind, double value, Vehicle** vehicle);
  // Step()'s parts: the active vehicles moved by dt (vanished, arrived and teleport events into
  // `next`), the vehicles due at `now` inserted, and one vehicle's state as SUMO reports it.
  void AdvanceActive(double now, double dt, StepData& next);
  void DepartDue(double now, StepData& next);
  [[nodiscard]] VehicleState StateOf(const Vehicle& v) const;

  FakeNetwork network_;
  std::map<std::string, PathSegment> edges_;  // Normal edges and internal segments by id.
  double step_length_s_;
  double start_time_s_;
  long step_{0};
  bool running_{true};
  Status last_error_;
  std::optional<double> lose_at_s_;
  std::optional<double> end_at_s_;
  std::vector<Vehicle> vehicles_;     // In the order added.
  std::vector<std::size_t> active_;   // Indices into vehicles_ of those on the network, in
                                      // departure order.
  std::vector<std::string> removed_;  // Removed by command, reported vanished next step.
  std::vector<Command> commands_;
  StepData current_;
  Counters counters_;
};

}  // namespace mergemu::sumo
