#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <map>
#include <ostream>
#include <sstream>
#include <thread>

#include "args.hpp"
#include "commands.hpp"
#include "demand_flags.hpp"
#include "lines.hpp"
#include "mergemu/batch/plan.hpp"
#include "mergemu/batch/statistics.hpp"
#include "mergemu/common/fnv1a.hpp"
#include "mergemu/config/config.hpp"
#include "mergemu/config/run_json.hpp"
#include "mergemu/git_revision.hpp"
#include "progress.hpp"
#include "report_outputs.hpp"
#include "scenario_files.hpp"

extern char** environ;

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<FlagSpec> kFlags = {
    {"config", "FILE", "the daemon config every run uses (required)"},
    {"seeds", "LIST", "seeds to run, ascending: 1-50 or 1,3,10-12 (required)"},
    {"policies", "LIST",
     "fixed:M, learned, learned-raw, optimal, comma-separated; the first is the baseline"},
    {"penetrations", "LIST",
     "run every policy at each of these shares of controlled vehicles, e.g. 0.25,0.5,1 "
     "(mergemu run --penetration); compared within each share"},
    {"jobs", "N", "runs at once (default: the core count)"},
    {"out", "DIR", "output directory (default: batch)"},
    {"duration", "SECONDS", "simulated time of each run (default: the config's)"},
    {"main-flow", "VPS", "every run's main-road Poisson rate in veh/s (mergemu run --main-flow)"},
    {"ramp-flow", "VPS", "every run's ramp Poisson rate in veh/s (mergemu run --ramp-flow)"},
    {"shard", "i/N", "run only shard i of N (1 <= i <= N) of the (seed, policy) pairs"},
    {"plot-seed", "S", "the seed whose runs write trajectories for the plots (default: the first)"},
    {"resamples", "N", "bootstrap resamples (default 10000)"},
    {"bootstrap-seed", "S", "seed of the bootstrap resampling (default 20260613)"},
};

constexpr const char* kHelp =
    "usage: mergemu batch --config FILE --seeds 1-50\n"
    "                     --policies fixed:0.5,learned[,learned-raw][,optimal]\n"
    "                     [--jobs N] [--out DIR] [--duration SECONDS] [--shard i/N]\n"
    "                     [--main-flow VPS] [--ramp-flow VPS] [--penetrations P,P,...]\n"
    "                     [--plot-seed S] [--resamples N] [--bootstrap-seed S]\n\n"
    "Runs `mergemu run` once per (seed, policy), each in its own process, up to N at once, into\n"
    "DIR/runs/<policy>-<seed>/ (the run's stderr in stderr.log there); only the plot seed's runs\n"
    "write trajectories.csv. A failed run is recorded and the batch goes on; rerunning the same\n"
    "command skips runs whose summary.json says complete (a plot-seed run without\n"
    "trajectories.csv is run again). Then writes, atomically, DIR/runs.csv (one row per run,\n"
    "every numeric metric), DIR/comparison.json (per metric and policy: mean, median, sd, IQR;\n"
    "per policy against the first: the paired mean difference over seeds with a seeded\n"
    "percentile-bootstrap 95 % interval), DIR/plots/ (gnuplot) and DIR/report.md + report.html\n"
    "(see mergemu report, which merges shard directories the same way).\n"
    "SIGINT, SIGTERM or SIGHUP is passed on to the running runs, which stop in order (complete: "
    "false);\n"
    "the outputs are written for what finished, marked partial; a rerun resumes.\n"
    "The runs are of the executable named by the environment variable MERGEMU_BINARY when set,\n"
    "else of this one.\n"
    "Exit codes: 0 every run complete, 1 some run failed (statistics cover the others),\n"
    "2 bad flags or config, 128+N stopped by signal N.\n\nflags:\n";

constexpr auto kPollInterval = std::chrono::milliseconds(20);

// The last SIGINT, SIGTERM or SIGHUP and how many arrived; the pool passes each on to the runs.
volatile std::sig_atomic_t g_signal = 0;
volatile std::sig_atomic_t g_signal_count = 0;
extern "C" void OnStopSignal(int signal) {
  g_signal = signal;
  g_signal_count = g_signal_count + 1;
}

