#include "run_service.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "mergemu/config/temporaries.hpp"

namespace mergemu::cli {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxErrors = 16;         // last_errors keeps the most recent ones.
constexpr std::size_t kRateWindowSteps = 200;  // Steps per second over the last this many.
constexpr std::chrono::milliseconds kPausedWait{100};
constexpr std::chrono::microseconds kPollEvery{500};  // Between polls of the endpoint and signals.
constexpr std::chrono::milliseconds kShutdownWait{500};
// Each stops the run in order: a terminal's Ctrl-C, kill's default, and a closed terminal or
// SSH session (SIGHUP), which must not lose the run either.
constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP};

// The step latency for /metrics: Prometheus buckets at the octave edges 1, 2, 4, ... us of the
// loop's histogram (2^24 us is about 17 s).
endpoint::LatencyBuckets StepLatencyBuckets(const runtime::LatencyHistogram& h) {
  endpoint::LatencyBuckets b;
  for (int k = 0; k < runtime::LatencyHistogram::kOctaves; ++k) {
    const double edge_s = 1e-6 * std::exp2(k);
    b.upper_bounds_s.push_back(edge_s);
    b.cumulative_counts.push_back(h.CountBelowEdge(edge_s));
  }
  b.count = h.count();
  b.sum_s = h.sum_s();
  return b;
}

const char* SignalName(int number) {
  switch (number) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "a signal";
  }
}

// After the first signal: a second one ends the process at once. The temporaries (the staging
// folder of the outputs, the lock) are removed with async-signal-safe calls and _exit() runs no
// destructor, so the output folder keeps the previous set, whole.
void ExitAtOnce(int number) {
  config::RemoveTemporaries();
  ::_exit(128 + number);
}

void InstallExitAtOnce() {
  struct sigaction action {};
  action.sa_handler = ExitAtOnce;
  action.sa_flags = SA_RESTART;
  ::sigemptyset(&action.sa_mask);
  for (const int number : kStopSignals) ::sigaction(number, &action, nullptr);
}

// Asio installs its signal handler without SA_RESTART, so a signal arriving while libtraci
// blocks in recv() would surface as EINTR, which libtraci reports as a lost connection. With
// the flag the call is resumed and the stop happens in order at the end of the step.
void RestartInterruptedCalls(int number) {
  struct sigaction action {};
  if (::sigaction(number, nullptr, &action) != 0) return;
  action.sa_flags |= SA_RESTART;
  ::sigaction(number, &action, nullptr);
}

std::string At(double time_s) {
  std::ostringstream out;
  out << "t = " << std::fixed << std::setprecision(1) << time_s << " s: ";
  return out.str();
}

coordinator::GainPolicyKind KindOf(endpoint::PolicyKind kind) {
  switch (kind) {
    case endpoint::PolicyKind::kFixed:
      return coordinator::GainPolicyKind::kFixed;
    case endpoint::PolicyKind::kLearned:
      return coordinator::GainPolicyKind::kLearned;
    case endpoint::PolicyKind::kLearnedRaw:
      return coordinator::GainPolicyKind::kLearnedRaw;
    case endpoint::PolicyKind::kOptimal:
      break;
  }
  return coordinator::GainPolicyKind::kOptimal;
}

}  // namespace

RunService::RunService(const config::EndpointConfig& endpoint,
                       runtime::SwitchableGainPolicy& policy, runtime::RunObserver& outputs)
    : policy_(policy), outputs_(outputs), state_fn_([this] { return State(); }) {
  boost::asio::io_context* io = nullptr;
  if (endpoint.enabled) {
    server_ = std::make_unique<endpoint::Server>(endpoint.params);
    host_ = endpoint.params.host;
    io = &server_->io_context();
  } else {
    own_io_ = std::make_unique<boost::asio::io_context>();
    io = own_io_.get();
  }
  // The run writes files, not a stream, and its sockets (TraCI, the endpoint) must report a
  // closed peer as an error to handle (a lost SUMO: exit 3), not end the process: SIGPIPE is
  // ignored here, over main's handler that removes temporaries and dies.
  ::signal(SIGPIPE, SIG_IGN);
  signals_ = std::make_unique<boost::asio::signal_set>(*io, SIGINT, SIGTERM, SIGHUP);
  for (const int number : kStopSignals) RestartInterruptedCalls(number);
  WaitForSignal();
}

RunService::~RunService() = default;

std::string RunService::address() const {
  if (!server_) return "";
  const bool v6 = host_.find(':') != std::string::npos;
  return "http://" + (v6 ? "[" + host_ + "]" : host_) + ":" + std::to_string(server_->port());
}

const endpoint::ServerStats* RunService::server_stats() const {
  return server_ ? &server_->stats() : nullptr;
}

void RunService::Attach(const runtime::ControlLoop& loop, const sumo::Simulation& simulation) {
  loop_ = &loop;
  simulation_ = &simulation;
}

void RunService::WaitForSignal() {
  signals_->async_wait([this](const boost::system::error_code& error, int number) {
    if (!error) OnSignal(number);
  });
}

void RunService::OnSignal(int number) {
  if (signals_received_++ > 0) ExitAtOnce(number);
  // From now on a signal is not queued for the next poll but acted on at once.
  InstallExitAtOnce();
  stop_reason_ = std::string("stopped by ") + SignalName(number);
  // A second signal that reached the signal_set before this handler ran.
  WaitForSignal();
}

