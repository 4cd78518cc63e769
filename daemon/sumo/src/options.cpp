#include "mergemu/sumo/options.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include "mergemu/model/field_error.hpp"

namespace mergemu::sumo {
namespace {

template <typename T>
bool Fail(std::string* message, const char* field, const T& value, const char* expected) {
  return model::FailField(message, field, value, expected);
}

// The shortest text that reads back as the same double (0.1 stays "0.1").
std::string Number(double value) {
  char text[32];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return std::string(text, result.ptr);
}

}  // namespace

const char* ToString(Backend backend) {
  switch (backend) {
    case Backend::kLibtraci:
      return "libtraci";
    case Backend::kLibsumo:
      return "libsumo";
    case Backend::kTraciBatched:
      return "traci-batched";
    case Backend::kFake:
      return "fake";
  }
  return "unknown";
}

std::optional<Backend> ParseBackend(std::string_view text) {
  if (text == "libtraci") return Backend::kLibtraci;
  if (text == "libsumo") return Backend::kLibsumo;
  if (text == "traci-batched") return Backend::kTraciBatched;
  return std::nullopt;
}

bool LaunchOptions::IsValid(std::string* message) const {
  if (sumo_binary.empty()) return Fail(message, "sumo_binary", "\"\"", "a program name or path");
  if (config_file.empty()) return Fail(message, "config_file", "\"\"", "a .sumocfg path");
  // SUMO stores times in milliseconds: a step below 1 ms cannot be represented.
  if (!std::isfinite(step_length_s) || step_length_s < 0.001 || step_length_s > 10.0) {
    return Fail(message, "step_length_s", step_length_s, "a value in [0.001, 10]");
  }
  if (seed > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
    return Fail(message, "seed", seed, "an integer in [0, 2147483647] (SUMO's --seed is an int)");
  }
  if (!std::isfinite(collision_mingap_factor) || collision_mingap_factor < 0.0) {
    return Fail(message, "collision_mingap_factor", collision_mingap_factor, "a finite value >= 0");
  }
  if (collision_action != "none" && collision_action != "warn" && collision_action != "teleport" &&
      collision_action != "remove") {
    return Fail(message, "collision_action", "\"" + collision_action + "\"",
                "one of none, warn, teleport, remove");
  }
  if (!std::isfinite(time_to_teleport_s)) {
    return Fail(message, "time_to_teleport_s", time_to_teleport_s, "a finite value");
  }
  if (end_time_s && (!std::isfinite(*end_time_s) || *end_time_s <= 0.0)) {
    return Fail(message, "end_time_s", *end_time_s, "a finite value > 0");
  }
  if (num_clients < 1 || num_clients > 64) {
    return Fail(message, "num_clients", num_clients, "an integer in [1, 64]");
  }
  if (client_order < 1) return Fail(message, "client_order", client_order, "an integer >= 1");
  if (!std::isfinite(connect_timeout_s) || connect_timeout_s <= 0.0 || connect_timeout_s > 3600.0) {
    return Fail(message, "connect_timeout_s", connect_timeout_s, "a value in (0, 3600]");
  }
  return true;
}

bool AttachOptions::IsValid(std::string* message) const {
  if (host.empty()) return Fail(message, "host", "\"\"", "a host name or address");
  if (port < 1 || port > 65535) return Fail(message, "port", port, "an integer in [1, 65535]");
  if (retries < 0 || retries > 10000) {
    return Fail(message, "retries", retries, "an integer in [0, 10000]");
  }
  if (!std::isfinite(retry_interval_s) || retry_interval_s < 0.0 || retry_interval_s > 60.0) {
    return Fail(message, "retry_interval_s", retry_interval_s, "a value in [0, 60]");
  }
  if (client_order < 1) return Fail(message, "client_order", client_order, "an integer >= 1");
  if (backend != Backend::kLibtraci && backend != Backend::kTraciBatched) {
    return Fail(message, "backend", ToString(backend), "libtraci or traci-batched (to attach)");
  }
  if (num_clients < 1 || num_clients > 64) {
    return Fail(message, "num_clients", num_clients, "an integer in [1, 64]");
  }
  if (!std::isfinite(handshake_timeout_s) || handshake_timeout_s <= 0.0 ||
      handshake_timeout_s > 600.0) {
    return Fail(message, "handshake_timeout_s", handshake_timeout_s, "a value in (0, 600]");
  }
  return true;
}

std::vector<std::string> SumoArguments(const LaunchOptions& options,
                                       std::optional<int> remote_port) {
  std::vector<std::string> args{options.sumo_binary, "-c", options.config_file};
  args.insert(
      args.end(),
      {"--step-length", Number(options.step_length_s), "--seed", std::to_string(options.seed),
       "--step-method.ballistic", options.ballistic ? "true" : "false", "--collision.mingap-factor",
       Number(options.collision_mingap_factor), "--collision.action", options.collision_action,
       "--time-to-teleport",
       options.time_to_teleport_s > 0.0 ? Number(options.time_to_teleport_s) : std::string("-1"),
       // The co-simulation reads every step itself; SUMO's own progress
       // line per step only costs time.
       "--no-step-log", "true"});
  if (options.end_time_s) args.insert(args.end(), {"--end", Number(*options.end_time_s)});
  if (!options.sumo_warnings) args.insert(args.end(), {"--no-warnings", "true"});
  // In-process SUMO has no child output to redirect: its log file stands in.
  if (!remote_port && !options.sumo_output_file.empty()) {
    args.insert(args.end(), {"--log", options.sumo_output_file});
  }
  if (remote_port) {
    args.insert(args.end(), {"--remote-port", std::to_string(*remote_port), "--num-clients",
                             std::to_string(options.num_clients)});
  }
  args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
  return args;
}

}  // namespace mergemu::sumo
