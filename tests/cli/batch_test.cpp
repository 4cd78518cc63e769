// `mergemu batch` end to end: real child processes of the mergemu executable against a real sumo
// on the Bronx scenario, short runs; resume, a failing run, shards and bad flags.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/runs_csv.hpp"

namespace mergemu::cli {
namespace {

using config::ReadRunsCsv;
using testing::Outcome;
using testing::ReadSummary;
using testing::RunWith;

namespace fs = std::filesystem;

extern "C" char** environ;

// `mergemu ARGS...` as a child process leading a process group of its own; returns its pid.
pid_t SpawnMergemu(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> full = {MERGEMU_BINARY};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : full) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, argv[0], &actions, &attributes, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);
  return error == 0 ? pid : -1;
}

// The pids whose parent is `parent`, from /proc/<pid>/stat (field 4).
std::vector<pid_t> ChildrenOf(pid_t parent) {
  std::vector<pid_t> children;
  for (const auto& entry : fs::directory_iterator("/proc")) {
    const std::string name = entry.path().filename();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "stat");
    std::string stat;
    std::getline(in, stat);
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    char state = 0;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent) children.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return children;
}

bool SummaryComplete(const fs::path& file) {
  std::ifstream in(file);
  if (!in) return false;
  try {
    return nlohmann::json::parse(in).value("complete", false);
  } catch (const nlohmann::json::exception&) {
    return false;
  }
}

