// The libtraci backend: a `sumo` process over a TraCI socket. Every read of a step comes in the
// answer to the step command itself through subscriptions (one round trip a step); each command
// is one round trip (TraCI 1.15 has no batching). The only file besides backend_common.hpp
// that sees libtraci's headers.
#include <libsumo/libtraci.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

#include "backend_common.hpp"
#include "backends.hpp"
#include "process.hpp"
#include "traci_handshake.hpp"
#include "traci_socket.hpp"

namespace mergemu::sumo::detail {
namespace {

struct TraciApi {
  using Simulation = libtraci::Simulation;
  using Vehicle = libtraci::Vehicle;
  using Lane = libtraci::Lane;
  using Edge = libtraci::Edge;
};

const std::vector<int> kSimulationVariables{libsumo::VAR_TIME,
                                            libsumo::VAR_DEPARTED_VEHICLES_IDS,
                                            libsumo::VAR_ARRIVED_VEHICLES_IDS,
                                            libsumo::VAR_TELEPORT_STARTING_VEHICLES_IDS,
                                            libsumo::VAR_TELEPORT_ENDING_VEHICLES_IDS,
                                            libsumo::VAR_COLLIDING_VEHICLES_IDS,
                                            libsumo::VAR_MIN_EXPECTED_VEHICLES};

const std::vector<int> kVehicleVariables{
    libsumo::VAR_ROAD_ID,      libsumo::VAR_LANEPOSITION, libsumo::VAR_SPEED,
    libsumo::VAR_ACCELERATION, libsumo::VAR_LENGTH,       libsumo::VAR_ROUTE_ID,
    libsumo::VAR_LANE_INDEX,   libsumo::VAR_POSITION,     libsumo::VAR_TIMELOSS};

double DoubleOf(const libsumo::TraCIResults& r, int variable) {
  const auto it = r.find(variable);
  if (it == r.end()) return libsumo::INVALID_DOUBLE_VALUE;
  const auto* value = dynamic_cast<const libsumo::TraCIDouble*>(it->second.get());
  return value != nullptr ? value->value : libsumo::INVALID_DOUBLE_VALUE;
}

int IntOf(const libsumo::TraCIResults& r, int variable) {
  const auto it = r.find(variable);
  if (it == r.end()) return 0;
  const auto* value = dynamic_cast<const libsumo::TraCIInt*>(it->second.get());
  return value != nullptr ? value->value : 0;
}

std::string StringOf(const libsumo::TraCIResults& r, int variable) {
  const auto it = r.find(variable);
  if (it == r.end()) return "";
  const auto* value = dynamic_cast<const libsumo::TraCIString*>(it->second.get());
  return value != nullptr ? value->value : "";
}

void PositionOf(const libsumo::TraCIResults& r, int variable, double* x, double* y) {
  const auto it = r.find(variable);
  if (it == r.end()) return;
  const auto* value = dynamic_cast<const libsumo::TraCIPosition*>(it->second.get());
  if (value == nullptr) return;
  *x = value->x;
  *y = value->y;
}

void ListOf(const libsumo::TraCIResults& r, int variable, std::vector<std::string>* out) {
  const auto it = r.find(variable);
  if (it == r.end()) return;
  const auto* value = dynamic_cast<const libsumo::TraCIStringList*>(it->second.get());
  if (value != nullptr) *out = value->value;
}

// libtraci writes to its socket with send() and no MSG_NOSIGNAL: a write after sumo died (or to
// a refused connection it closes) raises SIGPIPE, whose default action ends this process before
// any FatalTraCIError can be reported. The process ignores it from the first libtraci use on,
// unless someone installed a handler of their own.
void IgnoreSigpipe() {
  struct sigaction current {};
  if (::sigaction(SIGPIPE, nullptr, &current) == 0 && current.sa_handler == SIG_DFL) {
    ::signal(SIGPIPE, SIG_IGN);
  }
}

class LibtraciSimulation final : public BackendBase<TraciApi> {
 public:
  ~LibtraciSimulation() override { Close(); }

  [[nodiscard]] Backend backend() const override { return Backend::kLibtraci; }

  // Launch: a sumo child on a free port, then the connection.
  Status Start(const LaunchOptions& options) {
    binary_ = LaunchedBinary(options);
    child_ = std::make_unique<ChildProcess>();
    int port = 0;
    std::string output;
    if (Status s = StartSumoChild(options, child_.get(), &port, &output, &log_); !s.Ok()) {
      return s;
    }
    Status status = Connect("localhost", port, options.client_order, 0, 0.0);
    if (!status.Ok()) {
      child_->WaitOrKill(1.0);
      status.message += ": " + Tail(output, 3);
    }
    return status;
  }

