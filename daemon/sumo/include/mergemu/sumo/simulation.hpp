// The one boundary between the co-simulation and SUMO (no libsumo or libtraci header here).
//
// Each step the caller calls Step(), reads Current() (the state after that step's move: SUMO's
// lane position is the front bumper, accel is the acceleration realised over the step just
// done), and sends its commands for the next move. Current().time_s is the time SUMO's own
// outputs (FCD, tripinfo) stamp that state with, which is one step before TraCI's getTime()
// after the step (SUMO advances its clock at the end of a step). An acceleration a is commanded as
// SetSpeed(id, v + a dt) under speed mode 32 (all checks off) and the ballistic update, which
// SUMO 1.15 realises exactly; its setAcceleration realises a d / (d + dt) (docs/sumo.md,
// SUMO issue 7361), so this boundary does not offer it.
//
// Errors: a vehicle that is gone (SUMO's TraCIException "not known") is a per-vehicle value,
// CommandStatus::kVanished, counted in Counters; a lost connection or a dead SUMO
// (FatalTraCIError) is a Status the caller can stop on in order. No method throws.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "mergemu/sumo/options.hpp"
#include "mergemu/sumo/road_path.hpp"

namespace mergemu::sumo {

// Speed mode 32: bits 0-4 off (no safe-speed, acceleration, deceleration, right-of-way or red
// light checks); bit 5 set, whose meaning is inverted ("do not disregard right of way within
// intersections" off). SUMO never intervenes: safety is the controller's.
inline constexpr int kSpeedModeAllChecksOff = 32;
// SUMO's default speed mode: every check on.
inline constexpr int kSpeedModeDefault = 31;

enum class StatusCode {
  kOk,
  kInvalidArgument,  // Options or arguments unusable; nothing was sent.
  kLaunchFailed,     // sumo could not be started, attached to, or loaded the scenario.
  kSimulationEnded,  // SUMO reached its end time or closed the connection after exiting 0.
  kConnectionLost,   // The socket or the SUMO process died (FatalTraCIError).
  kClosed,           // Close() was called; the simulation takes no more calls.
};

[[nodiscard]] const char* ToString(StatusCode code);

struct Status {
  StatusCode code{StatusCode::kOk};
  std::string message;
  [[nodiscard]] bool Ok() const { return code == StatusCode::kOk; }
};

enum class CommandStatus {
  kOk,
  kVanished,         // The vehicle is not known to SUMO (any more); skip it this step.
  kInvalidArgument,  // A non-finite or negative speed, or an unknown colour: not sent.
  kNotRunning,       // The connection is lost or closed; see Step()'s status.
};

[[nodiscard]] const char* ToString(CommandStatus status);

// One vehicle after the step's move.
struct VehicleState {
  std::string id;
  std::string route_id;
  std::string road_id;          // Edge id; ":<node>_<k>" on a junction's internal lane.
  int lane_index{0};            // Its lane is road_id + "_" + lane_index.
  double lane_position_m{0.0};  // Front bumper from the start of its lane.
  double x_m{0.0};              // Front bumper in the network's coordinates.
  double y_m{0.0};
  double speed_mps{0.0};
  double accel_mps2{0.0};  // Realised over the step just done.
  // SUMO's time loss since departure (TraCI's timeLoss, the value tripinfo writes at arrival), s;
  // NaN where the backend has none.
  double time_loss_s{std::numeric_limits<double>::quiet_NaN()};
  double length_m{0.0};
  bool on_road{true};  // False while teleporting: road_id empty, position invalid.
};

// The state after one step. Vehicles are in departure order.
struct StepData {
  double time_s{0.0};  // SUMO's time stamp of this state (FCD's), TraCI's getTime() - dt.
  std::vector<VehicleState> vehicles;
  std::vector<std::string> departed;          // Entered in this step (already in `vehicles`).
  std::vector<std::string> arrived;           // Left the network in this step (at its route's
                                              // end, or teleported beyond it).
  std::vector<std::string> vanished;          // Gone without an arrival (removed, by Remove()
                                              // or by another TraCI client).
  std::vector<std::string> teleport_started;  // As SUMO reports them, ids only.
  std::vector<std::string> teleport_ended;
  std::vector<std::string> collided;  // Vehicles in a collision in this step.
  // traci-batched: the commands sent with this step that SUMO refused for another reason than a
  // vanished vehicle, one "setSpeed(id): SUMO's message" each (counted in refused_commands).
  std::vector<std::string> command_errors;
  int expected_vehicles{0};  // Running plus still to be inserted (SUMO's min expected number).
};

// Running totals since the start.
struct Counters {
  std::int64_t steps{0};
  std::int64_t vanished_vehicles{0};  // Vehicles reported in StepData::vanished.
  std::int64_t vanished_commands{0};  // Commands answered kVanished (skipped).
  std::int64_t recovered_steps{0};    // Steps whose subscription answer had to be re-read.
  // traci-batched: commands answered with an error (other than an unknown vehicle) after the step
  // they were sent with; each is also a line in that step's StepData::command_errors.
  std::int64_t refused_commands{0};
};

struct Color {
  std::uint8_t r{255};
  std::uint8_t g{255};
  std::uint8_t b{255};
  std::uint8_t a{255};
};

class Simulation {
 public:
  virtual ~Simulation() = default;
  Simulation() = default;
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  [[nodiscard]] virtual Backend backend() const = 0;
  // SUMO's version string ("SUMO 1.15.0"); for run metadata.
  [[nodiscard]] virtual std::string Version() const = 0;
  [[nodiscard]] virtual double StepLength() const = 0;

