#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>

#include <boost/system/system_error.hpp>

#include "args.hpp"
#include "commands.hpp"
#include "demand_flags.hpp"
#include "lines.hpp"
#include "mergemu/common/fnv1a.hpp"
#include "mergemu/common/number.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/demand.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/config/output_set.hpp"
#include "mergemu/config/run_json.hpp"
#include "mergemu/config/trajectories_csv.hpp"
#include "mergemu/config/zones_io.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/git_revision.hpp"
#include "mergemu/runtime/control_loop.hpp"
#include "mergemu/runtime/network_policy.hpp"
#include "mergemu/runtime/run_session.hpp"
#include "mergemu/runtime/switchable_policy.hpp"
#include "progress.hpp"
#include "run_service.hpp"
#include "scenario_files.hpp"
#include "sumo_flags.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

const std::vector<FlagSpec> kRunFlags = {
    {"config", "FILE", "the daemon config (default: built-in defaults, the Bronx scenario)"},
    {"backend", "NAME",
     "libtraci (a sumo process over TraCI), libsumo (in process) or traci-batched (a sumo "
     "process, one TraCI round trip a step)"},
    {"policy", "NAME",
     "gain policy at each merge: fixed, learned (certified), learned-raw or optimal"},
    {"mu", "M", "the fixed policy's gain (implies --policy fixed unless --policy is given)"},
    {"seed", "S",
     "seed of SUMO, of the terminal-speed draws and of which vehicles are controlled; recorded "
     "in the summary"},
    {"penetration", "P",
     "share of vehicles controlled, in [0, 1] (loop.penetration; the others drive SUMO's own "
     "car-following model)"},
    {"command-delay", "STEPS",
     "apply each command this many control steps after it is issued, in [0, 1000] "
     "(loop.command_delay_steps; 0: none)"},
    {"duration", "SECONDS", "simulated time to run"},
    {"out", "DIR", "output directory (trajectories.csv, merges.jsonl, summary.json)"},
    {"weights", "FILE", "the mu network's weights (learned policy)"},
    {"no-trajectories", "", "do not write trajectories.csv"},
    {"record-zones", "FILE",
     "write every zone state a gain was assigned for to FILE (JSON Lines, for mergemu dataset "
     "--from)"},
    {"main-flow", "VPS",
     "main-road Poisson rate in veh/s (demand.main_flow_vps; sparse 0.2, moderate 0.3, peak "
     "0.4-0.5)"},
    {"ramp-flow", "VPS", "ramp Poisson rate in veh/s (demand.ramp_flow_vps; Bronx default 0.08)"},
    {"quiet", "", "no progress bar and no closing summary"},
    {"listen", "HOST:PORT",
     "serve the status and control endpoint there (port 0: an ephemeral one; docs/service.md)"},
};

// The run's own flags and those that reach SUMO (sumo_flags.hpp).
const std::vector<FlagSpec> kFlags = [] {
  std::vector<FlagSpec> all = kRunFlags;
  all.insert(all.end(), SumoFlagSpecs().begin(), SumoFlagSpecs().end());
  return all;
}();