  Status Connect(const std::string& host, int port, int order, int retries, double interval_s) {
    label_ = "mergemu-" + host + ":" + std::to_string(port);
    std::string error;
    for (int attempt = 0; attempt <= retries; ++attempt) {
      try {
        // numRetries 0: this loop retries, at the configured interval and without printing.
        libtraci::Simulation::init(port, 0, host, label_);
        connected_ = true;
        error.clear();
        break;
      } catch (const std::exception& e) {
        error = connect_error_ = e.what();
      }
      if (attempt < retries) {
        std::this_thread::sleep_for(std::chrono::duration<double>(interval_s));
      }
    }
    if (!error.empty()) {
      return {StatusCode::kLaunchFailed,
              "cannot connect to sumo at " + host + ":" + std::to_string(port) + ": " + error};
    }
    try {
      libtraci::Simulation::setOrder(order);
      libtraci::Simulation::subscribe(kSimulationVariables);
      version_ = libtraci::Simulation::getVersion().second;
      step_length_s_ = libtraci::Simulation::getDeltaT();
      end_time_s_ = libtraci::Simulation::getEndTime();
      ResetLists(libtraci::Simulation::getTime());
    } catch (const std::exception& e) {
      CloseConnection();
      connect_error_ = e.what();
      return {StatusCode::kLaunchFailed, std::string("TraCI handshake: ") + e.what()};
    }
    running_ = true;
    return {};
  }

  [[nodiscard]] Status Step() override {
    if (!running_ || EndReached()) return NotRunning();
    Activate();
    bool broken_answer = false;
    try {
      libtraci::Simulation::step();
    } catch (const libsumo::TraCIException&) {
      // SUMO 1.15 keeps subscriptions of a vehicle that another client removed and answers them
      // with an error; libtraci then stops reading the answer halfway. The step itself was done.
      broken_answer = true;
    } catch (const std::exception& e) {
      return Fail(e.what());
    }
    try {
      if (broken_answer) {
        ++counters_.recovered_steps;
        ReadWithGetters();
      } else {
        ReadSubscriptions();
      }
    } catch (const std::exception& e) {
      return Fail(e.what());
    }
    ++counters_.steps;
    return {};
  }

  // libtraci's own message of the last failed Connect.
  [[nodiscard]] const std::string& connect_error() const { return connect_error_; }

  Status Close() override {
    if (connected_) {
      try {
        Activate();
      } catch (const std::exception&) {
        // The connection is gone already; closing below is then a no-op.
      }
      CloseConnection();
    }
    running_ = false;
    if (child_) child_->WaitOrKill(5.0);
    last_error_ = {StatusCode::kClosed, "the simulation was closed"};
    return {};
  }

 private:
  void Activate() override {
    try {
      if (libtraci::Simulation::getLabel() == label_) return;
    } catch (const std::exception&) {
      // No active connection: switching below says whether ours is still there.
    }
    libtraci::Simulation::switchConnection(label_);
  }

  void OnDeparted(const std::string& id) override {
    libtraci::Vehicle::subscribe(id, kVehicleVariables);
  }

  void Unsubscribe(const std::string& id) override {
    try {
      libtraci::Vehicle::unsubscribe(id);
    } catch (const std::exception&) {
      // Already unknown to SUMO: nothing left to unsubscribe.
    }
  }

  void CloseConnection() {
    try {
      libtraci::Simulation::close();
    } catch (const std::exception&) {
      // The socket is already gone; the child is reaped below.
    }
    EndFramingCheck();  // Its descriptor is closed and may be reused.
    connected_ = false;
  }

  Status Lost(const std::string& what) override {
    if (child_) {
      const std::string how = child_->WaitOrKill(2.0);
      if (child_->ExitedCleanly()) {
        return {StatusCode::kSimulationEnded, binary_ + " " + how + " (" + what + ")"};
      }
      return {StatusCode::kConnectionLost, binary_ + " " + how + ": " + what};
    }
    return {StatusCode::kConnectionLost, what};
  }

  Status Fail(const std::string& what) {
    running_ = false;
    // A framing fault of an attached peer says more than libtraci's "recv: Protocol error".
    const std::string fault = FramingFault();
    last_error_ = Lost(fault.empty() ? what : fault);
    return last_error_;
  }

  Status NotRunning() const {
    return last_error_.Ok() ? Status{StatusCode::kClosed, "the simulation is not running"}
                            : last_error_;
  }