// Installs OnStopSignal for SIGINT, SIGTERM and SIGHUP for its lifetime, then restores what was
// there.
class StopSignals {
 public:
  StopSignals() {
    g_signal = 0;
    g_signal_count = 0;
    struct sigaction action {};
    action.sa_handler = OnStopSignal;
    sigemptyset(&action.sa_mask);
    ::sigaction(SIGINT, &action, &old_int_);
    ::sigaction(SIGTERM, &action, &old_term_);
    ::sigaction(SIGHUP, &action, &old_hup_);
  }
  ~StopSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
    ::sigaction(SIGHUP, &old_hup_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
  struct sigaction old_hup_ {};
};

fs::path RunsBinary() {
  if (const char* env = std::getenv("MERGEMU_BINARY"); env && *env) return env;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (error) throw std::runtime_error("cannot find the mergemu executable: " + error.message());
  return exe;
}

std::vector<std::string> ChildArgs(const fs::path& binary, const std::string& config,
                                   const batch::PolicySpec& policy, std::uint64_t seed,
                                   const fs::path& dir, const std::optional<std::string>& duration,
                                   const std::vector<std::string>& demand, bool trajectories) {
  std::vector<std::string> a = {binary.string(), "run",        "--config", config,
                                "--policy",      policy.kind,  "--seed",   std::to_string(seed),
                                "--out",         dir.string(), "--quiet"};
  if (!trajectories) a.push_back("--no-trajectories");
  if (policy.fixed_mu) {
    std::ostringstream mu;
    mu << std::setprecision(17) << *policy.fixed_mu;
    a.insert(a.end(), {"--mu", mu.str()});
  }
  if (policy.penetration) {
    std::ostringstream share;
    share << std::setprecision(17) << *policy.penetration;
    a.insert(a.end(), {"--penetration", share.str()});
  }
  if (duration) a.insert(a.end(), {"--duration", *duration});
  a.insert(a.end(), demand.begin(), demand.end());
  return a;
}

// Starts one run with stdout discarded and stderr into DIR/stderr.log; returns its pid. Each run
// leads a process group of its own (with its sumo), so that a terminal's Ctrl-C reaches the batch
// alone and the runs get the one stop signal the batch passes on: a second one would make a run
// exit at once, without its outputs.
pid_t Spawn(const std::vector<std::string>& args, const fs::path& stderr_file) {
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_file.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const std::string& s : args) argv.push_back(const_cast<char*>(s.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, argv[0], &actions, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  if (error != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(error));
  return pid;
}

// The batch's flags, parsed and checked.
struct BatchFlags {
  std::vector<std::uint64_t> seeds;
  std::vector<batch::PolicySpec> policies;
  batch::Shard shard;
  std::size_t jobs{1};
  std::optional<std::string> duration;  // As given, passed on to the runs verbatim.
  std::vector<std::string> demand;      // --main-flow / --ramp-flow and their values, likewise.
  config::DemandConfig rates;           // Their values, checked before any run starts.
  batch::BootstrapParams bootstrap;
  std::uint64_t plot_seed{0};
};

BatchFlags ParseBatchFlags(const Args& args) {
  BatchFlags f;
  if (!args.Get("config")) throw UsageError("--config is required");
  const auto seeds_text = args.Get("seeds");
  if (!seeds_text) throw UsageError("--seeds is required");
  std::string message;
  const auto seeds = batch::ParseSeeds(*seeds_text, &message);
  if (!seeds) throw UsageError(message);
  f.seeds = *seeds;
  const auto policies =
      batch::ParsePolicies(args.Get("policies").value_or("fixed:0.5,learned"), &message);
  if (!policies) throw UsageError(message);
  f.policies = *policies;
  if (const auto text = args.Get("penetrations")) {
    const auto shares = batch::ParsePenetrations(*text, &message);
    if (!shares) throw UsageError(message);
    const auto swept = batch::AtPenetrations(f.policies, *shares, &message);
    if (!swept) throw UsageError(message);
    f.policies = *swept;
  }
  if (const auto text = args.Get("shard")) {
    const auto parsed = batch::ParseShard(*text, &message);
    if (!parsed) throw UsageError(message);
    f.shard = *parsed;
  }
  const auto hardware = static_cast<long>(std::max(1u, std::thread::hardware_concurrency()));
  f.jobs = static_cast<std::size_t>(args.GetLong("jobs", 1, 4096).value_or(hardware));
  if (const auto d = args.GetDouble("duration", 1e-3, 1e7)) f.duration = *args.Get("duration");
  for (const char* flag : {"main-flow", "ramp-flow"}) {
    const auto text = args.Get(flag);
    if (!text) continue;
    const double rate = ParseFlowFlag(flag, *text);
    (std::string(flag) == "main-flow" ? f.rates.main_flow_vps : f.rates.ramp_flow_vps) = rate;
    f.demand.insert(f.demand.end(), {std::string("--") + flag, *text});
  }
  if (const auto r = args.GetLong("resamples", 1, 10000000))
    f.bootstrap.resamples = static_cast<std::size_t>(*r);
  if (const auto s = args.GetLong("bootstrap-seed", 0, 9223372036854775807L))
    f.bootstrap.seed = static_cast<std::uint64_t>(*s);
  f.plot_seed = f.seeds.front();
  if (const auto s = args.GetLong("plot-seed", 0, 9223372036854775807L)) {
    f.plot_seed = static_cast<std::uint64_t>(*s);
    if (std::find(f.seeds.begin(), f.seeds.end(), f.plot_seed) == f.seeds.end())
      throw UsageError("--plot-seed = " + std::to_string(f.plot_seed) +
                       ": expected one of the batch's seeds");
  }
  return f;
}

// The shard's runs, those complete from an earlier invocation marked ok_resumed (a plot-seed
// run also needs its trajectories.csv); returns the indices of the others, to run.
std::vector<std::size_t> PlanRuns(const BatchFlags& f, const fs::path& out_dir,
                                  BatchOutputs& outputs) {
  for (const batch::RunKey& key : batch::ShardSlice(f.seeds, f.policies.size(), f.shard)) {
    BatchRun run;
    run.seed = key.seed;
    run.policy = key.policy;
    run.dir = out_dir / "runs" / RunDirName(f.policies[key.policy], key.seed);
    run.summary = config::ReadRunSummary((run.dir / "summary.json").string());
    const bool wants_trajectories = key.seed == f.plot_seed;
    if (IsComplete(run.summary) &&
        (!wants_trajectories || fs::exists(run.dir / "trajectories.csv"))) {
      run.status = "ok_resumed";
    } else {
      run.status = "not_run";
      run.summary.reset();
    }
    outputs.runs.push_back(std::move(run));
  }
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < outputs.runs.size(); ++i) {
    if (outputs.runs[i].status != "ok_resumed") pending.push_back(i);
  }
  return pending;
}

// Records how a run's process ended: ok with a complete summary, else incomplete or failed
// with its stderr's tail (said on `err` at once).
void RecordEnded(BatchRun& run, int wait_status, const std::vector<batch::PolicySpec>& policies,
                 Progress& progress, std::ostream& err) {
  if (WIFEXITED(wait_status)) {
    run.exit_code = WEXITSTATUS(wait_status);
  } else {
    run.exit_code = 128 + (WIFSIGNALED(wait_status) ? WTERMSIG(wait_status) : 0);
  }
  run.summary = config::ReadRunSummary((run.dir / "summary.json").string());
  if (run.exit_code == 0 && IsComplete(run.summary)) {
    run.status = "ok";
    return;
  }
  run.status = run.exit_code == 0 ? "incomplete" : "failed";
  run.reason = Tail(run.dir / "stderr.log");
  if (run.reason.empty())
    run.reason = WIFSIGNALED(wait_status)
                     ? "killed by signal " + std::to_string(WTERMSIG(wait_status))
                     : "summary.json missing or incomplete";
  run.summary.reset();
  progress.Finish();
  err << "mergemu batch: " << policies[run.policy].label << " seed " << run.seed << " "
      << run.status << " (exit " << run.exit_code
      << "): " << run.reason.substr(run.reason.rfind('\n') + 1) << "\n";
}

// The first run of `running` that has ended: (pid, wait status).
std::optional<std::pair<pid_t, int>> ReapOne(const std::map<pid_t, std::size_t>& running) {
  for (const auto& [pid, index] : running) {
    int wait_status = 0;
    const pid_t r = ::waitpid(pid, &wait_status, WNOHANG);
    if (r == pid) return std::pair{pid, wait_status};
    if (r < 0 && errno != EINTR)
      throw std::runtime_error(std::string("waiting for runs: ") + std::strerror(errno));
  }
  return std::nullopt;
}

struct PoolOutcome {
  double wall_s{0.0};
  int stop_signal{0};  // The signal that stopped the batch; 0 when none did.
};

// A pool of child processes: start up to `jobs`, reap whichever ends, start the next. A stop
// signal is passed on to every running run; no new run starts after one.
PoolOutcome RunPool(const BatchFlags& f, const fs::path& binary, const std::string& config_path,
                    const std::vector<std::size_t>& pending, BatchOutputs& outputs,
                    std::ostream& err) {
  const StopSignals stop_signals;
  const auto start = std::chrono::steady_clock::now();
  Progress progress(err, "batch", pending.size(), StderrIsTerminal());
  progress.Update(0);
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0;
  std::size_t done = 0;
  std::sig_atomic_t signals_passed = 0;
  while ((g_signal_count == 0 && next < pending.size()) || !running.empty()) {
    while (g_signal_count == 0 && running.size() < f.jobs && next < pending.size()) {
      BatchRun& run = outputs.runs[pending[next++]];
      fs::create_directories(run.dir);
      fs::remove(run.dir / "summary.json");
      running[Spawn(ChildArgs(binary, config_path, f.policies[run.policy], run.seed, run.dir,
                              f.duration, f.demand, run.seed == f.plot_seed),
                    run.dir / "stderr.log")] = pending[next - 1];
    }
    if (g_signal_count != signals_passed) {
      signals_passed = g_signal_count;
      for (const auto& [pid, index] : running) ::kill(pid, g_signal);
    }
    const auto ended = ReapOne(running);
    if (!ended) {
      std::this_thread::sleep_for(kPollInterval);
      continue;
    }
    const auto [pid, wait_status] = *ended;
    RecordEnded(outputs.runs[running[pid]], wait_status, f.policies, progress, err);
    running.erase(pid);
    progress.Update(++done);
  }
  progress.Finish();
  PoolOutcome outcome;
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.stop_signal = g_signal_count != 0 ? static_cast<int>(g_signal) : 0;
  return outcome;
}

// The rates against the scenario's insertion limit, so that a bad one stops the batch (exit 2,
// naming the flag) before any run starts. On a copy: the batch's config hash is the config
// file's, whatever the rates, so that batches at several demand levels merge into one report.
void CheckBatchDemand(const Args& args, const BatchFlags& f, config::Config cfg) {
  if (!f.rates.Configured()) return;
  std::optional<fs::path> config_dir = fs::absolute(*args.Get("config")).parent_path();
  if (f.rates.main_flow_vps) cfg.demand.main_flow_vps = f.rates.main_flow_vps;
  if (f.rates.ramp_flow_vps) cfg.demand.ramp_flow_vps = f.rates.ramp_flow_vps;
  (void)config::PrepareDemand(FindScenario(cfg.scenario, config_dir), cfg.demand,
                              {"--main-flow", "--ramp-flow"});
}

json RateJson(const std::optional<double>& rate) { return rate ? json(*rate) : json(nullptr); }

// comparison.json's meta: the batch's inputs, and what its runs' summaries say of the weights
// and SUMO (the first run that knows).
json BatchMeta(const BatchFlags& f, const BatchOutputs& outputs, const std::string& config_path,
               const std::string& config_hash, double config_duration_s, double wall_s) {
  json weights = nullptr;
  json weights_hash = nullptr;
  json sumo_version = nullptr;
  double runs_wall_s = 0.0;
  for (const BatchRun& run : outputs.runs) {
    if (!run.summary) continue;
    const json& meta = (*run.summary)["meta"];
    if (meta.is_object()) {
      if (weights_hash.is_null() && meta.contains("weights_hash"))
        weights_hash = meta["weights_hash"];
      if (weights.is_null() && meta.contains("weights")) weights = meta["weights"];
      if (sumo_version.is_null() && meta.contains("sumo_version"))
        sumo_version = meta["sumo_version"];
    }
    const json& metrics = (*run.summary)["metrics"];
    if (metrics.contains("wall_s") && metrics["wall_s"].is_number())
      runs_wall_s += metrics["wall_s"].get<double>();
  }
  std::vector<std::string> labels;
  for (const batch::PolicySpec& p : f.policies) labels.push_back(p.label);
  const std::string shard_text =
      std::to_string(f.shard.index) + "/" + std::to_string(f.shard.count);
  return {{"mergemu_git_revision", kGitRevision},
          {"sumo_version", sumo_version},
          {"config", config_path},
          {"config_hash", config_hash},
          {"weights", weights},
          {"weights_hash", weights_hash},
          {"seeds", f.seeds},
          {"policies", labels},
          {"shard", shard_text},
          {"shards", json::array({shard_text})},
          {"duration_s", f.duration ? json(std::stod(*f.duration)) : json(config_duration_s)},
          {"plot_seed", f.plot_seed},
          // Not compared by mergemu report: batches at several demand levels merge into one
          // report (docs/batch.md).
          {"main_flow_vps", RateJson(f.rates.main_flow_vps)},
          {"ramp_flow_vps", RateJson(f.rates.ramp_flow_vps)},
          {"wall_s", wall_s},
          {"runs_wall_s", runs_wall_s}};
}

// The closing lines and the exit code.
int FinishBatch(const BatchOutputs& outputs, const OutputsWritten& written, std::size_t ran,
                const PoolOutcome& pool, const fs::path& out_dir, Io io) {
  io.out << "mergemu batch: " << written.complete << " of " << outputs.runs.size()
         << " runs complete (" << ran << " to run now, in " << std::fixed << std::setprecision(1)
         << pool.wall_s << " s); " << (out_dir / "report.md").string() << ", "
         << (out_dir / "comparison.json").string() << "\n";
  if (pool.stop_signal != 0) {
    io.err << "mergemu batch: stopped by signal " << pool.stop_signal
           << "; the outputs cover what finished (partial); rerun the same command to resume\n";
    return 128 + pool.stop_signal;
  }
  if (written.not_complete > 0) {
    io.err << "mergemu batch: " << written.not_complete << " of " << outputs.runs.size()
           << " runs failed (listed under \"failures\" in "
           << (out_dir / "comparison.json").string()
           << "); the statistics cover the others; rerun the same command to retry them\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

int RunBatch(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  const BatchFlags f = ParseBatchFlags(args);
  // The config is loaded here too, so a bad one stops the batch before any run starts.
  const config::Config cfg = ConfigFromArgs(args);
  CheckBatchDemand(args, f, cfg);
  const std::string config_path = fs::absolute(*args.Get("config")).lexically_normal().string();
  const std::string config_hash = common::Fnv1a64Text(config::ToJson(cfg).dump());
  const fs::path binary = RunsBinary();
  const fs::path out_dir = args.Get("out").value_or("batch");
  fs::create_directories(out_dir / "runs");

  BatchOutputs outputs;
  outputs.policies = f.policies;
  outputs.seeds = f.seeds;
  outputs.bootstrap = f.bootstrap;
  outputs.plot_seed = f.plot_seed;
  const std::vector<std::size_t> pending = PlanRuns(f, out_dir, outputs);
  io.out << "mergemu batch: " << outputs.runs.size() << " runs in shard " << f.shard.index << "/"
         << f.shard.count << ": " << outputs.runs.size() - pending.size() << " already complete, "
         << pending.size() << " to run, "
         << std::min(f.jobs, std::max<std::size_t>(1, pending.size())) << " at once\n"
         << std::flush;

  const PoolOutcome pool = RunPool(f, binary, config_path, pending, outputs, io.err);
  for (BatchRun& run : outputs.runs) {
    if (run.status == "not_run") run.reason = "not started: the batch was stopped first";
  }
  outputs.meta = BatchMeta(f, outputs, config_path, config_hash, cfg.run.duration_s, pool.wall_s);
  if (pool.stop_signal != 0) {
    outputs.partial_reason = "stopped by signal " + std::to_string(pool.stop_signal) +
                             " before every run finished; rerun the same command to resume";
  }
  const OutputsWritten written = WriteBatchOutputs(outputs, out_dir, io.err);
  return FinishBatch(outputs, written, pending.size(), pool, out_dir, io);
}

}  // namespace mergemu::cli
