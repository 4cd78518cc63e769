#include "backends.hpp"
#include "process.hpp"

namespace mergemu::sumo {

const char* ToString(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidArgument:
      return "invalid_argument";
    case StatusCode::kLaunchFailed:
      return "launch_failed";
    case StatusCode::kSimulationEnded:
      return "simulation_ended";
    case StatusCode::kConnectionLost:
      return "connection_lost";
    case StatusCode::kClosed:
      return "closed";
  }
  return "unknown";
}

const char* ToString(CommandStatus status) {
  switch (status) {
    case CommandStatus::kOk:
      return "ok";
    case CommandStatus::kVanished:
      return "vanished";
    case CommandStatus::kInvalidArgument:
      return "invalid_argument";
    case CommandStatus::kNotRunning:
      return "not_running";
  }
  return "unknown";
}

std::string FindProgram(const std::string& name) { return detail::FindOnPath(name); }

OpenResult Launch(Backend backend, const LaunchOptions& options) {
  if (const auto error = options.Validate()) {
    return {{StatusCode::kInvalidArgument, error->Message()}, nullptr};
  }
  switch (backend) {
    case Backend::kLibtraci:
      return detail::LaunchLibtraci(options);
    case Backend::kLibsumo:
      return detail::LaunchLibsumo(options);
    case Backend::kTraciBatched:
      return detail::LaunchTraciBatched(options);
    case Backend::kFake:
      break;
  }
  return {{StatusCode::kInvalidArgument, "backend: expected libtraci, libsumo or traci-batched"},
          nullptr};
}

OpenResult Attach(const AttachOptions& options, const std::function<bool()>& stop_requested) {
  if (const auto error = options.Validate()) {
    return {{StatusCode::kInvalidArgument, error->Message()}, nullptr};
  }
  if (options.backend == Backend::kTraciBatched) {
    return detail::AttachTraciBatched(options, stop_requested);
  }
  return detail::AttachLibtraci(options, stop_requested);
}

}  // namespace mergemu::sumo
