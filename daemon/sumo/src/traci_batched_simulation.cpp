// The traci-batched backend: a `sumo` child (or a running sumo) spoken to in TraCI over
// Boost.Asio by this file itself, without libtraci. A step's commands (every setSpeed and speed
// mode change, colours, removals) are queued and sent together with the simulationStep in one
// message; SUMO's server dispatches every command of a message before it steps and, with one
// client, returns their answers in front of the step's answer, so a step costs one round trip.
// With several clients (--num-clients) the server sends the answers to commands dispatched in the
// step's message to the next client in the order (processCommandsUntilSimStep in SUMO's
// TraCIServer.cpp), so the commands go as one message and the step as the next (two round trips).
// Reads come from subscriptions, as on libtraci. Every answer is parsed strictly (traci_wire.hpp):
// a malformed one is kConnectionLost with what was found, never an abort.
#include <libsumo/TraCIConstants.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "backends.hpp"
#include "process.hpp"
#include "traci_handshake.hpp"
#include "traci_socket.hpp"
#include "traci_wire.hpp"

namespace mergemu::sumo::detail {
namespace {

namespace t = traci;
// An answer may take this long (a step of a large network); a peer silent for longer is lost.
constexpr double kAnswerTimeoutS = 60.0;
constexpr double kSendTimeoutS = 60.0;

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

bool IsDefined(double value) {
  return std::isfinite(value) && value > libsumo::INVALID_DOUBLE_VALUE / 2.0;
}

// A command queued for the step's message, to match its answer.
struct Queued {
  int command{0};
  std::string vehicle;
  const char* what{""};  // "setSpeed", for messages.
};

// One subscription answer's variables as read: doubles, strings, lists, ints by variable id.
struct Values {
  std::unordered_map<int, double> doubles;
  std::unordered_map<int, std::string> strings;
  std::unordered_map<int, std::vector<std::string>> lists;
  std::unordered_map<int, int> ints;
  std::unordered_map<int, std::pair<double, double>> positions;  // x, y of a 2-D position.
  std::string error;  // The first variable SUMO answered with an error.
};

// Reads one variable of a subscription answer: [var][status][type][value].
bool ReadVariable(t::Reader& in, Values* values) {
  int variable = 0, status = 0, type = 0;
  if (!in.Ubyte(&variable) || !in.Ubyte(&status) || !in.Ubyte(&type)) return false;
  if (status != t::kResultOk) {
    std::string message;
    if (type != libsumo::TYPE_STRING) return in.Fail("an error variable of string type");
    if (!in.String(&message)) return false;
    if (values->error.empty()) values->error = message.empty() ? "error" : message;
    return true;
  }
  switch (type) {
    case libsumo::TYPE_DOUBLE:
      return in.Double(&values->doubles[variable]);
    case libsumo::TYPE_STRING:
      return in.String(&values->strings[variable]);
    case libsumo::TYPE_STRINGLIST:
      return in.StringList(&values->lists[variable]);
    case libsumo::TYPE_INTEGER: {
      std::int32_t v = 0;
      if (!in.Int(&v)) return false;
      values->ints[variable] = v;
      return true;
    }
    case libsumo::POSITION_2D: {
      std::pair<double, double>& xy = values->positions[variable];
      return in.Double(&xy.first) && in.Double(&xy.second);
    }
    default:
      return in.SkipValue(type);
  }
}

// The payload of a subscription answer after its head: [object id][n][n variables].
bool ReadSubscription(t::Reader& in, std::string* object, Values* values) {
  int count = 0;
  if (!in.String(object) || !in.Ubyte(&count)) return false;
  for (int k = 0; k < count; ++k) {
    if (!ReadVariable(in, values)) return false;
  }
  return true;
}

// A lane shape's points as x, y pairs.
using Shape = std::vector<std::pair<double, double>>;

// TYPE_POLYGON: [ubyte n] (or 0 and [int n]) and n points of two doubles.
bool ReadShape(t::Reader& in, Shape* shape) {
  int count = 0;
  std::int32_t n = 0;
  if (!in.Ubyte(&count)) return false;
  if (count == 0 && !in.Int(&n)) return false;
  if (count != 0) n = count;
  if (n < 0 || static_cast<std::size_t>(n) > in.remaining() / 16) {
    return in.Fail("a shape of " + std::to_string(n) + " points");
  }
  shape->resize(static_cast<std::size_t>(n));
  for (auto& [x, y] : *shape) {
    if (!in.Double(&x) || !in.Double(&y)) return false;
  }
  return true;
}

// Degrees counter-clockwise from the x axis of the piece of `shape` from point `from` to `to`
// (0 for a shape of fewer than two points), as backend_common.hpp computes it.
double Heading(const Shape& p, std::size_t from, std::size_t to) {
  if (p.size() < 2 || from >= p.size() || to >= p.size()) return 0.0;
  constexpr double kDegrees = 57.29577951308232;  // 180 / pi
  return std::atan2(p[to].second - p[from].second, p[to].first - p[from].first) * kDegrees;
}

double DoubleOr(const Values& v, int variable, double otherwise) {
  const auto it = v.doubles.find(variable);
  return it == v.doubles.end() ? otherwise : it->second;
}

class TraciBatchedSimulation final : public Simulation {
 public:
  ~TraciBatchedSimulation() override { Close(); }

