// The daemon's status and control endpoint, its pure part: a request (method, target, body,
// headers) and a snapshot of the daemon's state in, a response and at most one control action
// out. No socket and no clock here; server.hpp carries requests to it from HTTP connections.
//
// Routes:
//   GET  /status   JSON snapshot of DaemonState
//   GET  /metrics  Prometheus text exposition format 0.0.4
//   POST /policy   {"policy": "fixed", "mu": 0.5} | {"policy": "learned"} | {"policy": "optimal"}
//                  | {"policy": "learned-raw"} (the network uncertified)
//   POST /pause, POST /resume, POST /stop   (empty body, or any body: it is ignored)
// Errors: 400 malformed target or JSON, 401 missing token, 403 wrong token, 404 unknown path,
// 405 wrong method (with Allow), 409 a policy the daemon cannot offer now (the learned one
// without a network), 422 well-formed JSON that is not a valid policy request. The
// server adds 400 for malformed HTTP, 413 for bodies and 431 for headers over the limit, and
// closes a connection whose request is not complete within the read timeout (no 408).
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace mergemu::endpoint {

// A latency histogram in Prometheus' form: the samples at or below each upper bound (s),
// increasing, and the count and sum of all of them.
struct LatencyBuckets {
  std::vector<double> upper_bounds_s;
  std::vector<std::uint64_t> cumulative_counts;
  std::uint64_t count{0};
  double sum_s{0.0};
};

// What the control loop knows after a step; built by the run loop, read by the handler.
struct DaemonState {
  double time_s{0.0};                                    // Simulation clock.
  double steps_per_second{0.0};                          // Wall-clock step rate.
  std::map<std::string, std::int64_t> vehicles_by_road;  // "main", "ramp", "other" -> count.
  std::int64_t merges{0};                                // Merges so far.
  std::map<std::string, double> mu_by_vehicle;           // Current gain of each driven vehicle.
  std::string policy;                                    // e.g. "fixed:0.5", "learned".
  std::vector<std::string> last_errors;                  // Most recent last.
  bool paused{false};
  // What POST /policy may choose: a fixed gain in [fixed_mu_min, fixed_mu_max] (else 422), the
  // learned network unless learned_unavailable says why not (then 409).
  double fixed_mu_min{0.0};
  double fixed_mu_max{std::numeric_limits<double>::infinity()};
  std::string learned_unavailable;
  LatencyBuckets step_latency;  // Every control step, Simulation::Step() included.
  // The gain decisions of the merges written so far, by how they were made ("network",
  // "refined", "optimiser", "baseline", "fixed", "none"): how many and their summed wall time.
  std::map<std::string, std::int64_t> gain_decisions;
  std::map<std::string, double> gain_decision_seconds;
};

enum class PolicyKind { kFixed, kLearned, kOptimal, kLearnedRaw };

enum class ActionKind { kSetPolicy, kPause, kResume, kStop };

// A request the control loop must carry out before its next step.
struct ControlAction {
  ActionKind kind{ActionKind::kPause};
  PolicyKind policy{PolicyKind::kFixed};                      // kSetPolicy only.
  double fixed_mu{std::numeric_limits<double>::quiet_NaN()};  // kSetPolicy with kFixed only.

  friend bool operator==(const ControlAction&, const ControlAction&) = default;
};

[[nodiscard]] const char* ToString(ActionKind kind);
[[nodiscard]] const char* ToString(PolicyKind kind);

struct Request {
  std::string method;  // "GET", "POST", ... as sent.
  std::string target;  // Origin form: "/status", "/status?x=1".
  std::string body;
  std::map<std::string, std::string> headers;  // Field names in lower case.
};

struct Response {
  int status{200};
  std::string content_type{"application/json"};
  std::string body;
  std::string allow;  // The Allow field of a 405; empty otherwise.
};

struct HandlerResult {
  Response response;
  std::optional<ControlAction> action;
};

struct HandlerOptions {
  // When not empty, every mutating request (POST) must carry "Authorization: Bearer <token>":
  // 401 without the field, 403 with another token. Required when the server binds to a
  // non-loopback address (EndpointParams::Validate).
  std::string token;
};

// The response to `request` given the daemon's `state`. Never throws on any input.
[[nodiscard]] HandlerResult HandleRequest(const Request& request, const DaemonState& state,
                                          const HandlerOptions& options);

// The 4xx the server sends for a request it could not parse; the same JSON error shape as the
// handler's.
[[nodiscard]] Response ErrorResponse(int status, const std::string& message);

}  // namespace mergemu::endpoint
