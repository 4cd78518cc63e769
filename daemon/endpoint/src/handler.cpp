#include "mergemu/endpoint/handler.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <string_view>

#include <nlohmann/json.hpp>

#include "mergemu/common/number.hpp"

namespace mergemu::endpoint {
namespace {

using nlohmann::json;

constexpr const char* kPrometheusType = "text/plain; version=0.0.4; charset=utf-8";

// Request targets and SUMO's vehicle ids need not be UTF-8; dump() would throw on them, so bytes
// that are not UTF-8 are written as U+FFFD.
std::string Dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// JSON has no NaN or infinity; a gain or rate that is not a number is reported as null.
json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

HandlerResult Error(int status, const std::string& message) {
  return {ErrorResponse(status, message), std::nullopt};
}

HandlerResult Ok(const json& body, std::optional<ControlAction> action = std::nullopt) {
  return {Response{200, "application/json", Dump(body) + "\n", ""}, action};
}

json StatusJson(const DaemonState& s) {
  json mu = json::object();
  for (const auto& [vehicle, value] : s.mu_by_vehicle) mu[vehicle] = Number(value);
  return json{{"time_s", Number(s.time_s)},
              {"steps_per_second", Number(s.steps_per_second)},
              {"vehicles_by_road", s.vehicles_by_road},
              {"merges", s.merges},
              {"mu_by_vehicle", mu},
              {"policy", s.policy},
              {"last_errors", s.last_errors},
              {"paused", s.paused},
              {"learned_available", s.learned_unavailable.empty()}};
}

// Prometheus label values escape backslash, double quote and line feed.
std::string Label(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '\\')
      out += "\\\\";
    else if (c == '"')
      out += "\\\"";
    else if (c == '\n')
      out += "\\n";
    else
      out += c;
  }
  return out;
}

std::string Sample(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

void Family(std::ostringstream& out, const char* name, const char* type, const char* help) {
  out << "# HELP " << name << ' ' << help << "\n# TYPE " << name << ' ' << type << '\n';
}

// A histogram family: cumulative buckets by upper bound ("le", shortest round-trip form),
// then +Inf, _sum and _count.
void Histogram(std::ostringstream& out, const char* name, const char* help,
               const LatencyBuckets& h) {
  Family(out, name, "histogram", help);
  const std::size_t n = std::min(h.upper_bounds_s.size(), h.cumulative_counts.size());
  for (std::size_t i = 0; i < n; ++i) {
    std::ostringstream le;
    le.precision(6);
    le << h.upper_bounds_s[i];
    out << name << "_bucket{le=\"" << le.str() << "\"} " << h.cumulative_counts[i] << '\n';
  }
  out << name << "_bucket{le=\"+Inf\"} " << h.count << '\n';
  out << name << "_sum " << Sample(h.sum_s) << '\n';
  out << name << "_count " << h.count << '\n';
}

// How the merges' gains were decided, and the time it took, by decision kind.
void GainDecisionFamilies(std::ostringstream& out, const DaemonState& s) {
  Family(out, "mergemu_gain_decisions_total", "counter",
         "Gain decisions of the merges written so far, by how they were made.");
  for (const auto& [kind, count] : s.gain_decisions)
    out << "mergemu_gain_decisions_total{decision=\"" << Label(kind) << "\"} " << count << '\n';
  Family(out, "mergemu_gain_decision_seconds_total", "counter",
         "Wall time spent on those gain decisions, by how they were made.");
  for (const auto& [kind, seconds] : s.gain_decision_seconds) {
    out << "mergemu_gain_decision_seconds_total{decision=\"" << Label(kind) << "\"} "
        << Sample(seconds) << '\n';
  }
}

std::string MetricsText(const DaemonState& s) {
  std::ostringstream out;
  Family(out, "mergemu_simulation_time_seconds", "gauge", "Simulation clock.");
  out << "mergemu_simulation_time_seconds " << Sample(s.time_s) << '\n';
  Family(out, "mergemu_steps_per_second", "gauge", "Simulation steps per wall-clock second.");
  out << "mergemu_steps_per_second " << Sample(s.steps_per_second) << '\n';
  Family(out, "mergemu_vehicles", "gauge", "Vehicles in the network by road.");
  for (const auto& [road, count] : s.vehicles_by_road)
    out << "mergemu_vehicles{road=\"" << Label(road) << "\"} " << count << '\n';
  Family(out, "mergemu_merges_total", "counter", "Ramp vehicles merged so far.");
  out << "mergemu_merges_total " << s.merges << '\n';
  Family(out, "mergemu_vehicle_mu", "gauge", "Current controller gain mu of each vehicle.");
  for (const auto& [vehicle, mu] : s.mu_by_vehicle)
    out << "mergemu_vehicle_mu{vehicle=\"" << Label(vehicle) << "\"} " << Sample(mu) << '\n';
  Family(out, "mergemu_policy_info", "gauge", "The gain policy in use (value always 1).");
  out << "mergemu_policy_info{policy=\"" << Label(s.policy) << "\"} 1\n";
  Family(out, "mergemu_paused", "gauge", "1 while the control loop is paused.");
  out << "mergemu_paused " << (s.paused ? 1 : 0) << '\n';
  Family(out, "mergemu_recent_errors", "gauge", "Errors held in the status's last_errors.");
  out << "mergemu_recent_errors " << s.last_errors.size() << '\n';
  Histogram(out, "mergemu_step_latency_seconds",
            "Wall time of each control step, Simulation::Step() included.", s.step_latency);
  GainDecisionFamilies(out, s);
  return out.str();
}

// Compares in time independent of where the strings first differ.
bool SameToken(std::string_view a, std::string_view b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i)
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  return diff == 0;
}