constexpr const char* kHelp =
    "usage: mergemu run [--config FILE] [--backend libtraci|libsumo|traci-batched]\n"
    "                   [--policy fixed|learned|learned-raw|optimal] [--mu M] [--seed S]\n"
    "                   [--duration SECONDS] [--out DIR] [--weights FILE]\n"
    "                   [--main-flow VPS] [--ramp-flow VPS] [--listen HOST:PORT] [--gui] "
    "[--fcd-output FILE]\n"
    "                   [--tripinfo-output FILE] [--emission-output FILE] [--record-zones FILE]\n\n"
    "Co-simulates with SUMO headless: main-road vehicles driven by the bidirectional cruise\n"
    "controller, ramp vehicles merged on cubic plans, gains reassigned at every merge by the\n"
    "policy. Flags override the config. Writes DIR/trajectories.csv, DIR/merges.jsonl and\n"
    "DIR/summary.json (and DIR/routes.rou.xml, the route file SUMO ran, when --main-flow,\n"
    "--ramp-flow or the config's demand section set a rate) as one set: into a staging folder "
    "beside DIR, which then replaces DIR\n"
    "whole (no output of an earlier run stays); DIR.lock refuses a second run into DIR. A run\n"
    "that stops early is kept and marked complete: false.\n"
    "SIGINT, SIGTERM or SIGHUP finish the current step and stop in order; a second one exits\n"
    "at once (DIR keeps its previous set). --listen (or the config's endpoint section) serves\n"
    "GET /status, GET /metrics, POST /policy, /pause, /resume, /stop between steps and prints\n"
    "'mergemu run: listening on http://HOST:PORT' to stderr.\n"
    "Exit codes: 0 complete, 1 failure, 2 bad config or flags, 3 SUMO lost mid-run or the attached "
    "peer is not SUMO.\n\nflags:\n";

constexpr int kExitSimulationLost = 3;

// Writes the loop's rows and records as they come, into temporary files renamed at the end.
class OutputWriter final : public runtime::RunObserver {
 public:
  OutputWriter(const fs::path& dir, bool trajectories) : merges_((dir / "merges.jsonl").string()) {
    if (trajectories) {
      trajectories_ = std::make_unique<config::AtomicFile>((dir / "trajectories.csv").string());
      config::WriteTrajectoriesHead(trajectories_->stream());
    }
  }
  void OnStep(const std::vector<runtime::TrajectoryRow>& rows) override {
    if (!trajectories_) return;
    for (const auto& row : rows) config::WriteTrajectoryRow(trajectories_->stream(), row);
  }
  void OnMerge(const runtime::MergeRecord& record) override {
    merges_.stream() << config::ToJson(record).dump() << '\n';
    merge_records_.push_back(record);
  }
  void Commit() {
    if (trajectories_) trajectories_->Commit();
    merges_.Commit();
  }
  const std::vector<runtime::MergeRecord>& merges() const { return merge_records_; }

 private:
  std::unique_ptr<config::AtomicFile> trajectories_;
  config::AtomicFile merges_;
  std::vector<runtime::MergeRecord> merge_records_;
};

std::string Fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

coordinator::GainPolicyKind ParsePolicyFlag(const std::string& policy) {
  if (policy == "fixed") return coordinator::GainPolicyKind::kFixed;
  if (policy == "learned") return coordinator::GainPolicyKind::kLearned;
  if (policy == "optimal") return coordinator::GainPolicyKind::kOptimal;
  if (policy == "learned-raw") return coordinator::GainPolicyKind::kLearnedRaw;
  throw UsageError("--policy = " + policy + ": expected fixed, learned, learned-raw or optimal");
}

// A rate flag over the config's key; errors in the rate then name the flag.
void ApplyFlowFlag(const Args& args, const std::string& flag, std::optional<double>& rate,
                   std::string& source) {
  const auto text = args.Get(flag);
  if (!text) return;
  rate = ParseFlowFlag(flag, *text);
  source = "--" + flag;
}