  [[nodiscard]] Backend backend() const override { return Backend::kTraciBatched; }
  [[nodiscard]] std::string Version() const override { return version_; }
  [[nodiscard]] double StepLength() const override { return step_length_s_; }
  [[nodiscard]] const StepData& Current() const override { return current_; }
  [[nodiscard]] const Counters& counters() const override { return counters_; }

  Status Start(const LaunchOptions& options) {
    binary_ = LaunchedBinary(options);
    child_ = std::make_unique<ChildProcess>();
    int port = 0;
    std::string output;
    if (Status s = StartSumoChild(options, child_.get(), &port, &output, &log_); !s.Ok()) {
      return s;
    }
    num_clients_ = options.num_clients;
    Status status = socket_.Connect("127.0.0.1", port, options.connect_timeout_s, {});
    if (status.Ok()) status = Open(options.client_order);
    if (!status.Ok()) {
      socket_.Close();
      child_->WaitOrKill(1.0);
      status.code = StatusCode::kLaunchFailed;
      status.message += ": " + Tail(output, 3);
    }
    return status;
  }

  // After the connection: the version, setOrder, the step length and end, the subscription. The
  // first two go one message each: before every client has sent setOrder, a sumo with several
  // clients takes one command per message and drops the rest.
  Status Open(int order) {
    std::string commands;
    t::AppendCommand(&commands, libsumo::CMD_GETVERSION, "");
    std::string answer;
    if (Status s = Exchange(commands, "getVersion", &answer); !s.Ok()) return s;
    t::Reader version_in(answer);
    t::VersionAnswer version;
    if (!t::ReadVersion(version_in, &version) || version_in.remaining() != 0) {
      return Malformed(version_in, "getVersion");
    }
    commands.clear();
    t::Writer w;
    w.Int(order);
    t::AppendCommand(&commands, libsumo::CMD_SETORDER, w.bytes());
    if (Status s = Exchange(commands, "setOrder", &answer); !s.Ok()) return s;
    t::Reader in(answer);
    t::StatusAnswer order_status;
    if (!t::ReadStatus(in, libsumo::CMD_SETORDER, &order_status) || in.remaining() != 0) {
      return Malformed(in, "setOrder");
    }
    if (order_status.result != t::kResultOk) {
      return {StatusCode::kLaunchFailed,
              "setOrder(" + std::to_string(order) + ") refused: " + order_status.description};
    }
    version_ = version.version;
    double now_s = 0.0;
    if (Status s =
            GetDouble(libsumo::CMD_GET_SIM_VARIABLE, libsumo::VAR_DELTA_T, "", &step_length_s_);
        !s.Ok())
      return s;
    if (Status s = GetDouble(libsumo::CMD_GET_SIM_VARIABLE, libsumo::VAR_END, "", &end_time_s_);
        !s.Ok())
      return s;
    if (Status s = GetDouble(libsumo::CMD_GET_SIM_VARIABLE, libsumo::VAR_TIME, "", &now_s); !s.Ok())
      return s;
    if (Status s = SubscribeSimulation(); !s.Ok()) return s;
    ResetLists(now_s);
    running_ = true;
    return {};
  }

  [[nodiscard]] Status Step() override {
    if (!running_ || EndReached()) return NotRunning();
    std::string step;
    t::Writer w;
    w.Double(0.0);  // 0: one step of the step length.
    t::AppendCommand(&step, libsumo::CMD_SIMSTEP, w.bytes());
    std::string answer;
    std::size_t commands = queued_.size();
    if (num_clients_ > 1 && !queued_.empty()) {
      // Two round trips: the commands' answers come back on their own.
      if (Status s = Exchange(pending_, "the step's commands", &answer); !s.Ok()) return Fail(s);
      t::Reader in(answer);
      if (!ReadCommandAnswers(in) || in.remaining() != 0) {
        return Fail(Malformed(in, "the step's commands"));
      }
      commands = 0;
    } else {
      step.insert(0, pending_);
    }
    pending_.clear();
    if (Status s = Exchange(step, "the step", &answer); !s.Ok()) return Fail(s);
    t::Reader in(answer);
    if (commands > 0 && !ReadCommandAnswers(in)) return Fail(Malformed(in, "the step's commands"));
    queued_.clear();
    t::StatusAnswer status;
    if (!t::ReadStatus(in, libsumo::CMD_SIMSTEP, &status)) return Fail(Malformed(in, "the step"));
    if (status.result != t::kResultOk) {
      return Fail({StatusCode::kConnectionLost, "sumo refused the step: " + status.description});
    }
    if (Status s = ReadStep(in); !s.Ok()) return Fail(s);
    ++counters_.steps;
    return {};
  }

