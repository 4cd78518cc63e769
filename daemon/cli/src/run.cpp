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
#include "lines.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/demand.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/model_json.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/config/run_json.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/git_revision.hpp"
#include "mergemu/runtime/control_loop.hpp"
#include "mergemu/runtime/network_policy.hpp"
#include "mergemu/runtime/switchable_policy.hpp"
#include "progress.hpp"
#include "run_service.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

const std::vector<FlagSpec> kFlags = {
    {"config", "FILE", "the daemon config (default: built-in defaults, the Bronx scenario)"},
    {"backend", "NAME", "libtraci (a sumo process over TraCI) or libsumo (in process)"},
    {"policy", "NAME", "gain policy at each merge: fixed, learned or optimal"},
    {"mu", "M", "the fixed policy's gain (implies --policy fixed unless --policy is given)"},
    {"seed", "S", "seed of SUMO and of the terminal-speed draws; recorded in the summary"},
    {"duration", "SECONDS", "simulated time to run"},
    {"out", "DIR", "output directory (trajectories.csv, merges.jsonl, summary.json)"},
    {"weights", "FILE", "the mu network's weights (learned policy)"},
    {"no-trajectories", "", "do not write trajectories.csv"},
    {"main-flow", "VPS",
     "main-road Poisson rate in veh/s (sparse 0.2, moderate 0.3, peak 0.4-0.5; docs/daemon.md)"},
    {"ramp-flow", "VPS", "ramp Poisson rate in veh/s (the scenario's own when absent)"},
    {"quiet", "", "no progress bar and no closing summary"},
    {"listen", "HOST:PORT",
     "serve the status and control endpoint there (port 0: an ephemeral one; docs/service.md)"},
};

constexpr const char* kHelp =
    "usage: mergemu run [--config FILE] [--backend libtraci|libsumo]\n"
    "                   [--policy fixed|learned|optimal] [--mu M] [--seed S]\n"
    "                   [--duration SECONDS] [--out DIR] [--weights FILE]\n"
    "                   [--main-flow VPS] [--ramp-flow VPS] [--listen HOST:PORT]\n\n"
    "Co-simulates with SUMO headless: main-road vehicles driven by the bidirectional cruise\n"
    "controller, ramp vehicles merged on cubic plans, gains reassigned at every merge by the\n"
    "policy. Flags override the config. Writes DIR/trajectories.csv, DIR/merges.jsonl and\n"
    "DIR/summary.json atomically; a run that stops early is kept and marked complete: false.\n"
    "SIGINT or SIGTERM finish the current step and stop in order; a second one exits at once\n"
    "(files already complete stay intact). --listen (or the config's endpoint section) serves\n"
    "GET /status, GET /metrics, POST /policy, /pause, /resume, /stop between steps and prints\n"
    "'mergemu run: listening on http://HOST:PORT' to stderr.\n"
    "Exit codes: 0 complete, 1 failure, 2 bad config or flags, 3 SUMO lost mid-run.\n\nflags:\n";

constexpr int kExitSimulationLost = 3;

// FNV-1a 64 over a canonical (sorted-key) dump, as the weights file's content hash.
std::string Fnv1a(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001b3ULL;
  }
  std::ostringstream out;
  out << "fnv1a64:" << std::hex << std::setw(16) << std::setfill('0') << h;
  return out.str();
}

fs::path ExecutableDir() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  return error ? fs::current_path() : exe.parent_path();
}

// A relative path from the config file's directory when it exists there, else as given.
std::string Resolve(const std::string& path, const std::optional<fs::path>& config_dir) {
  if (path.empty() || fs::path(path).is_absolute() || !config_dir) return path;
  const fs::path candidate = *config_dir / path;
  return fs::exists(candidate) ? candidate.lexically_normal().string() : path;
}