// The complete runs' summary.json files under DIR/runs, by run, with (inode, mtime).
std::map<std::string, std::pair<ino_t, std::int64_t>> CompleteSummaries(const fs::path& dir) {
  std::map<std::string, std::pair<ino_t, std::int64_t>> found;
  if (!fs::exists(dir / "runs")) return found;
  for (const auto& run : fs::directory_iterator(dir / "runs")) {
    const fs::path file = run.path() / "summary.json";
    struct stat st {};
    if (!SummaryComplete(file) || ::stat(file.c_str(), &st) != 0) continue;
    found[run.path().filename()] = {
        st.st_ino, static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
  }
  return found;
}

class BatchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    ::setenv("MERGEMU_BINARY", MERGEMU_BINARY, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-batch-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> Batch(const std::string& seeds, const std::string& policies,
                                 const std::string& duration = "30") const {
    return {"batch",
            "--config",
            std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json",
            "--seeds",
            seeds,
            "--policies",
            policies,
            "--duration",
            duration,
            "--jobs",
            "2",
            "--resamples",
            "2000",
            "--out",
            dir_.string()};
  }
  nlohmann::json Comparison() const {
    return nlohmann::json::parse(std::ifstream(dir_ / "comparison.json"));
  }

  fs::path dir_;
};

TEST_F(BatchTest, RejectsMissingSeedsBadPoliciesAndBadShard) {
  const std::string config = std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  const Outcome no_seeds = RunWith({"batch", "--config", config, "--out", dir_.string()});
  EXPECT_EQ(no_seeds.code, kExitBadInput);
  EXPECT_NE(no_seeds.err.find("--seeds is required"), std::string::npos) << no_seeds.err;
  const Outcome bad_policy = RunWith({"batch", "--config", config, "--seeds", "1-2", "--policies",
                                      "fixed:0.5,best", "--out", dir_.string()});
  EXPECT_EQ(bad_policy.code, kExitBadInput);
  EXPECT_NE(bad_policy.err.find("'best'"), std::string::npos) << bad_policy.err;
  const Outcome bad_shard = RunWith(
      {"batch", "--config", config, "--seeds", "1-2", "--shard", "3/2", "--out", dir_.string()});
  EXPECT_EQ(bad_shard.code, kExitBadInput);
  EXPECT_NE(bad_shard.err.find("--shard = 3/2"), std::string::npos) << bad_shard.err;
  EXPECT_FALSE(fs::exists(dir_ / "runs"));
}

TEST_F(BatchTest, RejectsBadPenetrationsBeforeAnyRunStarts) {
  const auto with = [&](const std::string& policies, const std::string& shares) {
    std::vector<std::string> args = Batch("1", policies);
    args.insert(args.end(), {"--penetrations", shares});
    return RunWith(args);
  };
  const Outcome above = with("fixed:0.5", "0.5,1.5");
  EXPECT_EQ(above.code, kExitBadInput);
  EXPECT_EQ(above.err,
            "mergemu batch: --penetrations = 0.5,1.5: '1.5' expected a share in [0, 1] (see "
            "mergemu batch --help)\n");
  const Outcome twice = with("fixed:0.5", "1,1");
  EXPECT_EQ(twice.code, kExitBadInput);
  EXPECT_NE(twice.err.find("'1' given twice"), std::string::npos) << twice.err;
  const Outcome both = with("fixed:0.5@0.5", "1");
  EXPECT_EQ(both.code, kExitBadInput);
  EXPECT_NE(both.err.find("already names its penetration"), std::string::npos) << both.err;
  const Outcome bad_at = RunWith(Batch("1", "learned@2"));
  EXPECT_EQ(bad_at.code, kExitBadInput);
  EXPECT_NE(bad_at.err.find("'learned@2' expected @P with P in [0, 1]"), std::string::npos)
      << bad_at.err;
  EXPECT_FALSE(fs::exists(dir_ / "runs"));
}

TEST_F(BatchTest, PenetrationsSweepEveryPolicyAndTheReportDrawsThemAgainstIt) {
  // Two policies at two penetrations, one seed: four runs, each at its own share, compared
  // within its share, and the figure of the main metrics against the penetration.
  std::vector<std::string> args = Batch("1", "fixed:0.5,fixed:1.0", "20");
  args.insert(args.end(), {"--penetrations", "0.5,1"});
  const Outcome o = RunWith(args);
  ASSERT_EQ(o.code, kExitOk) << o.out << o.err;
  const config::RunsTable table = ReadRunsCsv((dir_ / "runs.csv").string());
  ASSERT_EQ(table.rows.size(), 4u);
  const std::vector<std::string> labels{"fixed:0.5@0.5", "fixed:1.0@0.5", "fixed:0.5@1",
                                        "fixed:1.0@1"};
  for (std::size_t k = 0; k < 4; ++k) {
    const config::RunsRow& row = table.rows[k];
    EXPECT_EQ(row.policy, labels[k]);
    EXPECT_EQ(row.status, "ok");
    // runs.csv records the share; the run ran at it.
    const double share = k < 2 ? 0.5 : 1.0;
    EXPECT_EQ(row.metrics.at("penetration").get<double>(), share) << row.policy;
    std::string run_dir = row.policy + "-1";  // fixed:0.5@0.5 runs in fixed-0.5@0.5-1.
    run_dir[5] = '-';
    const fs::path run = dir_ / "runs" / run_dir;
    EXPECT_EQ(ReadSummary(run / "summary.json")["meta"]["config"]["loop"]["penetration"], share);
  }
  const nlohmann::json c = Comparison();
  EXPECT_EQ(c["policies"], nlohmann::json(labels));
  const nlohmann::json& vs = c["metrics"]["merges"]["vs_baseline"];
  ASSERT_EQ(vs.size(), 2u);  // Each policy against the first at its own penetration.
  EXPECT_EQ(vs["fixed:1.0@0.5"]["baseline"], "fixed:0.5@0.5");
  EXPECT_EQ(vs["fixed:1.0@1"]["baseline"], "fixed:0.5@1");
  std::stringstream report;
  report << std::ifstream(dir_ / "report.md").rdbuf();
  EXPECT_NE(report.str().find("policy minus fixed:0.5 at the same penetration"), std::string::npos);
  EXPECT_NE(report.str().find("plots/penetration.png"), std::string::npos);
  // penetration.dat: a block per policy, a row per run, by share.
  std::ifstream data(dir_ / "plots" / "penetration.dat");
  std::map<double, int> rows_at;
  for (std::string line; std::getline(data, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream cells(line);
    int seed = 0;
    double share = 0.0;
    cells >> seed >> share;
    ++rows_at[share];
  }
  EXPECT_EQ(rows_at, (std::map<double, int>{{0.5, 2}, {1.0, 2}}));
  EXPECT_GT(fs::file_size(dir_ / "plots" / "penetration.png"), 0u);
  // A time-space diagram per policy and penetration, of the plot seed's run.
  for (const char* name : {"fixed-0.5@0.5", "fixed-1.0@0.5", "fixed-0.5@1", "fixed-1.0@1"}) {
    EXPECT_GT(fs::file_size(dir_ / "plots" / ("time_space-" + std::string(name) + ".png")), 0u)
        << name;
  }
}

TEST_F(BatchTest, RunsPairsWritesOutputsAndResumesOnlyWhatIsMissing) {
  std::vector<std::string> args = Batch("1-2", "fixed:0.5,fixed:1.0");
  const Outcome first = RunWith(args);
  ASSERT_EQ(first.code, kExitOk) << first.out << first.err;
  EXPECT_NE(first.out.find("0 already complete, 4 to run"), std::string::npos) << first.out;

  const config::RunsTable runs_csv = ReadRunsCsv((dir_ / "runs.csv").string());
  ASSERT_EQ(runs_csv.rows.size(), 4u);
  EXPECT_NE(std::find(runs_csv.metrics.begin(), runs_csv.metrics.end(), "merges"),
            runs_csv.metrics.end());
  for (const config::RunsRow& row : runs_csv.rows) {
    EXPECT_EQ(row.status, "ok");
    EXPECT_TRUE(row.metrics.count("merges")) << row.seed << " " << row.policy;
  }

  const nlohmann::json c = Comparison();
  EXPECT_EQ(c["baseline"], "fixed:0.5");
  EXPECT_EQ(c["meta"]["seeds"], nlohmann::json({1, 2}));
  EXPECT_EQ(c["runs"]["failed"], 0);
  EXPECT_EQ(c["bootstrap"]["resamples"], 2000);
  const nlohmann::json& merges = c["metrics"]["merges"];
  EXPECT_EQ(merges["per_policy"]["fixed:0.5"]["count"], 2);
  const nlohmann::json& d = merges["vs_baseline"]["fixed:1.0"];
  EXPECT_EQ(d["pairs"], 2);
  EXPECT_LE(d["ci_low"].get<double>(), d["mean_difference"].get<double>());
  EXPECT_GE(d["ci_high"].get<double>(), d["mean_difference"].get<double>());
  // The CSV and the comparison agree: the baseline's mean merges is the mean of its rows.
  double sum = 0.0;
  for (const config::RunsRow& row : runs_csv.rows)
    if (row.policy == "fixed:0.5") sum += row.metrics.at("merges").get<double>();
  EXPECT_DOUBLE_EQ(merges["per_policy"]["fixed:0.5"]["mean"].get<double>(), sum / 2.0);

  // Two seeds: the report warns that its intervals rest on fewer than 10 paired seeds, on top.
  std::stringstream report;
  report << std::ifstream(dir_ / "report.md").rdbuf();
  const auto warning = report.str().find("**Warning: ");
  EXPECT_NE(warning, std::string::npos) << report.str();
  EXPECT_NE(report.str().find("intervals rest on fewer than 10 paired seeds (the fewest: "),
            std::string::npos);
  EXPECT_LT(warning, report.str().find("## Main metrics"));
  std::stringstream html;
  html << std::ifstream(dir_ / "report.html").rdbuf();
  EXPECT_NE(html.str().find("fewer than 10 paired seeds"), std::string::npos);
  // Panel titles are words with units, not metric keys.
  std::stringstream script;
  script << std::ifstream(dir_ / "plots" / "metrics.gp").rdbuf();
  EXPECT_NE(script.str().find("set title 'minimum main-road spacing (m)'"), std::string::npos);
  EXPECT_EQ(script.str().find("set title 'min_spacing_m'"), std::string::npos);

  // Only the plot seed's (the first seed's) runs wrote trajectories.
  const fs::path runs = dir_ / "runs";
  EXPECT_TRUE(fs::exists(runs / "fixed-1.0-1" / "trajectories.csv"));
  EXPECT_FALSE(fs::exists(runs / "fixed-1.0-2" / "trajectories.csv"));

  // Resume: only the run whose summary is gone and the plot-seed run whose trajectories are
  // gone run again; the others are not touched.
  const auto kept_time = fs::last_write_time(runs / "fixed-0.5-1" / "summary.json");
  fs::remove(runs / "fixed-1.0-2" / "summary.json");
  fs::remove(runs / "fixed-1.0-1" / "trajectories.csv");
  const Outcome second = RunWith(args);
  ASSERT_EQ(second.code, kExitOk) << second.out << second.err;
  EXPECT_NE(second.out.find("2 already complete, 2 to run"), std::string::npos) << second.out;
  EXPECT_TRUE(fs::exists(runs / "fixed-1.0-2" / "summary.json"));
  EXPECT_TRUE(fs::exists(runs / "fixed-1.0-1" / "trajectories.csv"));
  EXPECT_EQ(fs::last_write_time(runs / "fixed-0.5-1" / "summary.json"), kept_time);
  // The rerun is the same seeded simulation, so the seeded statistics are unchanged.
  const nlohmann::json again = Comparison();
  EXPECT_EQ(again["metrics"]["merges"], merges);
  EXPECT_EQ(again["metrics"]["min_spacing_m"], c["metrics"]["min_spacing_m"]);
}

// The merges.jsonl records of one run, parsed line by line.
std::vector<nlohmann::json> MergeLines(const fs::path& file) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

TEST_F(BatchTest, LearnedRawRunsBesideLearnedAndIsComparedToTheBaseline) {
  // The uncertified network (learned-raw) beside the certified one, against fixed 0.5: each run
  // ran its own policy (its summary and its merges say so), and the comparison pairs both with
  // the baseline.
  const Outcome o = RunWith(Batch("1", "fixed:0.5,learned-raw,learned", "60"));
  ASSERT_EQ(o.code, kExitOk) << o.out << o.err;
  const std::vector<config::RunsRow> rows = ReadRunsCsv((dir_ / "runs.csv").string()).rows;
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1].policy, "learned-raw");
  EXPECT_EQ(rows[1].status, "ok");
  const fs::path raw = dir_ / "runs" / "learned-raw-1";
  EXPECT_EQ(ReadSummary(raw / "summary.json")["meta"]["policy"], "learned-raw");
  EXPECT_EQ(ReadSummary(dir_ / "runs" / "learned-1" / "summary.json")["meta"]["policy"], "learned");
  const std::vector<nlohmann::json> merges = MergeLines(raw / "merges.jsonl");
  ASSERT_FALSE(merges.empty()) << "seed 1 merges within 60 s";
  for (const nlohmann::json& m : merges) {
    EXPECT_EQ(m["policy"], "learned-raw");
    // The raw network's mu is used as it is: never refined, replaced or taken from the baseline.
    EXPECT_TRUE(m["gain_decision"] == "network" || m["gain_decision"] == "none") << m.dump();
  }
  const nlohmann::json c = Comparison();
  EXPECT_EQ(c["policies"], nlohmann::json({"fixed:0.5", "learned-raw", "learned"}));
  for (const char* policy : {"learned-raw", "learned"}) {
    const nlohmann::json& d = c["metrics"]["merged_peak_abs_accel_mean"]["vs_baseline"][policy];
    EXPECT_EQ(d["pairs"], 1) << policy;
    EXPECT_EQ(c["metrics"]["merges"]["per_policy"][policy]["count"], 1) << policy;
  }
  std::stringstream report;
  report << std::ifstream(dir_ / "report.md").rdbuf();
  EXPECT_NE(report.str().find("learned-raw"), std::string::npos);
}