  [[nodiscard]] Status DescribeRoute(const std::vector<std::string>& edge_ids,
                                     std::vector<PathSegment>* segments) override;

  // Attach: connect with retries, check the peer, then open on the checked connection.
  Status Join(const AttachOptions& options, const StopRequested& stop);

  [[nodiscard]] CommandStatus SetSpeedMode(const std::string& id, int mode) override {
    t::Writer w;
    w.Ubyte(libsumo::TYPE_INTEGER);
    w.Int(mode);
    return Queue(libsumo::VAR_SPEEDSETMODE, id, w, "setSpeedMode");
  }
  [[nodiscard]] CommandStatus SetSpeed(const std::string& id, double speed_mps) override {
    // A negative speed would hand control back to SUMO, a NaN would travel into the step.
    if (!std::isfinite(speed_mps) || speed_mps < 0.0) return CommandStatus::kInvalidArgument;
    return QueueSpeed(id, speed_mps, "setSpeed");
  }
  [[nodiscard]] CommandStatus ReleaseSpeed(const std::string& id) override {
    return QueueSpeed(id, -1.0, "releaseSpeed");
  }
  [[nodiscard]] CommandStatus SetColor(const std::string& id, Color color) override {
    t::Writer w;
    w.Ubyte(libsumo::TYPE_COLOR);
    for (const std::uint8_t c : {color.r, color.g, color.b, color.a}) w.Ubyte(c);
    return Queue(libsumo::VAR_COLOR, id, w, "setColor");
  }
  [[nodiscard]] CommandStatus Remove(const std::string& id) override {
    if (!running_) return CommandStatus::kNotRunning;
    if (!Known(id)) return Vanished();
    // Unsubscribed first, so that SUMO does not answer the subscription of a removed vehicle.
    QueueSubscribe(id, {}, "unsubscribe");
    t::Writer w;
    w.Ubyte(libsumo::TYPE_BYTE);
    w.Ubyte(libsumo::REMOVE_VAPORIZED);
    const CommandStatus s = Queue(libsumo::REMOVE, id, w, "remove");
    DropKnown(id);
    removed_.insert(id);
    return s;
  }

  Status Close() override {
    if (socket_.is_open()) {
      std::string close;
      t::AppendCommand(&close, libsumo::CMD_CLOSE, "");
      std::string answer;
      // Open only while the protocol is healthy (Fail() closes it): SUMO ends in order.
      (void)Exchange(close, "close", &answer);
      socket_.Close();
    }
    running_ = false;
    if (child_) child_->WaitOrKill(5.0);
    last_error_ = {StatusCode::kClosed, "the simulation was closed"};
    return {};
  }

 private:
  Status Exchange(const std::string& commands, const std::string& what, std::string* answer) {
    if (Status s = socket_.Send(t::Frame(commands), kSendTimeoutS); !s.Ok()) return s;
    return socket_.Receive(answer, t::kMaxMessageBytes, kAnswerTimeoutS, {},
                           "the answer to " + what);
  }

  Status Malformed(const t::Reader& in, const std::string& what) const {
    return {StatusCode::kConnectionLost,
            "malformed TraCI answer to " + what + " from " + socket_.peer() + ": " +
                (in.ok() ? std::string("unexpected bytes at the end") : in.error())};
  }

  // A getter's round trip; on success `in` reads `answer` from the value on, of type *type.
  // kInvalidArgument when SUMO refused it (an unknown edge or lane).
  Status Get(int command, int variable, const std::string& id, std::string* answer, t::Reader* in,
             int* type) {
    t::Writer w;
    w.Ubyte(variable);
    w.String(id);
    std::string commands;
    t::AppendCommand(&commands, command, w.bytes());
    if (Status s = Exchange(commands, "a getter", answer); !s.Ok()) return s;
    *in = t::Reader(*answer);
    t::StatusAnswer status;
    if (!t::ReadStatus(*in, command, &status)) return Malformed(*in, "a getter");
    if (status.result != t::kResultOk) return {StatusCode::kInvalidArgument, status.description};
    t::CommandHead head;
    int var = 0;
    std::string object;
    if (!t::ReadCommandHead(*in, &head) || !in->Ubyte(&var) || !in->String(&object) ||
        !in->Ubyte(type)) {
      return Malformed(*in, "a getter");
    }
    if (head.id != command + 0x10 || var != variable || object != id) {
      in->Fail("the answer to variable " + std::to_string(variable) + " of \"" + id + "\"");
      return Malformed(*in, "a getter");
    }
    return {};
  }