// The flags over the config: each one given wins over the config's value. Returns how the
// demand's rates are to be named in errors (by the flags that set them).
config::DemandSources ApplyRunFlags(const Args& args, config::Config& cfg) {
  config::DemandSources sources;
  if (const auto backend = args.Get("backend")) {
    const auto parsed = sumo::ParseBackend(*backend);
    if (!parsed) {
      throw UsageError("--backend = " + *backend + ": expected libtraci, libsumo or traci-batched");
    }
    cfg.sumo.backend = *parsed;
    if (cfg.sumo.backend == sumo::Backend::kLibsumo) cfg.sumo.attach = false;
  }
  coordinator::GainPolicyParams& gain = cfg.coordinator.gain;
  if (const auto mu = args.GetDouble("mu", 1e-9, 1e9)) {
    gain.fixed_mu = *mu;
    gain.policy = coordinator::GainPolicyKind::kFixed;
  }
  if (const auto policy = args.Get("policy")) gain.policy = ParsePolicyFlag(*policy);
  if (const auto seed = args.GetLong("seed", 0, 2147483647)) {
    cfg.run.seed = static_cast<std::uint64_t>(*seed);
  }
  if (const auto d = args.GetDouble("duration", 1e-3, 1e7)) cfg.run.duration_s = *d;
  if (const auto p = args.GetDouble("penetration", 0.0, 1.0, "a share")) cfg.loop.penetration = *p;
  if (const auto d = args.GetLong("command-delay", 0, runtime::kMaxCommandDelaySteps)) {
    cfg.loop.command_delay_steps = static_cast<int>(*d);
  }
  if (const auto out = args.Get("out")) cfg.run.out_dir = *out;
  if (const auto w = args.Get("weights")) gain.weights = *w;
  if (args.Has("no-trajectories")) cfg.run.write_trajectories = false;
  ApplyFlowFlag(args, "main-flow", cfg.demand.main_flow_vps, sources.main_flow);
  ApplyFlowFlag(args, "ramp-flow", cfg.demand.ramp_flow_vps, sources.ramp_flow);
  if (const auto listen = args.Get("listen")) {
    std::string why;
    if (!endpoint::ParseListen(*listen, &cfg.endpoint.params, &why)) throw UsageError("--" + why);
    cfg.endpoint.enabled = true;
  }
  ApplySumoFlags(args, cfg);
  return sources;
}

// Fills what follows from the rest (the seed everywhere, the scenario's file) and checks the
// whole before anything starts; the loop's parameters as they will run.
runtime::RuntimeParams CheckRunConfig(config::Config& cfg,
                                      const std::optional<fs::path>& config_dir) {
  // One seed for every draw of the run: SUMO's demand, the terminal speeds, the controlled share.
  cfg.sumo.launch.seed = cfg.run.seed;
  cfg.coordinator.terminal_speed.seed = cfg.run.seed;
  cfg.loop.penetration_seed = cfg.run.seed;
  cfg.sumo.launch.config_file = FindScenario(cfg.scenario, config_dir);
  runtime::RuntimeParams params{cfg.controller, cfg.coordinator, cfg.scenario.road, cfg.loop};
  config::ThrowIfInvalid(params.Validate(), "");
  config::ThrowIfInvalid(cfg.sumo.launch.Validate(), "sumo");
  const coordinator::GainPolicyParams& gain = cfg.coordinator.gain;
  if (gain.policy == coordinator::GainPolicyKind::kFixed) {
    config::CheckMu(gain.fixed_mu, "coordinator.gain.fixed_mu", cfg.optimizer);
  }
  config::CheckMu(gain.certificate.baseline_mu, "coordinator.gain.certificate.baseline_mu",
                  cfg.optimizer);
  // A non-loopback address without a token names endpoint.token (exit 2).
  config::ThrowIfInvalid(cfg.endpoint.params.Validate(), "endpoint");
  return params;
}

// The scenario's flows with the configured rates, checked against what the road can insert
// before anything starts (config/demand.hpp). An attached sumo runs its own route files: rates
// cannot be set then, and none are described.
std::optional<config::RunDemand> PrepareRunDemand(const config::Config& cfg,
                                                  const config::DemandSources& sources) {
  if (cfg.sumo.attach) {
    const bool main = cfg.demand.main_flow_vps.has_value();
    if (main || cfg.demand.ramp_flow_vps) {
      const double rate = main ? *cfg.demand.main_flow_vps : *cfg.demand.ramp_flow_vps;
      throw config::ConfigError(main ? sources.main_flow : sources.ramp_flow,
                                common::FormatNumber(rate),
                                "no rate with sumo.attach (the running sumo's route files decide "
                                "its demand)");
    }
    return std::nullopt;
  }
  return config::PrepareDemand(cfg.sumo.launch.config_file, cfg.demand, sources);
}