TEST_F(BatchTest, FailingRunIsRecordedAndTheBatchGoesOn) {
  std::vector<std::string> args = Batch("1", "fixed:0.5,fixed:99");
  const Outcome o = RunWith(args);
  EXPECT_EQ(o.code, kExitFailure);
  EXPECT_NE(o.err.find("fixed:99 seed 1 failed (exit 2)"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("1 of 2 runs failed"), std::string::npos) << o.err;
  const std::vector<config::RunsRow> rows = ReadRunsCsv((dir_ / "runs.csv").string()).rows;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].policy, "fixed:0.5");
  EXPECT_EQ(rows[0].status, "ok");
  EXPECT_EQ(rows[1].policy, "fixed:99");
  EXPECT_EQ(rows[1].status, "failed");
  EXPECT_EQ(rows[1].exit_code, 2);
  EXPECT_TRUE(rows[1].metrics.empty());
  const nlohmann::json c = Comparison();
  ASSERT_EQ(c["failures"].size(), 1u);
  EXPECT_EQ(c["failures"][0]["exit_code"], 2);
  EXPECT_NE(c["failures"][0]["stderr_tail"].get<std::string>().find("fixed_mu = 99"),
            std::string::npos);
  EXPECT_EQ(c["metrics"]["merges"]["per_policy"]["fixed:0.5"]["count"], 1);
  EXPECT_EQ(c["metrics"]["merges"]["vs_baseline"]["fixed:99"]["status"], "no_pairs");
}