  template <class T, class ReadFn>
  Status GetTyped(int command, int variable, const std::string& id, int expected_type, ReadFn read,
                  T* value) {
    std::string answer;
    t::Reader in{std::string_view{}};
    int type = 0;
    if (Status s = Get(command, variable, id, &answer, &in, &type); !s.Ok()) return s;
    if (type != expected_type) in.Fail("value type " + std::to_string(expected_type));
    if (!in.ok() || !read(in, value)) return Malformed(in, "a getter");
    return {};
  }

  // One segment of DescribeRoute, read from lane `lane` of `edge`: its length and the headings
  // of its shape's first and last pieces.
  Status GetSegment(const std::string& edge, const std::string& lane, bool internal, int lanes,
                    PathSegment* segment) {
    double length = 0.0;
    Shape shape;
    if (Status s = GetDouble(libsumo::CMD_GET_LANE_VARIABLE, libsumo::VAR_LENGTH, lane, &length);
        !s.Ok())
      return s;
    if (Status s = GetTyped(libsumo::CMD_GET_LANE_VARIABLE, libsumo::VAR_SHAPE, lane,
                            libsumo::TYPE_POLYGON, ReadShape, &shape);
        !s.Ok())
      return s;
    const std::size_t n = shape.size();
    *segment = {edge,
                length,
                internal,
                lanes,
                Heading(shape, 0, 1),
                n >= 2 ? Heading(shape, n - 2, n - 1) : 0.0};
    return {};
  }

  Status GetDouble(int command, int variable, const std::string& id, double* value) {
    return GetTyped(
        command, variable, id, libsumo::TYPE_DOUBLE,
        [](t::Reader& in, double* v) { return in.Double(v); }, value);
  }
  Status GetString(int command, int variable, const std::string& id, std::string* value) {
    return GetTyped(
        command, variable, id, libsumo::TYPE_STRING,
        [](t::Reader& in, std::string* v) { return in.String(v); }, value);
  }
  Status GetInt(int command, int variable, const std::string& id, int* value) {
    return GetTyped(
        command, variable, id, libsumo::TYPE_INTEGER,
        [](t::Reader& in, int* v) {
          std::int32_t i = 0;
          if (!in.Int(&i)) return false;
          *v = i;
          return true;
        },
        value);
  }
  // A lane's links as (approached lane, internal lane via) pairs: a compound of an int count and
  // per link eight typed items (approached lane, via, priority, open, foe, state, direction,
  // length), as SUMO's Lane::getLinks answers.
  Status GetLinks(const std::string& lane, std::vector<std::pair<std::string, std::string>>* links);

  Status SubscribeSimulation() {
    std::string commands;
    AppendSubscribe(&commands, libsumo::CMD_SUBSCRIBE_SIM_VARIABLE, "", kSimulationVariables);
    std::string answer;
    if (Status s = Exchange(commands, "the simulation subscription", &answer); !s.Ok()) return s;
    t::Reader in(answer);
    t::StatusAnswer status;
    if (!t::ReadStatus(in, libsumo::CMD_SUBSCRIBE_SIM_VARIABLE, &status)) {
      return Malformed(in, "the simulation subscription");
    }
    if (status.result != t::kResultOk) {
      return {StatusCode::kLaunchFailed, "subscription refused: " + status.description};
    }
    return {};  // The response that follows carries the current values; the step will bring more.
  }

  static void AppendSubscribe(std::string* out, int command, const std::string& id,
                              const std::vector<int>& variables) {
    t::Writer w;
    w.Double(libsumo::INVALID_DOUBLE_VALUE);  // Begin and end: the whole run.
    w.Double(libsumo::INVALID_DOUBLE_VALUE);
    w.String(id);
    w.Ubyte(static_cast<int>(variables.size()));
    for (const int v : variables) w.Ubyte(v);
    t::AppendCommand(out, command, w.bytes());
  }

  void QueueSubscribe(const std::string& id, const std::vector<int>& variables, const char* what) {
    AppendSubscribe(&pending_, libsumo::CMD_SUBSCRIBE_VEHICLE_VARIABLE, id, variables);
    queued_.push_back({libsumo::CMD_SUBSCRIBE_VEHICLE_VARIABLE, id, what});
  }

