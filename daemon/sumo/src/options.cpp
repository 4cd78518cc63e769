#include "mergemu/sumo/options.hpp"

#include <cmath>
#include <limits>

#include "mergemu/common/number.hpp"

namespace mergemu::sumo {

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
  return common::ValueNamed<Backend>(text);
}

std::optional<common::FieldError> LaunchOptions::Validate() const {
  if (binary.empty()) return common::Invalid("binary", binary, "a program name or path");
  if (config_file.empty()) return common::Invalid("config_file", config_file, "a .sumocfg path");
  // SUMO stores times in milliseconds: a step below 1 ms cannot be represented.
  if (!std::isfinite(step_length_s) || step_length_s < 0.001 || step_length_s > 10.0) {
    return common::Invalid("step_length_s", step_length_s, "a value in [0.001, 10]");
  }
  if (seed > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max())) {
    return common::Invalid("seed", seed, "an integer in [0, 2147483647] (SUMO's --seed is an int)");
  }
  if (!std::isfinite(collision_mingap_factor) || collision_mingap_factor < 0.0) {
    return common::Invalid("collision_mingap_factor", collision_mingap_factor,
                           "a finite value >= 0");
  }
  if (collision_action != "none" && collision_action != "warn" && collision_action != "teleport" &&
      collision_action != "remove") {
    return common::Invalid("collision_action", collision_action,
                           "one of none, warn, teleport, remove");
  }
  if (!std::isfinite(time_to_teleport_s)) {
    return common::Invalid("time_to_teleport_s", time_to_teleport_s, "a finite value");
  }
  if (end_time_s && (!std::isfinite(*end_time_s) || *end_time_s <= 0.0)) {
    return common::Invalid("end_time_s", *end_time_s, "a finite value > 0");
  }
  if (num_clients < 1 || num_clients > 64) {
    return common::Invalid("num_clients", num_clients, "an integer in [1, 64]");
  }
  if (client_order < 1) return common::Invalid("client_order", client_order, "an integer >= 1");
  if (!std::isfinite(connect_timeout_s) || connect_timeout_s <= 0.0 || connect_timeout_s > 3600.0) {
    return common::Invalid("connect_timeout_s", connect_timeout_s, "a value in (0, 3600]");
  }
  return std::nullopt;
}

std::optional<common::FieldError> AttachOptions::Validate() const {
  if (host.empty()) return common::Invalid("host", host, "a host name or address");
  if (port < 1 || port > 65535) return common::Invalid("port", port, "an integer in [1, 65535]");
  if (retries < 0 || retries > 10000) {
    return common::Invalid("retries", retries, "an integer in [0, 10000]");
  }
  if (!std::isfinite(retry_interval_s) || retry_interval_s < 0.0 || retry_interval_s > 60.0) {
    return common::Invalid("retry_interval_s", retry_interval_s, "a value in [0, 60]");
  }
  if (client_order < 1) return common::Invalid("client_order", client_order, "an integer >= 1");
  if (backend != Backend::kLibtraci && backend != Backend::kTraciBatched) {
    return common::Invalid("backend", std::string_view(ToString(backend)),
                           "libtraci or traci-batched (to attach)");
  }
  if (num_clients < 1 || num_clients > 64) {
    return common::Invalid("num_clients", num_clients, "an integer in [1, 64]");
  }
  if (!std::isfinite(handshake_timeout_s) || handshake_timeout_s <= 0.0 ||
      handshake_timeout_s > 600.0) {
    return common::Invalid("handshake_timeout_s", handshake_timeout_s, "a value in (0, 600]");
  }
  return std::nullopt;
}

std::vector<std::string> SumoArguments(const LaunchOptions& options,
                                       std::optional<int> remote_port) {
  std::vector<std::string> args{options.binary, "-c", options.config_file};
  args.insert(args.end(),
              {"--step-length", common::FormatNumber(options.step_length_s), "--seed",
               std::to_string(options.seed), "--step-method.ballistic",
               options.ballistic ? "true" : "false", "--collision.mingap-factor",
               common::FormatNumber(options.collision_mingap_factor), "--collision.action",
               options.collision_action, "--time-to-teleport",
               options.time_to_teleport_s > 0.0 ? common::FormatNumber(options.time_to_teleport_s)
                                                : std::string("-1"),
               // The co-simulation reads every step itself; SUMO's own progress
               // line per step only costs time.
               "--no-step-log", "true"});
  if (options.end_time_s)
    args.insert(args.end(), {"--end", common::FormatNumber(*options.end_time_s)});
  if (!options.sumo_warnings) args.insert(args.end(), {"--no-warnings", "true"});
  // In-process SUMO has no child output to redirect: its log file stands in.
  if (!remote_port && !options.output_file.empty()) {
    args.insert(args.end(), {"--log", options.output_file});
  }
  if (remote_port) {
    args.insert(args.end(), {"--remote-port", std::to_string(*remote_port), "--num-clients",
                             std::to_string(options.num_clients)});
  }
  args.insert(args.end(), options.extra_args.begin(), options.extra_args.end());
  return args;
}

}  // namespace mergemu::sumo