  void ReadSubscriptions() {
    const libsumo::TraCIResults sim = libtraci::Simulation::getSubscriptionResults("");
    ResetLists(DoubleOf(sim, libsumo::VAR_TIME));
    ListOf(sim, libsumo::VAR_DEPARTED_VEHICLES_IDS, &current_.departed);
    ListOf(sim, libsumo::VAR_ARRIVED_VEHICLES_IDS, &current_.arrived);
    ListOf(sim, libsumo::VAR_TELEPORT_STARTING_VEHICLES_IDS, &current_.teleport_started);
    ListOf(sim, libsumo::VAR_TELEPORT_ENDING_VEHICLES_IDS, &current_.teleport_ended);
    ListOf(sim, libsumo::VAR_COLLIDING_VEHICLES_IDS, &current_.collided);
    current_.expected_vehicles = IntOf(sim, libsumo::VAR_MIN_EXPECTED_VEHICLES);
    for (const std::string& id : current_.arrived) DropKnown(id);
    for (const std::string& id : current_.departed) {
      if (ArrivedNow(id)) continue;  // In and out within one step: nothing to read.
      try {
        // The answer to subscribe already carries this step's values.
        libtraci::Vehicle::subscribe(id, kVehicleVariables);
        AddKnown(id, Static{});
      } catch (const libsumo::TraCIException&) {
        Vanish(id);
      }
    }
    const libsumo::SubscriptionResults all = libtraci::Vehicle::getAllSubscriptionResults();
    current_.vehicles.reserve(known_.size());
    for (std::size_t k = 0; k < known_.size();) {
      const std::string& id = known_[k];
      const auto it = all.find(id);
      if (it == all.end() || it->second.empty()) {
        // Not arrived, yet not answered: removed (by another client, or by Remove()).
        const std::string gone = id;
        Vanish(gone);
        Unsubscribe(gone);
        DropKnown(gone);
        continue;
      }
      const libsumo::TraCIResults& r = it->second;
      VehicleState s;
      s.id = id;
      s.route_id = StringOf(r, libsumo::VAR_ROUTE_ID);
      s.road_id = StringOf(r, libsumo::VAR_ROAD_ID);
      s.lane_index = IntOf(r, libsumo::VAR_LANE_INDEX);
      s.lane_position_m = DoubleOf(r, libsumo::VAR_LANEPOSITION);
      PositionOf(r, libsumo::VAR_POSITION, &s.x_m, &s.y_m);
      s.speed_mps = DoubleOf(r, libsumo::VAR_SPEED);
      s.accel_mps2 = DoubleOf(r, libsumo::VAR_ACCELERATION);
      s.time_loss_s = DoubleOf(r, libsumo::VAR_TIMELOSS);
      if (!IsDefined(s.time_loss_s)) s.time_loss_s = std::numeric_limits<double>::quiet_NaN();
      s.length_m = DoubleOf(r, libsumo::VAR_LENGTH);
      s.on_road = !s.road_id.empty() && IsDefined(s.lane_position_m);
      current_.vehicles.push_back(std::move(s));
      ++k;
    }
  }

  std::string label_;
  std::string binary_{"sumo"};  // The program launched, as found on PATH (for messages).
  std::unique_ptr<ChildProcess> child_;
  UnnamedFile log_;  // sumo's output when the launch names no log file.
  std::string connect_error_;
};

}  // namespace

OpenResult LaunchLibtraci(const LaunchOptions& options) {
  IgnoreSigpipe();
  auto simulation = std::make_unique<LibtraciSimulation>();
  Status status = simulation->Start(options);
  if (!status.Ok()) return {std::move(status), nullptr};
  return {{}, std::move(simulation)};
}

// Connects with retries, checks the peer (traci_handshake.hpp), then lets libtraci take over the
// checked connection. Every wait is bounded and polls `stop`.
OpenResult AttachLibtraci(const AttachOptions& options, const StopRequested& stop) {
  IgnoreSigpipe();
  const std::string peer = options.host + ":" + std::to_string(options.port);
  const Status stopped{StatusCode::kClosed, "stopped while attaching to sumo at " + peer};
  TraciSocket socket;
  Status status = ConnectWithRetries(socket, options, stop);
  if (!status.Ok()) return {std::move(status), nullptr};
  traci::VersionAnswer version;
  status = CheckTraciPeer(socket, options.handshake_timeout_s, stop, &version);
  if (status.code == StatusCode::kClosed) return {stopped, nullptr};
  if (!status.Ok()) return {std::move(status), nullptr};
  auto simulation = std::make_unique<LibtraciSimulation>();
  SocketHandover handover(socket.Release(), options.port, peer);
  status = simulation->Connect(options.host, options.port, options.client_order, 0, 0.0);
  if (!status.Ok() && handover.taken()) {
    // The peer passed the version check, then answered libtraci with what TraCI does not allow
    // (FramingFault) or with answers libtraci could not use: not SUMO either.
    const std::string fault = FramingFault();
    status = {StatusCode::kConnectionLost,
              !fault.empty()
                  ? fault
                  : peer + " answered the version request like SUMO, then libtraci's " +
                        "first requests malformed (" + simulation->connect_error() + "): not SUMO"};
  }
  if (!status.Ok()) EndFramingCheck();  // Nothing talks on that descriptor any more.
  if (status.Ok() && !handover.taken()) {
    (void)simulation->Close();
    status = {StatusCode::kLaunchFailed, "libtraci did not take the checked connection to " + peer};
  }
  if (!status.Ok()) return {std::move(status), nullptr};
  return {{}, std::move(simulation)};
}

}  // namespace mergemu::sumo::detail