// The gain policies of a run: the one it starts with and those POST /policy may switch to.
struct RunPolicies {
  std::unique_ptr<net::MuEnsemble> network;  // Null when not loaded.
  std::string weights_hash;                 // Empty when not loaded.
  std::unique_ptr<runtime::SwitchableGainPolicy> policy;
};

// The network's weights are checked against the run's parameters before SUMO starts, so a
// wrong file costs nothing. With the endpoint, the network is loaded whatever the first policy,
// so that POST /policy can switch to it; if it cannot be, the learned choice is answered 409
// with the reason, and the run goes on.
RunPolicies LoadPolicies(config::Config& cfg, const std::optional<fs::path>& config_dir) {
  coordinator::GainPolicyParams& gain = cfg.coordinator.gain;
  const bool learned_first = gain.policy == coordinator::GainPolicyKind::kLearned ||
                             gain.policy == coordinator::GainPolicyKind::kLearnedRaw;
  RunPolicies out;
  std::unique_ptr<coordinator::GainPolicy> learned;
  std::unique_ptr<coordinator::GainPolicy> learned_raw;
  std::string learned_unavailable =
      "the network is loaded only for --policy learned, learned-raw or --listen";
  if (learned_first || cfg.endpoint.enabled) {
    gain.weights = ResolvePath(gain.weights, config_dir);
    try {
      const config::NetworkSet set = config::LoadNetworkSet(gain.weights);
      config::CheckTrainedFor(set, cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                              cfg.optimizer);
      out.weights_hash = set.content_hash;
      out.network = std::make_unique<net::MuEnsemble>(set.Ensemble());
      learned = std::make_unique<coordinator::CertifiedGainPolicy>(
          std::make_unique<runtime::NetworkGainPolicy>(*out.network),
          coordinator::CertificateModel{cfg.controller, cfg.horizon, cfg.acceleration_bounds,
                                        cfg.optimizer, gain.certificate},
          gain.comfort_mps2);
      learned_raw = std::make_unique<runtime::NetworkGainPolicy>(*out.network);
    } catch (const config::ConfigError& e) {
      if (learned_first) throw;
      learned_unavailable = e.what();
    }
  }
  out.policy = std::make_unique<runtime::SwitchableGainPolicy>(
      gain.policy, gain.fixed_mu, cfg.optimizer.mu_min, cfg.optimizer.mu_max, std::move(learned),
      learned_unavailable,
      std::make_unique<coordinator::OptimizerGainPolicy>(cfg.controller, cfg.horizon,
                                                         cfg.acceleration_bounds, cfg.optimizer,
                                                         gain.comfort_mps2),
      std::move(learned_raw));
  return out;
}

// The output folder, locked against a second run and written as one set (output_set.hpp); a
// folder that cannot be used is a bad run.out_dir (exit 2), before SUMO starts.
struct Outputs {
  std::optional<config::OutputLock> lock;
  std::optional<config::OutputSet> set;
};

void OpenOutputs(const fs::path& dir, Outputs& outputs) {
  try {
    outputs.lock.emplace(dir);
    outputs.set.emplace(dir, std::vector<std::string>{"trajectories.csv", "merges.jsonl",
                                                      "summary.json", "routes.rou.xml"});
  } catch (const config::OutputError& e) {
    using Kind = config::OutputError::Kind;
    // A folder that exists yet cannot take the lock or the staging folder beside it (a
    // read-only file system, no permission) is not one to be created.
    std::error_code error;
    const std::string unusable = fs::is_directory(dir, error)
                                     ? "a folder whose parent this run can write (the lock and "
                                       "the staging folder go beside it)"
                                     : "a directory that can be created";
    const std::string expected = e.kind() == Kind::kInUse     ? "a folder no other run is writing"
                                 : e.kind() == Kind::kForeign ? "a folder of files only"
                                                              : unusable;
    throw config::ConfigError("run.out_dir", "\"" + dir.string() + "\"",
                              expected + " (" + e.reason() + ")");
  }
}