std::string FindScenario(const config::ScenarioConfig& s,
                         const std::optional<fs::path>& config_dir) {
  if (!s.sumocfg.empty()) {
    const std::string file = Resolve(s.sumocfg, config_dir);
    if (!fs::exists(file))
      throw config::ConfigError("scenario.sumocfg", "\"" + s.sumocfg + "\"",
                                "an existing .sumocfg file");
    return file;
  }
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("MERGEMU_SCENARIO_DIR")) roots.emplace_back(env);
  roots.push_back(ExecutableDir() / "scenarios");
  std::string tried;
  for (const fs::path& root : roots) {
    const fs::path file = root / s.name / (s.name + ".sumocfg");
    if (fs::exists(file)) return file.string();
    tried += (tried.empty() ? "" : ", ") + file.string();
  }
  throw config::ConfigError("scenario.name", "\"" + s.name + "\"",
                            "a scenario built by cmake (looked for " + tried + ")");
}

// Writes the loop's rows and records as they come, into temporary files renamed at the end.
class OutputWriter final : public runtime::RunObserver {
 public:
  OutputWriter(const fs::path& dir, bool trajectories) : merges_((dir / "merges.jsonl").string()) {
    if (trajectories) {
      trajectories_ = std::make_unique<config::AtomicFile>((dir / "trajectories.csv").string());
      trajectories_->stream() << config::kTrajectoryHeader << '\n' << std::setprecision(9);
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

// --main-flow / --ramp-flow: any number, so that the message of a bad one names the flag and
// says what was expected (negative, not finite, above the insertion limit; config/demand.hpp).
void ApplyFlowFlag(const Args& args, const std::string& flag, std::optional<double>& rate,
                   std::string& source) {
  const auto text = args.Get(flag);
  if (!text) return;
  char* end = nullptr;
  const double v = std::strtod(text->c_str(), &end);
  source = "--" + flag;
  if (end == text->c_str() || *end != '\0') {
    throw config::ConfigError(source, *text, "a rate in veh/s");
  }
  config::CheckFlowValue(v, source);
  rate = v;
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

  if (const auto backend = args.Get("backend")) {
    const auto parsed = sumo::ParseBackend(*backend);
    if (!parsed) throw UsageError("--backend = " + *backend + ": expected libtraci or libsumo");
    cfg.sumo.backend = *parsed;
    if (cfg.sumo.backend != sumo::Backend::kLibtraci) cfg.sumo.attach = false;
  }
  coordinator::GainPolicyParams& gain = cfg.coordinator.gain;
  if (const auto mu = args.GetDouble("mu", 1e-9, 1e9)) {
    gain.fixed_mu = *mu;
    gain.kind = coordinator::GainPolicyKind::kFixed;
  }
  if (const auto policy = args.Get("policy")) {
    if (*policy == "fixed") {
      gain.kind = coordinator::GainPolicyKind::kFixed;
    } else if (*policy == "learned") {
      gain.kind = coordinator::GainPolicyKind::kLearned;
    } else if (*policy == "optimal") {
      gain.kind = coordinator::GainPolicyKind::kOptimal;
    } else {
      throw UsageError("--policy = " + *policy + ": expected fixed, learned or optimal");
    }
  }
  if (const auto seed = args.GetLong("seed", 0, 2147483647)) {
    cfg.run.seed = static_cast<std::uint64_t>(*seed);
  }
  if (const auto d = args.GetDouble("duration", 1e-3, 1e7)) cfg.run.duration_s = *d;
  if (const auto out = args.Get("out")) cfg.run.out_dir = *out;
  if (const auto w = args.Get("weights")) gain.weights_file = *w;
  if (args.Has("no-trajectories")) cfg.run.write_trajectories = false;
  ApplyFlowFlag(args, "main-flow", cfg.demand.main_flow_vps, cfg.demand.main_flow_source);
  ApplyFlowFlag(args, "ramp-flow", cfg.demand.ramp_flow_vps, cfg.demand.ramp_flow_source);
  const bool quiet = args.Has("quiet");
  if (const auto listen = args.Get("listen")) {
    std::string why;
    if (!endpoint::ParseListen(*listen, &cfg.endpoint.params, &why)) throw UsageError("--" + why);
    cfg.endpoint.enabled = true;
  }

  // One seed for every draw of the run: SUMO's demand and the terminal speeds.
  cfg.sumo.launch.seed = cfg.run.seed;
  cfg.coordinator.terminal_speed.seed = cfg.run.seed;
  cfg.sumo.launch.config_file = FindScenario(cfg.scenario, config_dir);
  // The demand is checked against the scenario's insertion limit before anything starts.
  const std::optional<config::RunDemand> demand =
      config::PrepareDemand(cfg.sumo.launch.config_file, cfg.demand);
  runtime::RuntimeParams params{cfg.controller, cfg.coordinator, cfg.scenario.road, cfg.loop};
  std::string message;
  config::ThrowIfInvalid(params.IsValid(&message), "", message);
  config::ThrowIfInvalid(cfg.sumo.launch.IsValid(&message), "sumo", message);
  if (gain.kind == coordinator::GainPolicyKind::kFixed) {
    config::CheckMu(gain.fixed_mu, "coordinator.gain.fixed_mu", cfg.optimizer);
  }
  // A non-loopback address without a token names endpoint.token (exit 2).
  config::ThrowIfInvalid(cfg.endpoint.params.IsValid(&message), "endpoint", message);

  // The policy: the network's weights are checked against the run's parameters before SUMO
  // starts, so a wrong file costs nothing. With the endpoint, the network is loaded whatever
  // the first policy, so that POST /policy can switch to it; if it cannot be, the learned
  // choice is answered 409 with the reason, and the run goes on.
  const bool learned_first = gain.kind == coordinator::GainPolicyKind::kLearned;
  std::unique_ptr<net::MuNetwork> network;
  std::unique_ptr<coordinator::GainPolicy> learned;
  std::string learned_unavailable = "the network is loaded only for --policy learned or --listen";
  std::string weights_hash;
  if (learned_first || cfg.endpoint.enabled) {
    gain.weights_file = Resolve(gain.weights_file, config_dir);
    try {
      const config::NetFile file = config::LoadNetFile(gain.weights_file);
      config::CheckTrainedFor(file.trained_for, cfg.controller, cfg.horizon,
                              cfg.acceleration_bounds, cfg.optimizer);
      weights_hash = file.content_hash;
      network = std::make_unique<net::MuNetwork>(file.weights);
      learned = std::make_unique<runtime::NetworkGainPolicy>(*network);
    } catch (const config::ConfigError& e) {
      if (learned_first) throw;
      learned_unavailable = e.what();
    }
  }
  runtime::SwitchableGainPolicy policy(
      gain.kind, gain.fixed_mu, cfg.optimizer.mu_min, cfg.optimizer.mu_max, std::move(learned),
      learned_unavailable,
      std::make_unique<coordinator::OptimizerGainPolicy>(cfg.controller, cfg.horizon,
                                                         cfg.acceleration_bounds, cfg.optimizer));
  const std::string first_policy = policy.Name();
  const std::string first_label = policy.label();

  const fs::path out_dir = cfg.run.out_dir;
  std::error_code dir_error;
  fs::create_directories(out_dir, dir_error);
  if (dir_error || !fs::is_directory(out_dir)) {
    throw config::ConfigError(
        "run.out_dir", "\"" + out_dir.string() + "\"",
        "a directory that can be created (" +
            (dir_error ? dir_error.message() : std::string("a file is in the way")) + ")");
  }
  if (demand) {
    // SUMO's --route-files on the command line replaces the .sumocfg's.
    const std::string routes = (out_dir / "routes.rou.xml").string();
    config::WriteFileAtomically(routes, demand->route_text);
    cfg.sumo.launch.extra_args.insert(cfg.sumo.launch.extra_args.end(),
                                      {"--route-files", fs::absolute(routes).string()});
  }
  OutputWriter writer(out_dir, cfg.run.write_trajectories);
  // Signals and the endpoint, bound before SUMO starts so a taken port costs nothing.
  std::optional<RunService> service;
  try {
    service.emplace(cfg.endpoint, policy, writer);
  } catch (const boost::system::system_error& e) {
    io.err << "mergemu run: cannot listen on " << cfg.endpoint.params.host << ":"
           << cfg.endpoint.params.port << ": " << e.code().message() << "\n";
    return kExitFailure;
  }
  if (cfg.endpoint.enabled) {
    io.err << "mergemu run: listening on " << service->address() << "\n";
    io.err.flush();
  }

  sumo::OpenResult opened = cfg.sumo.attach ? sumo::Attach(cfg.sumo.attach_options)
                                            : sumo::Launch(cfg.sumo.backend, cfg.sumo.launch);
  if (!opened.status.Ok()) {
    io.err << "mergemu run: " << opened.status.message << "\n";
    return opened.status.code == sumo::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
  }
  sumo::Simulation& sim = *opened.simulation;
  runtime::ControlLoop loop(params, sim, policy, &*service);
  if (const sumo::Status s = loop.Initialise(); !s.Ok()) {
    io.err << "mergemu run: " << s.message << "\n";
    (void)sim.Close();
    return s.code == sumo::StatusCode::kInvalidArgument ? kExitBadInput : kExitFailure;
  }

  // SIGINT / SIGTERM and the endpoint's requests: handled between steps on this thread (the
  // loop finishes its step, then stops in order), so nothing runs concurrently with the
  // simulation state.
  service->Attach(loop, sim);

  const double start_s = loop.time_s();
  const double end_s = start_s + cfg.run.duration_s;
  const auto steps = static_cast<std::size_t>(std::llround(cfg.run.duration_s / sim.StepLength()));
  Progress progress(io.err, "run", steps, !quiet && StderrIsTerminal());
  std::size_t done = 0;
  const runtime::LoopOutcome outcome = loop.Run(end_s, [&] {
    if (++done % 50 == 0) progress.Update(done);
    return service->BetweenSteps();
  });
  progress.Finish();
  service->Shutdown();
  const bool stopped = service->stopped();
  const std::string version = sim.Version();
  const double step_length = sim.StepLength();
  (void)sim.Close();

  const runtime::RunMetrics& m = loop.metrics();
  const bool complete = outcome.complete && !stopped;
  nlohmann::json summary;
  summary["complete"] = complete;
  summary["stop_reason"] = stopped ? service->stop_reason() : outcome.stop_reason;
  summary["reached_time_s"] = loop.time_s();
  const nlohmann::json config_json = config::ToJson(cfg);
  summary["meta"] = {
      {"mergemu_git_revision", kGitRevision},
      {"sumo_version", version},
      {"backend", sumo::ToString(cfg.sumo.backend)},
      {"attached", cfg.sumo.attach},
      {"scenario", cfg.scenario.name},
      {"sumocfg", cfg.sumo.launch.config_file},
      {"config_hash", Fnv1a(config_json.dump())},
      {"weights", network ? nlohmann::json(gain.weights_file) : nlohmann::json(nullptr)},
      {"weights_hash",
       weights_hash.empty() ? nlohmann::json(nullptr) : nlohmann::json(weights_hash)},
      {"policy", first_policy},
      {"policy_label", first_label},
      {"seed", cfg.run.seed},
      {"step_length_s", step_length},
      {"duration_s", cfg.run.duration_s},
      {"config", config_json}};
  summary["metrics"] = config::ToJson(m);
  summary["demand"] =
      demand ? config::ToJson(*demand, start_s, cfg.run.duration_s) : nlohmann::json(nullptr);
  if (demand) {
    // The demand beside the served figures, so that batches and reports see both.
    nlohmann::json& mj = summary["metrics"];
    const double ramp_due = config::RunDemand::Due(demand->ramp, start_s, cfg.run.duration_s);
    mj["main_flow_vps"] = demand->main.rate_vps;
    mj["ramp_flow_vps"] = demand->ramp.rate_vps;
    mj["main_due"] = config::RunDemand::Due(demand->main, start_s, cfg.run.duration_s);
    mj["ramp_due"] = ramp_due;
    mj["ramp_served_fraction"] =
        ramp_due > 0.0 ? nlohmann::json(static_cast<double>(m.served.ramp_merged) / ramp_due)
                       : nlohmann::json(nullptr);
  }
  // Every POST /policy that changed the policy, so the merges' gains can be told apart.
  nlohmann::json switches = nlohmann::json::array();
  for (const runtime::PolicySwitch& w : policy.switches()) {
    switches.push_back({{"time_s", w.time_s}, {"from", w.from}, {"to", w.to}});
  }
  summary["policy_switches"] = switches;
  if (const endpoint::ServerStats* st = service->server_stats()) {
    summary["endpoint"] = {{"address", service->address()},
                           {"accepted", st->accepted},
                           {"rejected", st->rejected},
                           {"requests", st->requests},
                           {"bad_requests", st->bad_requests},
                           {"timeouts", st->timeouts},
                           {"serving_wall_s", service->serving_wall_s()}};
  }
  nlohmann::json vehicles = nlohmann::json::array();
  for (const runtime::VehicleMetrics& v : loop.vehicle_metrics()) {
    vehicles.push_back(config::ToJson(v));
  }
  summary["vehicles"] = vehicles;
  writer.Commit();
  config::WriteFileAtomically((out_dir / "summary.json").string(), summary.dump(1) + "\n");

  if (!quiet) {
    std::ostream& o = io.out;
    o << "mergemu run: " << (complete ? "complete" : "INCOMPLETE") << " ("
      << summary["stop_reason"].get<std::string>() << ")\n"
      << "  scenario " << cfg.scenario.name << ", " << sumo::ToString(cfg.sumo.backend) << ", "
      << version << ", policy " << policy.label() << ", seed " << cfg.run.seed << "\n"
      << "  simulated " << Fixed(m.simulated_s, 1) << " s in " << Fixed(m.wall_s, 1) << " s ("
      << Fixed(m.wall_s > 0 ? m.steps / m.wall_s : 0.0, 0) << " steps/s; controller "
      << Fixed(1e6 * m.controller_wall_s / std::max<std::int64_t>(1, m.steps), 0) << " us/step)\n"
      << "  vehicles " << m.vehicles_seen << ", merges " << m.merges << ", collisions "
      << m.collision_reports << ", teleports " << m.teleports << ", infeasible plans "
      << m.infeasible_plans << "\n"
      << "  min spacing " << Fixed(m.min_spacing_m, 2) << " m, min merge time gap "
      << Fixed(m.min_merge_time_gap_s, 2) << " s, peak |a| " << Fixed(m.peak_abs_accel_mps2, 2)
      << " m/s^2, merged vehicles' peak |a| after merge: mean "
      << Fixed(m.merged_peak_abs_accel_mean_mps2, 2) << ", max "
      << Fixed(m.merged_peak_abs_accel_max_mps2, 2) << " m/s^2\n"
      << "  max |realised - commanded| accel " << Fixed(m.max_command_error_mps2, 6) << " m/s^2\n"
      << "  outputs in " << out_dir.string() << "/\n";
  }
  if (!outcome.complete && outcome.status.code == sumo::StatusCode::kConnectionLost) {
    io.err << "mergemu run: SUMO was lost at t = " << loop.time_s()
           << " s: " << outcome.status.message
           << "; partial outputs kept, summary marked incomplete\n";
    return kExitSimulationLost;
  }
  return complete || stopped ? kExitOk : kExitFailure;
}

}  // namespace mergemu::cli