  CommandStatus QueueSpeed(const std::string& id, double speed_mps, const char* what) {
    t::Writer w;
    w.Ubyte(libsumo::TYPE_DOUBLE);
    w.Double(speed_mps);
    return Queue(libsumo::VAR_SPEED, id, w, what);
  }

  // Queues [var][id][typed value] for the step's message. A vehicle this client does not know (or
  // removed) answers kVanished at once, as SUMO would.
  CommandStatus Queue(int variable, const std::string& id, const t::Writer& value,
                      const char* what) {
    if (!running_) return CommandStatus::kNotRunning;
    if (!Known(id)) return Vanished();
    t::Writer w;
    w.Ubyte(variable);
    w.String(id);
    std::string payload = w.bytes();
    payload += value.bytes();
    t::AppendCommand(&pending_, libsumo::CMD_SET_VEHICLE_VARIABLE, payload);
    queued_.push_back({libsumo::CMD_SET_VEHICLE_VARIABLE, id, what});
    return CommandStatus::kOk;
  }

  CommandStatus Vanished() {
    ++counters_.vanished_commands;
    return CommandStatus::kVanished;
  }

  // The answers to the queued commands, in order. An error answer is that command's outcome
  // (the vehicle left: vanished_commands; a refused value: refused_commands and a line in
  // current_.command_errors); the step and the other commands go on.
  bool ReadCommandAnswers(t::Reader& in) {
    for (const Queued& q : queued_) {
      t::StatusAnswer status;
      if (!t::ReadStatus(in, q.command, &status)) return false;
      if (status.result == t::kResultOk) continue;
      if (status.description.find("is not known") != std::string::npos) {
        ++counters_.vanished_commands;
      } else {
        ++counters_.refused_commands;
        command_errors_.push_back(std::string(q.what) + "(" + q.vehicle +
                                  "): " + status.description);
      }
    }
    queued_.clear();
    return true;
  }

  Status ReadStep(t::Reader& in);
  Status SubscribeDeparted(const std::vector<std::string>& ids,
                           std::unordered_map<std::string, Values>* answers);
  Status ReadSubscriptions(t::Reader& in, Values* simulation,
                           std::unordered_map<std::string, Values>* vehicles);
  void BuildVehicles(const std::unordered_map<std::string, Values>& answers);