// The run's own route file, when it has one, written with its outputs (committed with them,
// removed with an uncommitted set; the scenario's folder is only read): the route files SUMO is
// to run instead of the .sumocfg's, or none.
std::vector<std::string> WriteRunRoutes(const std::optional<config::RunDemand>& demand,
                                        const config::OutputSet& set) {
  if (!demand || !demand->rewritten) return {};
  const fs::path routes = fs::absolute(set.Path("routes.rou.xml"));
  config::WriteFileAtomically(routes.string(), demand->route_text);
  std::vector<std::string> files = {routes.string()};
  files.insert(files.end(), demand->other_route_files.begin(), demand->other_route_files.end());
  return files;
}

// `route_files`, when not empty, replace the .sumocfg's (SUMO's command line wins over its
// configuration file); they are not part of the recorded config, whose demand section says it.
runtime::SessionOptions SessionOptionsOf(const config::Config& cfg, bool gui,
                                         const std::vector<std::string>& route_files) {
  runtime::SessionOptions options;
  options.colour_by_role = gui;
  options.backend = cfg.sumo.backend;
  if (cfg.sumo.attach) options.attach = cfg.sumo.ResolvedAttachOptions();
  options.launch = cfg.sumo.launch;
  if (!route_files.empty()) {
    std::string list;
    for (const std::string& f : route_files) list += (list.empty() ? "" : ",") + f;
    options.launch.extra_args.insert(options.launch.extra_args.end(), {"--route-files", list});
  }
  options.duration_s = cfg.run.duration_s;
  return options;
}

// The meta block: what ran, with which inputs, recorded so a run can be repeated.
config::RunMeta MetaOf(const config::Config& cfg, const RunPolicies& policies,
                       const std::string& first_policy, const std::string& first_label,
                       const runtime::RunResult& result) {
  config::RunMeta meta;
  meta.mergemu_git_revision = kGitRevision;
  meta.sumo_version = result.sumo_version;
  meta.backend = cfg.sumo.backend;
  meta.attached = cfg.sumo.attach;
  meta.scenario = cfg.scenario.name;
  meta.sumocfg = cfg.sumo.launch.config_file;
  meta.config = config::ToJson(cfg);
  meta.config_hash = common::Fnv1a64Text(meta.config.dump());
  if (policies.network) meta.weights = cfg.coordinator.gain.weights;
  if (!policies.weights_hash.empty()) meta.weights_hash = policies.weights_hash;
  meta.policy = first_policy;
  meta.policy_label = first_label;
  meta.seed = cfg.run.seed;
  meta.step_length_s = result.step_length_s;
  meta.duration_s = cfg.run.duration_s;
  return meta;
}

config::RunSummary SummaryOf(const runtime::RunResult& result, const RunService& service,
                             const runtime::SwitchableGainPolicy& policy,
                             const std::optional<config::RunDemand>& demand) {
  config::RunSummary summary;
  summary.demand = demand;
  const bool stopped = service.stopped();
  summary.complete = result.outcome.complete && !stopped;
  summary.stop_reason = stopped ? service.stop_reason() : result.outcome.stop_reason;
  summary.reached_time_s = result.reached_time_s;
  summary.metrics = result.metrics;
  summary.policy_switches = policy.switches();
  if (const endpoint::ServerStats* st = service.server_stats()) {
    summary.endpoint = config::EndpointSummary{service.address(),
                                               st->accepted,
                                               st->rejected,
                                               st->requests,
                                               st->bad_requests,
                                               st->timeouts,
                                               service.serving_wall_s()};
  }
  summary.vehicles = result.vehicles;
  return summary;
}