TEST_F(BatchTest, ShardRunsItsSliceOnly) {
  // Pairs seed-major: (1, fixed:0.5), (1, fixed:99), (2, fixed:0.5), (2, fixed:99); shard 2/2
  // holds the 2nd and 4th, both of which fail fast without starting sumo.
  std::vector<std::string> args = Batch("1-2", "fixed:0.5,fixed:99");
  args.insert(args.end(), {"--shard", "2/2"});
  const Outcome o = RunWith(args);
  EXPECT_EQ(o.code, kExitFailure);
  EXPECT_NE(o.out.find("2 runs in shard 2/2"), std::string::npos) << o.out;
  const std::vector<config::RunsRow> rows = ReadRunsCsv((dir_ / "runs.csv").string()).rows;
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].seed, 1u);
  EXPECT_EQ(rows[0].policy, "fixed:99");
  EXPECT_EQ(rows[1].seed, 2u);
  EXPECT_EQ(rows[1].policy, "fixed:99");
  EXPECT_FALSE(fs::exists(dir_ / "runs" / "fixed-0.5-1"));
  EXPECT_EQ(Comparison()["meta"]["shard"], "2/2");
}

TEST_F(BatchTest, KilledMidwayResumesWithoutRepeatingCompleteRuns) {
  // One run at a time: kill the batch (SIGKILL, with its runs and their sumo) once a run is
  // complete and before all are.
  std::vector<std::string> args = Batch("1-2", "fixed:0.5,fixed:1.0", "20");
  *(std::find(args.begin(), args.end(), "--jobs") + 1) = "1";
  const std::vector<std::string> child(args.begin(), args.end());
  const pid_t batch = SpawnMergemu(child, dir_ / "killed.log");
  ASSERT_GT(batch, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  while (CompleteSummaries(dir_).empty() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  // Stopped first, so that it starts no run while its runs are found and killed.
  ::kill(batch, SIGSTOP);
  for (pid_t run : ChildrenOf(batch)) ::kill(-run, SIGKILL);
  ::kill(-batch, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(batch, &status, 0), batch);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto before = CompleteSummaries(dir_);
  ASSERT_GE(before.size(), 1u);
  ASSERT_LT(before.size(), 4u) << "the batch ended before it was killed";
  EXPECT_FALSE(fs::exists(dir_ / "comparison.json"));

  const Outcome rerun = RunWith(args);
  ASSERT_EQ(rerun.code, kExitOk) << rerun.out << rerun.err;
  const std::string expected = std::to_string(before.size()) + " already complete, " +
                               std::to_string(4 - before.size()) + " to run";
  EXPECT_NE(rerun.out.find(expected), std::string::npos) << rerun.out;
  const auto after = CompleteSummaries(dir_);
  EXPECT_EQ(after.size(), 4u);
  for (const auto& [run, identity] : before) {
    ASSERT_TRUE(after.count(run)) << run;
    EXPECT_EQ(after.at(run), identity) << run << " was run again";
  }
  const nlohmann::json c = Comparison();
  EXPECT_EQ(c["runs"]["complete"], 4);
  EXPECT_EQ(c["runs"]["by_status"]["ok_resumed"], before.size());
  EXPECT_FALSE(c["partial"].get<bool>());
}

// True when a file whose name starts with `prefix` in `dir` has more than `bytes` bytes.
bool GrownPast(const fs::path& dir, const std::string& prefix, std::uintmax_t bytes) {
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename();
    if (name.rfind(prefix, 0) == 0 && entry.file_size(error) > bytes) return true;
  }
  return false;
}

// A run writes into a staging folder beside its own, ".<run>.partial-<pid>", until it ends.
bool StagingGrownPast(const fs::path& runs, const std::string& run, std::uintmax_t bytes) {
  std::error_code error;
  const std::string prefix = "." + run + ".partial-";
  for (const auto& entry : fs::directory_iterator(runs, error)) {
    if (entry.path().filename().string().rfind(prefix, 0) == 0 &&
        GrownPast(entry.path(), "trajectories.csv", bytes)) {
      return true;
    }
  }
  return false;
}

TEST_F(BatchTest, StopSignalIsPassedOnToTheRunsAndTheOutputsArePartial) {
  // Seed 1 (the plot seed, so both runs write trajectories) under three policies, two at once,
  // long runs. SIGTERM to the batch once both runs are stepping (their trajectories grow): each
  // stops in order (complete: false), the third does not start, the outputs say partial, the
  // exit is 128 + 15.
  const pid_t batch =
      SpawnMergemu(Batch("1", "fixed:0.5,fixed:1.0,fixed:2.0", "3600"), dir_ / "stopped.log");
  ASSERT_GT(batch, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  constexpr std::uintmax_t kSomeRows = 4096;
  const auto stepping = [&] {
    return StagingGrownPast(dir_ / "runs", "fixed-0.5-1", kSomeRows) &&
           StagingGrownPast(dir_ / "runs", "fixed-1.0-1", kSomeRows);
  };
  while (!stepping() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(stepping());
  ::kill(batch, SIGTERM);
  int status = 0;
  ASSERT_EQ(::waitpid(batch, &status, 0), batch);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
  const nlohmann::json c = Comparison();
  EXPECT_TRUE(c["partial"].get<bool>());
  EXPECT_NE(c["partial_reason"].get<std::string>().find("signal 15"), std::string::npos);
  EXPECT_EQ(c["runs"]["complete"], 0);
  EXPECT_EQ(c["runs"]["by_status"]["not_run"], 1);
  EXPECT_FALSE(fs::exists(dir_ / "runs" / "fixed-2.0-1"));
  for (const char* run : {"fixed-0.5-1", "fixed-1.0-1"}) {
    const auto summary = ReadSummary(dir_ / "runs" / run / "summary.json");
    EXPECT_FALSE(summary["complete"].get<bool>()) << run;
    // The run's signal handler restarts interrupted calls, so a SIGTERM that lands while
    // libtraci waits in recv() is not taken for a lost SUMO.
    EXPECT_EQ(summary.value("stop_reason", ""), "stopped by SIGTERM") << run;
  }
  std::stringstream report;
  report << std::ifstream(dir_ / "report.md").rdbuf();
  EXPECT_NE(report.str().find("**Partial:** stopped by signal 15"), std::string::npos)
      << report.str();
}

TEST_F(BatchTest, HangupIsPassedOnToTheRunsLikeSigterm) {
  // A closed terminal or SSH session: SIGHUP reaches the batch, which passes it on; each run
  // stops in order and says so, and the batch exits 128 + 1.
  const pid_t batch = SpawnMergemu(Batch("1", "fixed:0.5,fixed:1.0", "3600"), dir_ / "hup.log");
  ASSERT_GT(batch, 0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  const auto stepping = [&] {
    return StagingGrownPast(dir_ / "runs", "fixed-0.5-1", 4096) &&
           StagingGrownPast(dir_ / "runs", "fixed-1.0-1", 4096);
  };
  while (!stepping() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_TRUE(stepping());
  ::kill(batch, SIGHUP);
  int status = 0;
  ASSERT_EQ(::waitpid(batch, &status, 0), batch);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 128 + SIGHUP);
  for (const char* run : {"fixed-0.5-1", "fixed-1.0-1"}) {
    const auto summary = ReadSummary(dir_ / "runs" / run / "summary.json");
    EXPECT_FALSE(summary["complete"].get<bool>()) << run;
    EXPECT_EQ(summary.value("stop_reason", ""), "stopped by SIGHUP") << run;
  }
}

}  // namespace
}  // namespace mergemu::cli