  // Advances one step and refreshes Current(). On kSimulationEnded or kConnectionLost,
  // Current() keeps the last good step, later Step() calls return the same status and commands
  // return kNotRunning; Close() still ends SUMO.
  [[nodiscard]] virtual Status Step() = 0;
  [[nodiscard]] virtual const StepData& Current() const = 0;
  [[nodiscard]] virtual const Counters& counters() const = 0;

  // Static lengths along a chain of consecutive edges, with the junction internal lanes between
  // them, for RoadPath; with each edge's lane count and headings (PathSegment). kInvalidArgument
  // when an edge is unknown or two are not connected.
  [[nodiscard]] virtual Status DescribeRoute(const std::vector<std::string>& edge_ids,
                                             std::vector<PathSegment>* segments) = 0;

  [[nodiscard]] virtual CommandStatus SetSpeedMode(const std::string& id, int mode) = 0;
  // The speed the vehicle will have after the next step (>= 0, finite).
  [[nodiscard]] virtual CommandStatus SetSpeed(const std::string& id, double speed_mps) = 0;
  // Gives the speed back to SUMO's car-following model (TraCI setSpeed(id, -1)).
  [[nodiscard]] virtual CommandStatus ReleaseSpeed(const std::string& id) = 0;
  [[nodiscard]] virtual CommandStatus SetColor(const std::string& id, Color color) = 0;
  // Takes a vehicle out of the simulation at once (it is reported as vanished next step).
  [[nodiscard]] virtual CommandStatus Remove(const std::string& id) = 0;

  // Ends the simulation (closes SUMO or the connection; waits for a launched sumo to exit).
  // Safe to call twice and after a lost connection.
  virtual Status Close() = 0;
};

// The speed to command so that the ballistic update realises `accel_mps2` over the next step:
// v + a dt. The caller checks it against [0, v_max] before sending it.
[[nodiscard]] inline double SpeedForAcceleration(double speed_mps, double accel_mps2,
                                                 double step_length_s) {
  return speed_mps + accel_mps2 * step_length_s;
}

struct OpenResult {
  Status status;
  std::unique_ptr<Simulation> simulation;  // Null unless status.Ok().
};

// Launches a headless `sumo` (libtraci: a child process on a free local port, then setOrder)
// or loads the scenario in this process (libsumo). libsumo allows one simulation per process.
[[nodiscard]] OpenResult Launch(Backend backend, const LaunchOptions& options);

// Joins a running `sumo` on host:port over TraCI and calls setOrder (options.backend: libtraci or
// traci-batched). Before the backend uses the connection, a bounded handshake of its own (connect
// and a getVersion answer parsed strictly, each wait within options.handshake_timeout_s) checks
// that the peer is SUMO: a peer that is not (an HTTP server, a silent socket, a malformed answer)
// gives kConnectionLost and one sentence saying what was found. `stop_requested` is polled at least
// every 100 ms while connecting, waiting for the answer and between the retries; once it returns
// true the attach ends with kClosed.
[[nodiscard]] OpenResult Attach(const AttachOptions& options,
                                const std::function<bool()>& stop_requested = {});

}  // namespace mergemu::sumo
