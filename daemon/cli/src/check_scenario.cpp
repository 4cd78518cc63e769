// mergemu check-scenario: validates a network and a config without running the loop, and says
// what it found (docs/scenarios.md).
#include <cmath>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>

#include "args.hpp"
#include "commands.hpp"
#include "lines.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/runtime/describe_roads.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/sumo/scenario_files.hpp"
#include "mergemu/sumo/simulation.hpp"
#include "scenario_files.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

const std::vector<FlagSpec> kFlags = {
    {"config", "FILE",
     "the daemon config to check (default: built-in defaults, the Bronx scenario)"},
    {"backend", "NAME", "libtraci (default) or libsumo: how SUMO loads the network"},
};

constexpr const char* kHelp =
    "usage: mergemu check-scenario [--config FILE] [--backend libtraci|libsumo]\n\n"
    "Checks a scenario and a config without running the loop: the parameters, the .sumocfg and\n"
    "its route files (every vType no longer than the controller's L), the learned policy's\n"
    "weights against the controller (v* and the rest they were trained for), and, with SUMO\n"
    "loading the network, the roads: each edge found, one lane each, the edges chained, the\n"
    "merge edge downstream of both roads and the main road the straighter one through the merge\n"
    "junction. Prints what it found; exit 0 when the loop can run it, 2 with one line naming\n"
    "the field or edge when not, 1 when SUMO cannot load the network.\n\nflags:\n";

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

// "main_up (600.00 m, 1 lane) -> :merge_0 (7.50 m) -> ..." for a described chain.
std::string Chain(const std::vector<sumo::PathSegment>& segments) {
  std::string text;
  for (const sumo::PathSegment& s : segments) {
    text += (text.empty() ? "" : " -> ") + s.edge_id + " (" + Fixed(s.length_m, 2) + " m";
    if (!s.internal) text += ", " + std::to_string(s.lanes) + (s.lanes == 1 ? " lane" : " lanes");
    text += ")";
  }
  return text;
}

// The vTypes of every route file, each no longer than L; ConfigError naming the file otherwise.
void CheckVehicleTypes(const std::string& sumocfg, double min_spacing_m, std::ostream& out) {
  sumo::SumocfgFiles files;
  std::string message;
  if (!sumo::ReadSumocfg(sumocfg, &files, &message)) {
    throw config::ConfigError("scenario.sumocfg", "\"" + sumocfg + "\"",
                              "a readable SUMO configuration (" + message + ")");
  }
  out << "  network   " << files.net_file << "\n";
  std::vector<std::string> sources = files.route_files;
  sources.insert(sources.end(), files.additional_files.begin(), files.additional_files.end());
  int types = 0;
  for (const std::string& file : sources) {
    std::vector<sumo::VehicleTypeInfo> found;
    if (!sumo::ReadVehicleTypes(file, &found, &message)) {
      throw config::ConfigError("scenario.sumocfg", "\"" + sumocfg + "\"",
                                "readable route files (" + message + ")");
    }
    for (const sumo::VehicleTypeInfo& t : found) {
      ++types;
      out << "  vType     " << t.id << ": length " << Fixed(t.length_m, 2) << " m"
          << (t.length_given ? "" : " (SUMO's default)") << " (" << file << ")\n";
      if (t.length_m > min_spacing_m) {
        std::ostringstream value;
        value << t.length_m;
        throw config::ConfigError(
            file + ": vType \"" + t.id + "\" length", value.str(),
            "at most controller.min_spacing_m = L = " + Fixed(min_spacing_m, 2) +
                " m (the controller's state space has every gap above L, front to front)");
      }
    }
  }
  if (types == 0) {
    out << "  vType     none declared: SUMO's default car, 5.00 m (L = " << Fixed(min_spacing_m, 2)
        << " m)\n";
    if (min_spacing_m < 5.0) {
      throw config::ConfigError("controller.min_spacing_m", Fixed(min_spacing_m, 2),
                                "at least SUMO's default vehicle length 5 m (no vType declared)");
    }
  }
}