// The closing lines on the terminal; `policy_label` is the policy at the end of the run.
void PrintRunSummary(std::ostream& o, const config::RunSummary& s, const std::string& policy_label,
                     const fs::path& out_dir) {
  const runtime::RunMetrics& m = s.metrics;
  o << "mergemu run: " << (s.complete ? "complete" : "INCOMPLETE") << " (" << s.stop_reason << ")\n"
    << "  scenario " << s.meta.scenario << ", " << sumo::ToString(s.meta.backend) << ", "
    << s.meta.sumo_version << ", policy " << policy_label << ", seed " << s.meta.seed << "\n"
    << "  simulated " << Fixed(m.simulated_s, 1) << " s in " << Fixed(m.wall_s, 1) << " s ("
    << Fixed(m.wall_s > 0 ? m.steps / m.wall_s : 0.0, 0) << " steps/s; controller "
    << Fixed(1e6 * m.controller_wall_s / std::max<std::int64_t>(1, m.steps), 0) << " us/step)\n"
    << "  vehicles " << m.vehicles_seen << " (" << m.controlled_vehicles << " controlled, "
    << m.uncontrolled_vehicles << " driven by SUMO), merges " << m.merges << ", collisions "
    << m.collision_reports << ", teleports " << m.teleports << ", infeasible plans "
    << m.infeasible_plans << "\n";
  if (s.demand) {
    const runtime::ServedDemandFigures& d = m.served;
    o << "  demand: main " << Fixed(s.demand->main.rate_vps, 3) << " veh/s, ramp "
      << Fixed(s.demand->ramp.rate_vps, 3) << " veh/s; ramp vehicles entered " << d.ramp_entered
      << ", merged " << d.ramp_merged << ", delay median " << Fixed(d.ramp_delay_median_s, 1)
      << " s, p95 " << Fixed(d.ramp_delay_p95_s, 1) << " s; throughput "
      << Fixed(d.throughput_vph, 0) << " veh/h\n";
  }
  o << "  min spacing " << Fixed(m.min_spacing_m, 2) << " m, min merge time gap "
    << Fixed(m.min_merge_time_gap_s, 2) << " s, peak |a| " << Fixed(m.peak_abs_accel_mps2, 2)
    << " m/s^2, merged vehicles' peak |a| after merge: mean "
    << Fixed(m.merged_peak_abs_accel_mean_mps2, 2) << ", max "
    << Fixed(m.merged_peak_abs_accel_max_mps2, 2) << " m/s^2\n"
    << "  max |realised - commanded| accel " << Fixed(m.max_command_error_mps2, 6) << " m/s^2\n"
    << "  commands outside the acceleration bounds: " << m.accel_bound_violations
    << (m.accel_bound_violations > 0 ? " (worst " + Fixed(m.accel_bound_worst_mps2, 2) + " m/s^2)"
                                     : std::string())
    << "\n"
    << "  outputs in " << out_dir.string() << "/\n";
}

// --record-zones FILE, opened before SUMO starts so that a path in a missing folder costs
// nothing (exit 2 naming the flag); written when the run's outputs are.
std::optional<config::AtomicFile> OpenZonesFile(const Args& args) {
  const auto given = args.Get("record-zones");
  if (!given) return std::nullopt;
  const fs::path path = fs::absolute(*given).lexically_normal();
  std::error_code error;
  const std::string name = "--record-zones = " + *given + ": expected ";
  if (!fs::is_directory(path.parent_path(), error)) {
    throw UsageError(name + "a file in an existing folder (" + path.parent_path().string() +
                     " does not exist)");
  }
  if (fs::is_directory(path, error)) throw UsageError(name + "a file, not a folder");
  try {
    return std::optional<config::AtomicFile>(std::in_place, path.string());
  } catch (const std::runtime_error& e) {
    throw UsageError(name + "a file that can be written (" + e.what() + ")");
  }
}

