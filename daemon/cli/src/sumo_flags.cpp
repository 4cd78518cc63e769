#include "sumo_flags.hpp"

#include <cstdlib>
#include <filesystem>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::cli {
namespace {

// Ours and SUMO's option, without the dashes.
constexpr const char* kOutputs[] = {"fcd-output", "tripinfo-output", "emission-output"};

bool HasDisplay() {
  for (const char* name : {"DISPLAY", "WAYLAND_DISPLAY"}) {
    const char* value = std::getenv(name);
    if (value != nullptr && *value != '\0') return true;
  }
  return false;
}

}  // namespace

const std::vector<FlagSpec>& SumoFlagSpecs() {
  static const std::vector<FlagSpec> specs = {
      {"gui", "",
       "run sumo-gui (--start --quit-on-end) with vehicles coloured by role and shaded by mu"},
      {"fcd-output", "FILE", "SUMO's FCD output (positions, speeds each step) to FILE"},
      {"tripinfo-output", "FILE", "SUMO's tripinfo output (one record per finished trip) to FILE"},
      {"emission-output", "FILE", "SUMO's emission output (HBEFA, each step) to FILE"},
  };
  return specs;
}

void ApplySumoFlags(const Args& args, config::Config& cfg) {
  sumo::LaunchOptions& launch = cfg.sumo.launch;
  for (const char* flag : kOutputs) {
    const auto given = args.Get(flag);
    if (!given) continue;
    const std::string name = std::string("--") + flag + " = " + *given + ": expected ";
    if (cfg.sumo.attach) {
      throw UsageError(name +
                       "no output with sumo.attach (the running sumo's own options "
                       "decide its outputs)");
    }
    const std::filesystem::path path = std::filesystem::absolute(*given).lexically_normal();
    std::error_code error;
    if (!std::filesystem::is_directory(path.parent_path(), error)) {
      throw UsageError(name + "a file in an existing folder (" + path.parent_path().string() +
                       " does not exist)");
    }
    if (std::filesystem::is_directory(path, error)) throw UsageError(name + "a file, not a folder");
    // As SUMO's own option; the summary's config records it under sumo.extra_args.
    launch.extra_args.insert(launch.extra_args.end(), {std::string("--") + flag, path.string()});
  }
  if (!args.Has("gui")) return;
  if (cfg.sumo.backend == sumo::Backend::kLibsumo) {
    throw UsageError(
        "--gui = true: expected the libtraci or traci-batched backend (libsumo has no GUI)");
  }
  if (cfg.sumo.attach) {
    throw UsageError(
        "--gui = true: expected a launched sumo (with sumo.attach, start sumo-gui "
        "yourself)");
  }
  if (!HasDisplay()) {
    throw UsageError(
        "--gui = true: expected a display (DISPLAY is not set; run under xvfb-run, "
        "or without --gui)");
  }
  if (launch.binary == "sumo") launch.binary = "sumo-gui";
  // It starts at once and closes at the end, with no click.
  launch.extra_args.insert(launch.extra_args.end(), {"--start", "true", "--quit-on-end", "true"});
}

}  // namespace mergemu::cli
