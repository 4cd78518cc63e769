// The service side of `mergemu run` (docs/service.md): SIGINT/SIGTERM/SIGHUP, and the status and
// control endpoint when enabled. Everything runs on the control loop's thread between steps:
// BetweenSteps() polls the io_context that carries the signal_set and the HTTP server, applies
// the control actions the requests asked for (policy switch, pause, resume, stop) and, while
// paused, waits in PollFor so no step is taken. The daemon's state for GET /status is built
// from the loop, the simulation and the rows of the last step only when a request needs it.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>

#include "mergemu/config/endpoint_json.hpp"
#include "mergemu/endpoint/server.hpp"
#include "mergemu/runtime/control_loop.hpp"
#include "mergemu/runtime/switchable_policy.hpp"

namespace mergemu::cli {

class RunService final : public runtime::RunObserver {
 public:
  // Binds the endpoint when enabled (throws boost::system::system_error when it cannot) and
  // starts waiting for SIGINT, SIGTERM and SIGHUP. `policy` and `outputs` must outlive the service.
  RunService(const config::EndpointConfig& endpoint, runtime::SwitchableGainPolicy& policy,
             runtime::RunObserver& outputs);
  ~RunService() override;
  RunService(const RunService&) = delete;
  RunService& operator=(const RunService&) = delete;

  // "http://127.0.0.1:PORT" when the endpoint listens; empty otherwise.
  [[nodiscard]] std::string address() const;

  // Called by ControlLoop::Run before every step (after Attach). False: stop now.
  [[nodiscard]] bool BetweenSteps();
  // Polls the signals and the endpoint once, outside a step (while attaching to SUMO); true once
  // a stop was asked for.
  [[nodiscard]] bool StopRequested();
  // The loop and simulation the status describes; set once both exist.
  void Attach(const runtime::ControlLoop& loop, const sumo::Simulation& simulation);

  // Answers the responses still being written (the one to POST /stop) and closes the endpoint.
  void Shutdown();

  [[nodiscard]] bool stopped() const { return !stop_reason_.empty(); }
  // "stopped by SIGTERM" (SIGINT, SIGHUP), "stopped by POST /stop"; empty when not stopped.
  [[nodiscard]] const std::string& stop_reason() const { return stop_reason_; }
  [[nodiscard]] const endpoint::ServerStats* server_stats() const;
  // Wall time spent serving between steps (not counting the waits while paused).
  [[nodiscard]] double serving_wall_s() const { return serving_wall_s_; }

  // RunObserver: counts the rows for the status, keeps the errors, then passes them on.
  void OnStep(const std::vector<runtime::TrajectoryRow>& rows) override;
  void OnMerge(const runtime::MergeRecord& record) override;

 private:
  void WaitForSignal();
  void OnSignal(int number);
  void Apply(const std::vector<endpoint::ControlAction>& actions);
  void AddError(const std::string& message);
  void NoteCounterChanges();
  [[nodiscard]] endpoint::DaemonState State() const;
  [[nodiscard]] double StepsPerSecond() const;

  runtime::SwitchableGainPolicy& policy_;
  runtime::RunObserver& outputs_;
  std::unique_ptr<endpoint::Server> server_;
  std::unique_ptr<boost::asio::io_context> own_io_;  // Without an endpoint, for the signals.
  std::unique_ptr<boost::asio::signal_set> signals_;
  const runtime::ControlLoop* loop_{nullptr};
  const sumo::Simulation* simulation_{nullptr};
  std::function<endpoint::DaemonState()> state_fn_;
  std::string host_;
  int signals_received_{0};
  std::string stop_reason_;
  bool paused_{false};
  double serving_wall_s_{0.0};
  std::int64_t main_rows_{0};
  std::int64_t ramp_rows_{0};
  std::deque<std::string> errors_;
  runtime::RunMetrics seen_;  // The counters already turned into errors.
  std::deque<std::chrono::steady_clock::time_point> step_times_;
  std::chrono::steady_clock::time_point next_poll_{};  // BetweenSteps polls from then on.
};

}  // namespace mergemu::cli