// False (said on `err`) when the zones file could not be written; the run's set stands.
bool WriteRecordedZones(config::AtomicFile& file, const config::Config& cfg,
                        const std::string& policy, bool complete,
                        const std::vector<runtime::MergeRecord>& merges, std::ostream& err) {
  const config::ZonesHeader header{cfg.scenario.name, cfg.run.seed, policy, complete,
                                   cfg.controller};
  try {
    config::WriteZones(file.stream(), header, merges);
    file.Commit();
  } catch (const std::runtime_error& e) {
    err << "mergemu run: the recorded zones were not written: " << e.what()
        << " (the run's outputs were)\n";
    return false;
  }
  return true;
}

// The run's outputs committed as one set with its summary; false (said on `err`) when they
// could not be, out_dir then left as it was.
bool CommitOutputs(OutputWriter& writer, const config::RunSummary& summary, Outputs& outputs,
                   const fs::path& out_dir, std::ostream& err) {
  try {
    writer.Commit();
    config::WriteFileAtomically(outputs.set->Path("summary.json").string(),
                                config::ToJson(summary).dump(1) + "\n");
    outputs.set->Commit();
  } catch (const config::OutputError& e) {
    err << "mergemu run: " << e.what() << "\n";
    return false;
  } catch (const std::runtime_error& e) {
    // Nothing of this run reached out_dir: the staging folder is removed with the set.
    err << "mergemu run: the outputs were not written: " << e.what() << "; " << out_dir.string()
        << " is left as it was\n";
    return false;
  }
  return true;
}

// What must be said on stderr even with --quiet: commands outside the bounds (not a clean run
// of the model, whatever else it reports) and a SUMO lost mid-run (exit 3).
int WarnAboutTheRun(const config::RunSummary& summary, const runtime::RunResult& result,
                    std::ostream& err) {
  if (summary.metrics.accel_bound_violations > 0) {
    err << "mergemu run: warning: " << summary.metrics.accel_bound_violations
        << " commanded accelerations outside the coordinator's bounds (worst "
        << Fixed(summary.metrics.accel_bound_worst_mps2, 2)
        << " m/s^2; summary.json accel_bound_violations)\n";
  }
  if (!result.outcome.complete && result.outcome.status.code == sumo::StatusCode::kConnectionLost) {
    err << "mergemu run: SUMO was lost at t = " << result.reached_time_s
        << " s: " << result.outcome.status.message
        << "; partial outputs kept, summary marked incomplete\n";
    return kExitSimulationLost;
  }
  return kExitOk;
}

// Why a run did not start. A signal during the attach is said once, with the peer: "stopped by
// SIGTERM while attaching to sumo at HOST:PORT; nothing written".
std::string NotStartedMessage(const sumo::Status& status, const RunService& service,
                              const config::Config& cfg) {
  if (!service.stopped()) return status.message;
  if (status.code == sumo::StatusCode::kClosed && cfg.sumo.attach) {
    const sumo::AttachOptions peer = cfg.sumo.ResolvedAttachOptions();
    return service.stop_reason() + " while attaching to sumo at " + peer.host + ":" +
           std::to_string(peer.port) + "; nothing written";
  }
  return service.stop_reason() + ": " + status.message;
}

// A peer that is not SUMO (kConnectionLost at the start) is exit 3, like a SUMO lost mid-run.
int ExitCodeOf(const sumo::Status& status) {
  if (status.code == sumo::StatusCode::kConnectionLost) return kExitSimulationLost;
  return status.code == sumo::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
}

// Signals and the endpoint, bound before SUMO starts so a taken port costs nothing. False (said
// on `err`) when the endpoint cannot listen.
bool StartService(const config::Config& cfg, runtime::SwitchableGainPolicy& policy,
                  OutputWriter& writer, std::optional<RunService>& service, std::ostream& err) {
  try {
    service.emplace(cfg.endpoint, policy, writer);
  } catch (const boost::system::system_error& e) {
    err << "mergemu run: cannot listen on " << cfg.endpoint.params.host << ":"
        << cfg.endpoint.params.port << ": " << e.code().message() << "\n";
    return false;
  }
  if (cfg.endpoint.enabled) {
    err << "mergemu run: listening on " << service->address() << "\n";
    err.flush();
  }
  return true;
}