  bool Known(const std::string& id) const { return statics_.count(id) > 0; }
  void AddKnown(const std::string& id) {
    if (statics_.insert(id).second) known_.push_back(id);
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
  // `clock_s` is SUMO's clock (getTime()), which runs one step ahead of the state it describes:
  // the state is stamped as SUMO's own outputs (FCD) stamp it.
  void ResetLists(double clock_s) {
    current_.time_s = clock_s - step_length_s_;
    current_.vehicles.clear();
    current_.departed.clear();
    current_.arrived.clear();
    current_.vanished.clear();
    current_.teleport_started.clear();
    current_.teleport_ended.clear();
    current_.collided.clear();
    current_.command_errors.clear();
  }
  void Vanish(const std::string& id) {
    current_.vanished.push_back(id);
    ++counters_.vanished_vehicles;
  }
  bool EndReached() {
    if (end_time_s_ <= 0.0 || current_.time_s + 1.5 * step_length_s_ < end_time_s_) return false;
    running_ = false;
    last_error_ = {StatusCode::kSimulationEnded,
                   "the end time " + std::to_string(end_time_s_) + " s was reached"};
    return true;
  }
  Status NotRunning() const {
    return last_error_.Ok() ? Status{StatusCode::kClosed, "the simulation is not running"}
                            : last_error_;
  }
  // A failed exchange: the connection is unusable from here on; a sumo that exited 0 ended.
  Status Fail(Status s) {
    running_ = false;
    socket_.Close();
    if (child_ && s.code == StatusCode::kConnectionLost) {
      const std::string how = child_->WaitOrKill(2.0);
      s = child_->ExitedCleanly()
              ? Status{StatusCode::kSimulationEnded, binary_ + " " + how + " (" + s.message + ")"}
              : Status{StatusCode::kConnectionLost, binary_ + " " + how + ": " + s.message};
    }
    last_error_ = s;
    return s;
  }

  TraciSocket socket_;
  std::unique_ptr<ChildProcess> child_;
  std::string binary_{"sumo"};  // The program launched, as found on PATH (for messages).
  UnnamedFile log_;             // sumo's output when the launch names no log file.
  int num_clients_{1};
  bool running_{false};
  double end_time_s_{-1.0};
  double step_length_s_{0.1};
  Status last_error_;
  std::string version_;
  StepData current_;
  Counters counters_;
  std::string pending_;         // The queued commands, framed.
  std::vector<Queued> queued_;  // What each of them is.
  std::vector<std::string> command_errors_;
  std::vector<std::string> known_;  // Subscribed vehicles in departure order.
  std::unordered_set<std::string> statics_;
  std::unordered_set<std::string> removed_;
};

// The step's answer after its status: [int n] and n subscription answers; then the departed
// vehicles are subscribed (one more round trip, only in steps with departures), whose answers
// carry this step's values.
Status TraciBatchedSimulation::GetLinks(const std::string& lane,
                                        std::vector<std::pair<std::string, std::string>>* links) {
  auto read = [](t::Reader& in, std::vector<std::pair<std::string, std::string>>* out) {
    std::int32_t items = 0, count = 0;
    int type = 0;
    if (!in.Int(&items) || !in.Ubyte(&type) || !in.Int(&count)) return false;
    if (type != libsumo::TYPE_INTEGER || count < 0 ||
        static_cast<std::size_t>(count) > in.remaining() / 8) {
      return in.Fail("a link count");
    }
    out->clear();
    auto typed_string = [&](std::string* v) {
      return in.Ubyte(&type) && (type == libsumo::TYPE_STRING || in.Fail("a string item")) &&
             in.String(v);
    };
    for (std::int32_t k = 0; k < count; ++k) {
      std::string approached, via, ignored;
      if (!typed_string(&approached) || !typed_string(&via)) return false;
      for (int flag = 0; flag < 3; ++flag) {
        if (!in.Ubyte(&type) || !in.SkipValue(type)) return false;
      }
      if (!typed_string(&ignored) || !typed_string(&ignored)) return false;
      if (!in.Ubyte(&type) || !in.SkipValue(type)) return false;
      out->emplace_back(std::move(approached), std::move(via));
    }
    return true;
  };
  return GetTyped(libsumo::CMD_GET_LANE_VARIABLE, libsumo::LANE_LINKS, lane, libsumo::TYPE_COMPOUND,
                  read, links);
}

// The same walk as the libtraci and libsumo backends (backend_common.hpp), through getters.
Status TraciBatchedSimulation::DescribeRoute(const std::vector<std::string>& edge_ids,
                                             std::vector<PathSegment>* segments) {
  segments->clear();
  if (!running_) return {StatusCode::kClosed, "DescribeRoute: the simulation is not running"};
  auto fail = [&](Status s) {
    segments->clear();
    if (s.code != StatusCode::kInvalidArgument) return Fail(s);
    s.message = "DescribeRoute: " + s.message;
    return s;
  };
  constexpr int kLane = libsumo::CMD_GET_LANE_VARIABLE;
  std::vector<std::pair<std::string, std::string>> links;
  for (std::size_t k = 0; k < edge_ids.size(); ++k) {
    const std::string& edge = edge_ids[k];
    int lanes = 0;
    PathSegment segment;
    if (Status s = GetInt(libsumo::CMD_GET_EDGE_VARIABLE, libsumo::VAR_LANE_INDEX, edge, &lanes);
        !s.Ok())
      return fail(s);
    if (Status s = GetSegment(edge, edge + "_0", false, lanes, &segment); !s.Ok()) return fail(s);
    segments->push_back(segment);
    if (k + 1 == edge_ids.size()) break;
    const std::string& next = edge_ids[k + 1];
    // The first lane of `edge` with a link into `next` gives the junction's internal lanes.
    std::string via;
    bool connected = false;
    for (int lane = 0; lane < lanes && !connected; ++lane) {
      if (Status s = GetLinks(edge + "_" + std::to_string(lane), &links); !s.Ok()) return fail(s);
      for (const auto& [approached, internal] : links) {
        std::string approached_edge;
        if (Status s = GetString(kLane, libsumo::LANE_EDGE_ID, approached, &approached_edge);
            !s.Ok())
          return fail(s);
        if (approached_edge == next) {
          via = internal;
          connected = true;
          break;
        }
      }
    }
    if (!connected) {
      segments->clear();
      return {StatusCode::kInvalidArgument, "edges[" + std::to_string(k + 1) + "] = \"" + next +
                                                "\": expected an edge reached from \"" + edge +
                                                "\""};
    }
    // A junction may chain internal lanes (an internal junction halfway across).
    for (int guard = 0; !via.empty() && via.front() == ':' && guard < 16; ++guard) {
      std::string via_edge;
      if (Status s = GetString(kLane, libsumo::LANE_EDGE_ID, via, &via_edge); !s.Ok()) {
        return fail(s);
      }
      if (Status s = GetSegment(via_edge, via, true, 1, &segment); !s.Ok()) return fail(s);
      segments->push_back(segment);
      if (Status s = GetLinks(via, &links); !s.Ok()) return fail(s);
      if (links.empty()) break;
      via = !links.front().second.empty() ? links.front().second : links.front().first;
    }
  }
  return {};
}

Status TraciBatchedSimulation::ReadStep(t::Reader& in) {
  Values simulation;
  std::unordered_map<std::string, Values> vehicles;
  if (Status s = ReadSubscriptions(in, &simulation, &vehicles); !s.Ok()) return s;
  ResetLists(DoubleOr(simulation, libsumo::VAR_TIME, current_.time_s + 2.0 * step_length_s_));
  current_.command_errors = std::move(command_errors_);
  command_errors_.clear();
  auto list = [&](int variable, std::vector<std::string>* out) {
    const auto it = simulation.lists.find(variable);
    if (it != simulation.lists.end()) *out = it->second;
  };
  list(libsumo::VAR_DEPARTED_VEHICLES_IDS, &current_.departed);
  list(libsumo::VAR_ARRIVED_VEHICLES_IDS, &current_.arrived);
  list(libsumo::VAR_TELEPORT_STARTING_VEHICLES_IDS, &current_.teleport_started);
  list(libsumo::VAR_TELEPORT_ENDING_VEHICLES_IDS, &current_.teleport_ended);
  list(libsumo::VAR_COLLIDING_VEHICLES_IDS, &current_.collided);
  const auto expected = simulation.ints.find(libsumo::VAR_MIN_EXPECTED_VEHICLES);
  current_.expected_vehicles = expected == simulation.ints.end() ? 0 : expected->second;
  for (const std::string& id : current_.arrived) DropKnown(id);
  std::vector<std::string> departed;
  for (const std::string& id : current_.departed) {
    if (std::find(current_.arrived.begin(), current_.arrived.end(), id) == current_.arrived.end()) {
      departed.push_back(id);  // In and out within one step: nothing to read.
    }
  }
  if (!departed.empty()) {
    if (Status s = SubscribeDeparted(departed, &vehicles); !s.Ok()) return s;
  }
  BuildVehicles(vehicles);
  return {};
}

Status TraciBatchedSimulation::SubscribeDeparted(const std::vector<std::string>& ids,
                                                 std::unordered_map<std::string, Values>* answers) {
  std::string commands;
  for (const std::string& id : ids) {
    AppendSubscribe(&commands, libsumo::CMD_SUBSCRIBE_VEHICLE_VARIABLE, id, kVehicleVariables);
  }
  std::string answer;
  if (Status s = Exchange(commands, "the departed vehicles' subscriptions", &answer); !s.Ok()) {
    return s;
  }
  t::Reader in(answer);
  for (const std::string& id : ids) {
    t::StatusAnswer status;
    if (!t::ReadStatus(in, libsumo::CMD_SUBSCRIBE_VEHICLE_VARIABLE, &status)) {
      return Malformed(in, "a vehicle subscription");
    }
    // On success and on error alike, SUMO follows the status with the subscription's answer.
    t::CommandHead head;
    const std::size_t at = in.position();
    if (in.remaining() > 0 && t::ReadCommandHead(in, &head) &&
        head.id == libsumo::RESPONSE_SUBSCRIBE_VEHICLE_VARIABLE) {
      std::string object;
      Values values;
      if (!ReadSubscription(in, &object, &values) || !t::FinishCommand(in, head)) {
        return Malformed(in, "a vehicle subscription");
      }
      if (status.result == t::kResultOk && values.error.empty() && object == id) {
        AddKnown(id);
        (*answers)[id] = std::move(values);
        continue;
      }
    } else if (!in.ok()) {
      return Malformed(in, "a vehicle subscription");
    } else if (in.remaining() > 0) {
      // Not a subscription answer: the next status; read it again from there.
      in = t::Reader(answer);
      in.Skip(at);
    }
    Vanish(id);
  }
  if (in.remaining() != 0) return Malformed(in, "the vehicle subscriptions");
  return {};
}

// n subscription answers: the simulation's (variables by id, merged with other clients' if any)
// and the vehicles'; answers for objects this client did not subscribe are skipped.
Status TraciBatchedSimulation::ReadSubscriptions(
    t::Reader& in, Values* simulation, std::unordered_map<std::string, Values>* vehicles) {
  std::int32_t count = 0;
  if (!in.Int(&count)) return Malformed(in, "the step");
  if (count < 0 || static_cast<std::size_t>(count) > in.remaining() / 7) {
    in.Fail("a subscription count of " + std::to_string(count));
    return Malformed(in, "the step");
  }
  for (std::int32_t k = 0; k < count; ++k) {
    t::CommandHead head;
    if (!t::ReadCommandHead(in, &head)) return Malformed(in, "the step");
    if (head.id == libsumo::RESPONSE_SUBSCRIBE_SIM_VARIABLE ||
        head.id == libsumo::RESPONSE_SUBSCRIBE_VEHICLE_VARIABLE) {
      std::string object;
      Values values;
      if (!ReadSubscription(in, &object, &values)) return Malformed(in, "the step");
      if (head.id == libsumo::RESPONSE_SUBSCRIBE_SIM_VARIABLE) {
        *simulation = std::move(values);
      } else if (Known(object)) {
        (*vehicles)[object] = std::move(values);
      }
    }
    if (!t::FinishCommand(in, head)) return Malformed(in, "the step");
  }
  if (in.remaining() != 0) return Malformed(in, "the step");
  return {};
}

// The vehicles in departure order from their answers. A known vehicle without an answer, or
// answered with an error, was removed by someone else: vanished, and no longer known.
void TraciBatchedSimulation::BuildVehicles(const std::unordered_map<std::string, Values>& answers) {
  for (const std::string& id : removed_) {
    Vanish(id);
  }
  removed_.clear();
  current_.vehicles.reserve(known_.size());
  for (std::size_t k = 0; k < known_.size();) {
    const std::string& id = known_[k];
    const auto it = answers.find(id);
    if (it == answers.end() || !it->second.error.empty()) {
      const std::string gone = id;
      Vanish(gone);
      if (it != answers.end()) ++counters_.recovered_steps;
      DropKnown(gone);  // known_[k] is now the next vehicle.
      continue;
    }
    const Values& v = it->second;
    VehicleState s;
    s.id = id;
    const auto road = v.strings.find(libsumo::VAR_ROAD_ID);
    const auto route = v.strings.find(libsumo::VAR_ROUTE_ID);
    s.road_id = road == v.strings.end() ? "" : road->second;
    s.route_id = route == v.strings.end() ? "" : route->second;
    const auto lane = v.ints.find(libsumo::VAR_LANE_INDEX);
    s.lane_index = lane == v.ints.end() ? 0 : lane->second;
    s.lane_position_m = DoubleOr(v, libsumo::VAR_LANEPOSITION, libsumo::INVALID_DOUBLE_VALUE);
    if (const auto xy = v.positions.find(libsumo::VAR_POSITION); xy != v.positions.end()) {
      s.x_m = xy->second.first;
      s.y_m = xy->second.second;
    }
    s.speed_mps = DoubleOr(v, libsumo::VAR_SPEED, libsumo::INVALID_DOUBLE_VALUE);
    s.accel_mps2 = DoubleOr(v, libsumo::VAR_ACCELERATION, libsumo::INVALID_DOUBLE_VALUE);
    s.time_loss_s = DoubleOr(v, libsumo::VAR_TIMELOSS, libsumo::INVALID_DOUBLE_VALUE);
    if (!IsDefined(s.time_loss_s)) s.time_loss_s = std::numeric_limits<double>::quiet_NaN();
    s.length_m = DoubleOr(v, libsumo::VAR_LENGTH, libsumo::INVALID_DOUBLE_VALUE);
    s.on_road = !s.road_id.empty() && IsDefined(s.lane_position_m);
    current_.vehicles.push_back(std::move(s));
    ++k;
  }
}

Status TraciBatchedSimulation::Join(const AttachOptions& options, const StopRequested& stop) {
  num_clients_ = options.num_clients;
  Status status = ConnectWithRetries(socket_, options, stop);
  if (!status.Ok()) return status;
  traci::VersionAnswer version;
  status = CheckTraciPeer(socket_, options.handshake_timeout_s, stop, &version);
  if (status.code == StatusCode::kClosed) {
    return {StatusCode::kClosed, "stopped while attaching to sumo at " + socket_.peer()};
  }
  if (!status.Ok()) return status;
  status = Open(options.client_order);
  if (!status.Ok()) socket_.Close();
  return status;
}

}  // namespace

OpenResult AttachTraciBatched(const AttachOptions& options, const StopRequested& stop) {
  auto simulation = std::make_unique<TraciBatchedSimulation>();
  Status status = simulation->Join(options, stop);
  if (!status.Ok()) return {std::move(status), nullptr};
  return {{}, std::move(simulation)};
}

OpenResult LaunchTraciBatched(const LaunchOptions& options) {
  auto simulation = std::make_unique<TraciBatchedSimulation>();
  Status status = simulation->Start(options);
  if (!status.Ok()) return {std::move(status), nullptr};
  return {{}, std::move(simulation)};
}

}  // namespace mergemu::sumo::detail