// Nullopt when the request may mutate; otherwise the 401 or 403 to send.
std::optional<HandlerResult> CheckToken(const Request& request, const HandlerOptions& options) {
  if (options.token.empty()) return std::nullopt;
  const auto field = request.headers.find("authorization");
  if (field == request.headers.end()) return Error(401, "Authorization: Bearer <token> required");
  constexpr std::string_view kScheme = "Bearer ";
  const std::string_view value = field->second;
  if (value.substr(0, kScheme.size()) != kScheme ||
      !SameToken(value.substr(kScheme.size()), options.token)) {
    return Error(403, "wrong token");
  }
  return std::nullopt;
}

// The body of POST /policy: exactly {"policy": "fixed", "mu": M} with M finite and positive and
// in the state's range, or {"policy": "learned"} (when available) / {"policy": "optimal"}.
// A JSON value as quoted in an answer: at most kShownBytes of it, so an answer never echoes a
// whole body.
std::string Shown(const json& value) {
  constexpr std::size_t kShownBytes = 60;
  std::string text = value.dump(-1, ' ', false, json::error_handler_t::replace);
  if (text.size() > kShownBytes) text = text.substr(0, kShownBytes) + "...";
  return text;
}

HandlerResult SetPolicy(const std::string& body, const DaemonState& state) {
  json doc;
  try {
    doc = json::parse(body);
  } catch (const json::out_of_range&) {
    // nlohmann reports a number beyond double (mu 1e309) as out_of_range.406.
    return Error(400, "body: expected numbers within the range of a double (one is out of range)");
  } catch (const json::exception&) {
    return Error(400, "body: expected a JSON object");
  }
  if (!doc.is_object()) return Error(422, "body = " + Shown(doc) + ": expected a JSON object");
  for (const auto& [key, value] : doc.items()) {
    if (key != "policy" && key != "mu")
      return Error(422, key + " = " + Shown(value) + ": expected no such field (policy, mu)");
  }
  const auto policy = doc.find("policy");
  if (policy == doc.end()) return Error(422, "policy: missing (fixed, learned or optimal)");
  if (!policy->is_string())
    return Error(422, "policy = " + Shown(*policy) + ": expected fixed, learned or optimal");
  const std::string name = policy->get<std::string>();
  ControlAction action{ActionKind::kSetPolicy};
  const auto mu = doc.find("mu");
  if (name == "fixed") {
    if (mu == doc.end()) return Error(422, "mu: missing (the fixed policy's gain)");
    if (!mu->is_number() || !std::isfinite(mu->get<double>()) || mu->get<double>() <= 0.0)
      return Error(422, "mu = " + Shown(*mu) + ": expected a finite number > 0");
    if (mu->get<double>() < state.fixed_mu_min || mu->get<double>() > state.fixed_mu_max) {
      // The bounds in their shortest exact form (0.05, not 0.050000000000000003).
      return Error(422, "mu = " + Shown(*mu) + ": expected a gain in [" +
                            common::FormatNumber(state.fixed_mu_min) + ", " +
                            common::FormatNumber(state.fixed_mu_max) + "]");
    }
    action.policy = PolicyKind::kFixed;
    action.fixed_mu = mu->get<double>();
  } else if (name == "learned" || name == "learned-raw" || name == "optimal") {
    if (mu != doc.end())
      return Error(422, "mu = " + Shown(*mu) + ": expected no mu with policy " + name);
    action.policy = name == "learned"       ? PolicyKind::kLearned
                    : name == "learned-raw" ? PolicyKind::kLearnedRaw
                                            : PolicyKind::kOptimal;
    if (action.policy != PolicyKind::kOptimal && !state.learned_unavailable.empty())
      return Error(409,
                   "policy = \"" + name + "\": unavailable (" + state.learned_unavailable + ")");
  } else {
    return Error(
        422, "policy = " + Shown(*policy) + ": expected fixed, learned, learned-raw or optimal");
  }
  json reply{{"accepted", "policy"}, {"policy", name}};
  if (action.policy == PolicyKind::kFixed) reply["mu"] = action.fixed_mu;
  return Ok(reply, action);
}