// SIGINT / SIGTERM / SIGHUP and the endpoint's requests: handled between steps on this thread
// (the loop finishes its step, then stops in order), so nothing runs concurrently with the
// simulation state. The progress line starts with the loop.
runtime::SessionHooks HooksOf(RunService& service, std::optional<Progress>& progress,
                              std::ostream& err, bool quiet) {
  runtime::SessionHooks hooks;
  hooks.on_start = [&service, &progress, &err, quiet](const runtime::ControlLoop& loop,
                                                      const sumo::Simulation& sim,
                                                      std::size_t steps) {
    service.Attach(loop, sim);
    progress.emplace(err, "run", steps, !quiet && StderrIsTerminal());
  };
  hooks.between_steps = [&service, &progress](std::size_t done) {
    if ((done + 1) % 50 == 0) progress->Update(done + 1);
    return service.BetweenSteps();
  };
  hooks.on_end = [&service, &progress] {
    progress->Finish();
    service.Shutdown();
  };
  // A signal ends the attach and its retries (the attach polls the service): exit 1, nothing
  // written.
  hooks.stop_requested = [&service] { return service.StopRequested(); };
  return hooks;
}

}  // namespace

int RunRun(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  config::Config cfg = ConfigFromArgs(args);
  std::optional<fs::path> config_dir;
  if (const auto file = args.Get("config")) config_dir = fs::absolute(*file).parent_path();
  const config::DemandSources demand_sources = ApplyRunFlags(args, cfg);
  const bool quiet = args.Has("quiet");
  const runtime::RuntimeParams params = CheckRunConfig(cfg, config_dir);
  const std::optional<config::RunDemand> demand = PrepareRunDemand(cfg, demand_sources);
  const RunPolicies policies = LoadPolicies(cfg, config_dir);
  runtime::SwitchableGainPolicy& policy = *policies.policy;
  const std::string first_policy = policy.Name();
  const std::string first_label = policy.label();

  const fs::path out_dir = cfg.run.out_dir;
  Outputs outputs;
  OpenOutputs(out_dir, outputs);
  OutputWriter writer(outputs.set->staging(), cfg.run.write_trajectories);
  std::optional<config::AtomicFile> zones_file = OpenZonesFile(args);
  const std::vector<std::string> route_files = WriteRunRoutes(demand, *outputs.set);
  std::optional<RunService> service;
  if (!StartService(cfg, policy, writer, service, io.err)) return kExitFailure;
  std::optional<Progress> progress;
  const runtime::RunResult result =
      runtime::RunSession(params, SessionOptionsOf(cfg, args.Has("gui"), route_files), policy,
                          &*service, HooksOf(*service, progress, io.err, quiet));
  if (!result.started) {
    io.err << "mergemu run: " << NotStartedMessage(result.status, *service, cfg) << "\n";
    return ExitCodeOf(result.status);
  }

  config::RunSummary summary = SummaryOf(result, *service, policy, demand);
  summary.meta = MetaOf(cfg, policies, first_policy, first_label, result);
  if (!CommitOutputs(writer, summary, outputs, out_dir, io.err)) return kExitFailure;
  if (zones_file && !WriteRecordedZones(*zones_file, cfg, first_label, summary.complete,
                                        writer.merges(), io.err)) {
    return kExitFailure;
  }
  if (!quiet) PrintRunSummary(io.out, summary, policy.label(), out_dir);
  if (const int code = WarnAboutTheRun(summary, result, io.err); code != kExitOk) return code;
  return summary.complete || service->stopped() ? kExitOk : kExitFailure;
}

}  // namespace mergemu::cli