bool RunService::BetweenSteps() {
  const Clock::time_point now = Clock::now();
  step_times_.push_back(now);
  if (step_times_.size() > kRateWindowSteps) step_times_.pop_front();
  NoteCounterChanges();
  // A poll is a system call (epoll_wait, about 1.5 us measured) where a libsumo step of the
  // loop costs about 25 us: the endpoint and the signals are served at most every kPollEvery of
  // wall time, which no request or signal notices.
  if (now < next_poll_ && !paused_) return !stopped();
  next_poll_ = now + kPollEvery;
  if (server_) {
    const auto start = Clock::now();
    Apply(server_->Poll(state_fn_));
    serving_wall_s_ += std::chrono::duration<double>(Clock::now() - start).count();
    while (paused_ && !stopped()) Apply(server_->PollFor(state_fn_, kPausedWait));
  } else {
    if (own_io_->stopped()) own_io_->restart();
    own_io_->poll();
  }
  return !stopped();
}

bool RunService::StopRequested() {
  if (server_) {
    Apply(server_->Poll(state_fn_));
  } else {
    if (own_io_->stopped()) own_io_->restart();
    own_io_->poll();
  }
  return stopped();
}

void RunService::Apply(const std::vector<endpoint::ControlAction>& actions) {
  for (const endpoint::ControlAction& a : actions) {
    switch (a.kind) {
      case endpoint::ActionKind::kSetPolicy: {
        const double now_s = loop_ ? loop_->time_s() : 0.0;
        const runtime::SwitchResult r = policy_.Switch(KindOf(a.policy), a.fixed_mu, now_s);
        if (!r.ok) AddError(At(now_s) + "POST /policy refused: " + r.message);
        break;
      }
      case endpoint::ActionKind::kPause:
        paused_ = true;
        step_times_.clear();
        break;
      case endpoint::ActionKind::kResume:
        paused_ = false;
        step_times_.clear();
        break;
      case endpoint::ActionKind::kStop:
        if (stop_reason_.empty()) stop_reason_ = "stopped by POST /stop";
        break;
    }
  }
}

void RunService::Shutdown() {
  if (server_) server_->Shutdown(kShutdownWait);
}

void RunService::AddError(const std::string& message) {
  errors_.push_back(message);
  if (errors_.size() > kMaxErrors) errors_.pop_front();
}

// The loop's fault counters, turned into messages when they move.
void RunService::NoteCounterChanges() {
  if (!loop_) return;
  const runtime::RunMetrics& m = loop_->metrics();
  const struct {
    std::int64_t now;
    std::int64_t& seen;
    const char* what;
  } counters[] = {
      {m.vanished, seen_.vanished, "vehicles vanished"},
      {m.vanished_commands, seen_.vanished_commands, "commands to vanished vehicles skipped"},
      {m.teleports, seen_.teleports, "teleports"},
      {m.collision_reports, seen_.collision_reports, "vehicles in collisions"},
      {m.fallback_commands, seen_.fallback_commands, "non-finite forces replaced"},
  };
  for (const auto& c : counters) {
    if (c.now == c.seen) continue;
    // Formatted only for a change: every step's time as text cost more than the step's commands.
    AddError(At(loop_->time_s()) + std::to_string(c.now - c.seen) + " " + c.what + " (" + std::to_string(c.now) +
             " so far)");
    c.seen = c.now;
  }
}

double RunService::StepsPerSecond() const {
  if (paused_ || step_times_.size() < 2) return 0.0;
  const double span_s =
      std::chrono::duration<double>(step_times_.back() - step_times_.front()).count();
  return span_s > 0.0 ? static_cast<double>(step_times_.size() - 1) / span_s : 0.0;
}

endpoint::DaemonState RunService::State() const {
  endpoint::DaemonState s;
  s.paused = paused_;
  s.policy = policy_.label();
  s.fixed_mu_min = policy_.mu_min();
  s.fixed_mu_max = policy_.mu_max();
  s.learned_unavailable = policy_.learned_unavailable();
  s.last_errors.assign(errors_.begin(), errors_.end());
  s.steps_per_second = StepsPerSecond();
  if (loop_) {
    s.time_s = loop_->time_s();
    s.merges = loop_->metrics().merges;
    s.mu_by_vehicle = loop_->CurrentGains();
    s.step_latency = StepLatencyBuckets(loop_->metrics().step_latency.histogram);
    for (const auto& [kind, d] : loop_->metrics().gain_decisions) {
      s.gain_decisions[kind] = d.count;
      s.gain_decision_seconds[kind] = d.total_s;
    }
  }
  s.vehicles_by_road = {{"main", main_rows_}, {"ramp", ramp_rows_}, {"other", 0}};
  if (simulation_) {
    const auto all = static_cast<std::int64_t>(simulation_->Current().vehicles.size());
    s.vehicles_by_road["other"] = std::max<std::int64_t>(0, all - main_rows_ - ramp_rows_);
  }
  return s;
}

void RunService::OnStep(const std::vector<runtime::TrajectoryRow>& rows) {
  main_rows_ = 0;
  ramp_rows_ = 0;
  for (const runtime::TrajectoryRow& row : rows) {
    if (row.road == runtime::Road::kMain) ++main_rows_;
    if (row.road == runtime::Road::kRamp) ++ramp_rows_;
  }
  outputs_.OnStep(rows);
}

void RunService::OnMerge(const runtime::MergeRecord& record) {
  if (record.gain_status != "assigned" && record.gain_status != "least_violation") {
    AddError(At(record.actual_merge_time_s) + "no gains for the merge of " + record.vehicle + " (" +
             record.gain_status + (record.gain_message.empty() ? "" : ": ") + record.gain_message +
             ")");
  }
  outputs_.OnMerge(record);
}

}  // namespace mergemu::cli