struct Route {
  std::string_view path;
  std::string_view method;
};

constexpr Route kRoutes[] = {{"/status", "GET"}, {"/metrics", "GET"}, {"/policy", "POST"},
                             {"/pause", "POST"}, {"/resume", "POST"}, {"/stop", "POST"}};

}  // namespace

const char* ToString(ActionKind kind) {
  switch (kind) {
    case ActionKind::kSetPolicy:
      return "policy";
    case ActionKind::kPause:
      return "pause";
    case ActionKind::kResume:
      return "resume";
    case ActionKind::kStop:
      return "stop";
  }
  return "unknown";
}

const char* ToString(PolicyKind kind) {
  switch (kind) {
    case PolicyKind::kFixed:
      return "fixed";
    case PolicyKind::kLearned:
      return "learned";
    case PolicyKind::kOptimal:
      return "optimal";
    case PolicyKind::kLearnedRaw:
      return "learned-raw";
  }
  return "unknown";
}

Response ErrorResponse(int status, const std::string& message) {
  return Response{status, "application/json", Dump(json{{"error", message}}) + "\n", ""};
}

HandlerResult HandleRequest(const Request& request, const DaemonState& state,
                            const HandlerOptions& options) {
  if (request.target.empty() || request.target.front() != '/')
    return Error(400, "target: expected an absolute path");
  const std::string_view path =
      std::string_view(request.target).substr(0, request.target.find_first_of("?#"));
  const Route* route = nullptr;
  for (const Route& r : kRoutes) {
    if (r.path == path) route = &r;
  }
  if (route == nullptr) return Error(404, "no such path: " + std::string(path));
  // HEAD is not offered: a monitoring client gets the whole status or nothing.
  if (request.method != route->method) {
    HandlerResult result =
        Error(405, "method " + request.method + " not allowed on " + std::string(path) + " (" +
                       std::string(route->method) + ")");
    result.response.allow = route->method;
    return result;
  }
  if (path == "/status") return Ok(StatusJson(state));
  if (path == "/metrics") return {Response{200, kPrometheusType, MetricsText(state), ""}, {}};

  if (auto denied = CheckToken(request, options)) return *denied;
  if (path == "/policy") return SetPolicy(request.body, state);
  const ActionKind kind = path == "/pause"    ? ActionKind::kPause
                          : path == "/resume" ? ActionKind::kResume
                                              : ActionKind::kStop;
  return Ok(json{{"accepted", ToString(kind)}}, ControlAction{kind});
}

}  // namespace mergemu::endpoint