// The learned policy's weights against the run's parameters (as `run` checks them).
void CheckGain(config::Config& cfg, const std::optional<fs::path>& config_dir, std::ostream& out) {
  coordinator::GainPolicyParams& gain = cfg.coordinator.gain;
  const bool raw = gain.policy == coordinator::GainPolicyKind::kLearnedRaw;
  if (gain.policy != coordinator::GainPolicyKind::kLearned && !raw) {
    out << "  gain      "
        << (gain.policy == coordinator::GainPolicyKind::kFixed
                ? "fixed mu = " + Fixed(gain.fixed_mu, 3)
                : std::string("optimal (seed eq. 8 at every merge)"))
        << "\n";
    return;
  }
  gain.weights = ResolvePath(gain.weights, config_dir);
  const config::NetworkSet set = config::LoadNetworkSet(gain.weights);
  config::CheckTrainedFor(set, cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                          cfg.optimizer);
  const config::NetTrainedFor& trained = set.trained_for();
  out << "  gain      " << (raw ? "learned-raw (uncertified), " : "learned (certified), ")
      << gain.weights
      << (set.ensemble ? " (an ensemble of " + std::to_string(set.members.size()) + ")" : "")
      << ": trained for v* = " << Fixed(trained.controller.desired_speed_mps, 2)
      << " m/s, L = " << Fixed(trained.controller.min_spacing_m, 2) << " m, bounds ["
      << Fixed(trained.acceleration_bounds.min_mps2, 2) << ", "
      << Fixed(trained.acceleration_bounds.max_mps2, 2)
      << "] m/s^2: the run's parameters match\n";
}

}  // namespace

int RunCheckScenario(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  config::Config cfg = ConfigFromArgs(args);
  std::optional<fs::path> config_dir;
  if (const auto file = args.Get("config")) config_dir = fs::absolute(*file).parent_path();
  if (const auto backend = args.Get("backend")) {
    const auto parsed = sumo::ParseBackend(*backend);
    if (!parsed) throw UsageError("--backend = " + *backend + ": expected libtraci or libsumo");
    cfg.sumo.backend = *parsed;
  }
  const runtime::RuntimeParams params{cfg.controller, cfg.coordinator, cfg.scenario.road, cfg.loop};
  config::ThrowIfInvalid(params.Validate(), "");
  cfg.sumo.launch.config_file = FindScenario(cfg.scenario, config_dir);
  std::ostream& out = io.out;
  out << "mergemu check-scenario: " << cfg.scenario.name << "\n"
      << "  sumocfg   " << cfg.sumo.launch.config_file << "\n";
  CheckVehicleTypes(cfg.sumo.launch.config_file, cfg.controller.min_spacing_m, out);
  CheckGain(cfg, config_dir, out);

  // SUMO loads the network (no step is taken) and describes the two roads.
  cfg.sumo.launch.sumo_warnings = false;
  sumo::OpenResult opened = sumo::Launch(cfg.sumo.backend, cfg.sumo.launch);
  if (!opened.status.Ok()) {
    io.err << "mergemu check-scenario: " << opened.status.message << "\n";
    return opened.status.code == sumo::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
  }
  runtime::DescribedRoads roads;
  const sumo::Status described = runtime::DescribeRoads(*opened.simulation, params.road, &roads);
  (void)opened.simulation->Close();
  if (!roads.main.empty()) out << "  main road " << Chain(roads.main) << "\n";
  if (!roads.ramp.empty()) out << "  ramp      " << Chain(roads.ramp) << "\n";
  if (!described.Ok()) {
    io.err << "mergemu check-scenario: " << described.message << "\n";
    return described.code == sumo::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
  }
  const runtime::RoadMap& map = *roads.map;
  const double ramp_before = map.ramp_merge_point_m();
  out << "  merge     at the start of " << params.road.merge_edge << ": "
      << Fixed(map.main_merge_point_m(), 2) << " m along the main road, " << Fixed(ramp_before, 2)
      << " m along the ramp; the main road turns " << Fixed(map.main_turn_deg(), 1)
      << " deg into it, the ramp " << Fixed(map.ramp_turn_deg(), 1) << " deg\n";
  const coordinator::PlannerParams& planner = cfg.coordinator.planner;
  if (ramp_before < planner.ramp_zone_length_m) {
    out << "  note      the ramp (" << Fixed(ramp_before, 2)
        << " m) is shorter than the control zone (coordinator.planner.ramp_zone_length_m = "
        << Fixed(planner.ramp_zone_length_m, 2) << " m): ramp vehicles are planned from "
        << "where they enter\n";
  }
  if (ramp_before < cfg.loop.hold_distance_m) {
    out << "  note      the ramp is shorter than loop.hold_distance_m ("
        << Fixed(cfg.loop.hold_distance_m, 2)
        << " m): an unplanned vehicle is held at hold_margin_m before the merge point\n";
  }
  out << "ok: the loop can run this scenario\n";
  return kExitOk;
}

}  // namespace mergemu::cli
