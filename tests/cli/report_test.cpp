// `mergemu report` and the batch's report, end to end with real runs (short ones) of the Bronx
// scenario: shards merged equal the unsharded batch; directories that disagree are refused; runs
// that fail (a bad config for one run, SUMO killed in another) are reported, the batch goes on,
// and the report and its plots are written.
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/runs_csv.hpp"
#include "mergemu/config/trajectories_csv.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;
using nlohmann::json;

std::string ReadText(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

json ReadJson(const fs::path& file) { return json::parse(std::ifstream(file)); }

// The same as IsWallClockMetric in mergemu/batch/report.hpp, restated: these columns time the
// machine and differ between two runs of one seeded simulation.
bool TimesTheMachine(const std::string& name) {
  const auto ends = [&](const std::string& s) {
    return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  return name == "wall_s" || ends("_wall_s") || ends("_us_per_step") || name == "steps_per_second";
}

bool NonEmptyFile(const fs::path& file) {
  return fs::is_regular_file(file) && fs::file_size(file) > 0;
}

std::size_t Count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto pos = text.find(needle); pos != std::string::npos; pos = text.find(needle, pos + 1))
    ++n;
  return n;
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    ::setenv("MERGEMU_BINARY", MERGEMU_BINARY, 1);
    ::unsetenv("MERGEMU_GNUPLOT");
    dir_ = fs::temp_directory_path() /
           ("mergemu-report-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    ::setenv("MERGEMU_BINARY", MERGEMU_BINARY, 1);
    ::unsetenv("MERGEMU_GNUPLOT");
    fs::remove_all(dir_);
  }

  static std::string Config() {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  std::vector<std::string> Batch(const std::string& seeds, const std::string& policies,
                                 const fs::path& out) const {
    return {"batch",      "--config",    Config(),     "--seeds", seeds,
            "--policies", policies,      "--duration", "20",      "--jobs",
            "2",          "--resamples", "2000",       "--out",   out.string()};
  }

  fs::path dir_;
};

TEST_F(ReportTest, RejectsNoDirectoriesNoOutAndADirectoryThatIsNoBatch) {
  const Outcome none = RunWith({"report", "--out", dir_.string()});
  EXPECT_EQ(none.code, kExitBadInput);
  EXPECT_NE(none.err.find("expected at least one batch directory"), std::string::npos) << none.err;
  const Outcome no_out = RunWith({"report", dir_.string()});
  EXPECT_EQ(no_out.code, kExitBadInput);
  EXPECT_NE(no_out.err.find("--out is required"), std::string::npos) << no_out.err;
  const Outcome not_batch = RunWith({"report", dir_.string(), "--out", (dir_ / "o").string()});
  EXPECT_EQ(not_batch.code, kExitBadInput);
  EXPECT_NE(not_batch.err.find("comparison.json: cannot read"), std::string::npos) << not_batch.err;
}

TEST_F(ReportTest, ShardsMergedEqualTheUnshardedBatchAndDisagreeingOnesAreRefused) {
  const std::string seeds = "1-2";
  const std::string policies = "fixed:0.5,learned";
  const Outcome full = RunWith(Batch(seeds, policies, dir_ / "full"));
  ASSERT_EQ(full.code, kExitOk) << full.out << full.err;
  for (const char* shard : {"1/2", "2/2"}) {
    std::vector<std::string> args =
        Batch(seeds, policies, dir_ / (std::string("shard") + shard[0]));
    args.insert(args.end(), {"--shard", shard});
    const Outcome o = RunWith(args);
    ASSERT_EQ(o.code, kExitOk) << o.out << o.err;
  }
  // Only the plot seed's runs (the first seed) wrote trajectories.
  EXPECT_TRUE(NonEmptyFile(dir_ / "full" / "runs" / "learned-1" / "trajectories.csv"));
  EXPECT_FALSE(fs::exists(dir_ / "full" / "runs" / "learned-2" / "trajectories.csv"));

  const fs::path merged = dir_ / "merged";
  const Outcome report = RunWith(
      {"report", (dir_ / "shard1").string(), (dir_ / "shard2").string(), "--out", merged.string()});
  ASSERT_EQ(report.code, kExitOk) << report.out << report.err;
  EXPECT_NE(report.out.find("4 of 4 runs complete"), std::string::npos) << report.out;

  // runs.csv: the same header and rows, but for the columns that time the machine.
  const config::RunsTable a = config::ReadRunsCsv((dir_ / "full" / "runs.csv").string());
  const config::RunsTable b = config::ReadRunsCsv((merged / "runs.csv").string());
  ASSERT_EQ(a.rows.size(), 4u);
  ASSERT_EQ(b.rows.size(), a.rows.size());
  ASSERT_EQ(b.metrics, a.metrics);
  std::size_t compared = 0;
  for (std::size_t r = 0; r < a.rows.size(); ++r) {
    EXPECT_EQ(b.rows[r].seed, a.rows[r].seed) << "row " << r;
    EXPECT_EQ(b.rows[r].policy, a.rows[r].policy) << "row " << r;
    EXPECT_EQ(b.rows[r].status, a.rows[r].status) << "row " << r;
    EXPECT_EQ(b.rows[r].exit_code, a.rows[r].exit_code) << "row " << r;
    for (const std::string& metric : a.metrics) {
      if (TimesTheMachine(metric)) continue;
      const auto in_a = a.rows[r].metrics.find(metric);
      const auto in_b = b.rows[r].metrics.find(metric);
      ASSERT_EQ(in_b == b.rows[r].metrics.end(), in_a == a.rows[r].metrics.end()) << metric;
      if (in_a != a.rows[r].metrics.end()) {
        EXPECT_EQ(in_b->second, in_a->second) << "row " << r << " column " << metric;
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 4u * 20u);

  // comparison.json: every statistic of every metric that is not a timing, bit for bit.
  const json ca = ReadJson(dir_ / "full" / "comparison.json");
  const json cb = ReadJson(merged / "comparison.json");
  ASSERT_EQ(ca["metrics"].size(), cb["metrics"].size());
  for (const auto& [name, value] : ca["metrics"].items()) {
    if (TimesTheMachine(name)) continue;
    EXPECT_EQ(cb["metrics"][name], value) << name;
  }
  EXPECT_EQ(cb["bootstrap"], ca["bootstrap"]);
  EXPECT_EQ(cb["meta"]["config_hash"], ca["meta"]["config_hash"]);
  EXPECT_EQ(cb["meta"]["seeds"], json({1, 2}));
  EXPECT_EQ(cb["meta"]["shards"].size(), 2u);
  EXPECT_FALSE(cb["partial"].get<bool>());
  EXPECT_EQ(cb["plots"]["plot_seed"], 1);
  const std::string html = ReadText(merged / "report.html");
  EXPECT_EQ(Count(html, "src=\"data:image/png;base64,"), 5u);  // merge, metrics, mu, 2 time-space.
  const std::string md = ReadText(merged / "report.md");
  EXPECT_NE(md.find("learned lowers the merging vehicles' mean peak |a|"), std::string::npos) << md;

  // One shard alone: the other shard's runs are missing and the report is partial.
  const Outcome half =
      RunWith({"report", (dir_ / "shard1").string(), "--out", (dir_ / "half").string()});
  EXPECT_EQ(half.code, kExitFailure);
  const json ch = ReadJson(dir_ / "half" / "comparison.json");
  EXPECT_TRUE(ch["partial"].get<bool>());
  EXPECT_EQ(ch["runs"]["by_status"]["missing"], 2);

  // The same directory twice is the same runs twice: accepted.
  const Outcome twice = RunWith({"report", (dir_ / "full").string(), (dir_ / "full").string(),
                                 "--out", (dir_ / "twice").string()});
  EXPECT_EQ(twice.code, kExitOk) << twice.err;

  // A copy of a shard whose run has another result: refused, naming it.
  fs::copy(dir_ / "shard1", dir_ / "altered", fs::copy_options::recursive);
  const fs::path altered = dir_ / "altered" / "runs" / "fixed-0.5-1" / "summary.json";
  json summary = testing::ReadSummary(altered);
  summary["metrics"]["merges"] = summary["metrics"]["merges"].get<int>() + 1;
  std::ofstream(altered) << summary.dump();
  const Outcome conflict =
      RunWith({"report", (dir_ / "shard1").string(), (dir_ / "altered").string(), "--out",
               (dir_ / "conflict").string()});
  EXPECT_EQ(conflict.code, kExitBadInput);
  EXPECT_NE(conflict.err.find("seed 1 policy fixed:0.5 appears twice with different results: "
                              "merges"),
            std::string::npos)
      << conflict.err;

  // A shard of another config: refused.
  const fs::path other = dir_ / "altered" / "comparison.json";
  json c = ReadJson(other);
  c["meta"]["config_hash"] = "fnv1a64:0000000000000000";
  std::ofstream(other) << c.dump();
  const Outcome disagree =
      RunWith({"report", (dir_ / "shard1").string(), (dir_ / "altered").string(), "--out",
               (dir_ / "disagree").string()});
  EXPECT_EQ(disagree.code, kExitBadInput);
  EXPECT_NE(disagree.err.find("the directories disagree on config_hash"), std::string::npos)
      << disagree.err;
  EXPECT_FALSE(fs::exists(dir_ / "disagree" / "comparison.json"));
}

// A wrapper standing in for MERGEMU_BINARY: seed 2 with mu 1 gets a config that fails
// validation (exit 2 before SUMO starts); seed 2 with mu 0.5 runs long, with trajectories so
// that its stepping shows (the temporary file grows past 4 KiB), and then its sumo is killed with
// SIGKILL (the run loses SUMO: exit 3, complete: false).
constexpr const char* kWrapper = R"sh(#!/bin/bash
args=("$@")
seed=""; mu=""; out=""
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[$i]}" in
    --seed) seed="${args[$((i + 1))]}" ;;
    --mu) mu="${args[$((i + 1))]}" ;;
    --out) out="${args[$((i + 1))]}" ;;
  esac
done
if [ "$seed" = 2 ] && [ "$mu" = 1 ]; then
  for ((i = 0; i < ${#args[@]}; i++)); do
    [ "${args[$i]}" = --config ] && args[$((i + 1))]="$BAD_CONFIG"
  done
  exec "$REAL_MERGEMU" "${args[@]}"
fi
if [ "$seed" = 2 ] && [ "$mu" = 0.5 ]; then
  long=()
  for ((i = 0; i < ${#args[@]}; i++)); do
    case "${args[$i]}" in
      --no-trajectories) ;;
      --duration) long+=(--duration 3600); i=$((i + 1)) ;;
      *) long+=("${args[$i]}") ;;
    esac
  done
  "$REAL_MERGEMU" "${long[@]}" &
  run=$!
  for ((k = 0; k < 1200; k++)); do
    # The run writes into a staging folder beside its own until it ends.
    [ -n "$(find "$(dirname "$out")" -path "*/.$(basename "$out").partial-*" \
      -name 'trajectories.csv*' -size +4k 2> /dev/null)" ] && break
    sleep 0.05
  done
  pkill -KILL -P "$run" sumo
  wait "$run"
  exit $?
fi
exec "$REAL_MERGEMU" "${args[@]}"
)sh";

TEST_F(ReportTest, FailingRunsAreReportedTheBatchGoesOnAndTheReportHasItsPlots) {
  const fs::path wrapper = dir_ / "mergemu-wrapper.sh";
  std::ofstream(wrapper) << kWrapper;
  fs::permissions(wrapper, fs::perms::owner_all);
  const fs::path bad_config = dir_ / "bad.json";
  std::ofstream(bad_config) << R"({"controller": {"min_spacing_m": -1.0}})";
  ::setenv("REAL_MERGEMU", MERGEMU_BINARY, 1);
  ::setenv("BAD_CONFIG", bad_config.c_str(), 1);
  ::setenv("MERGEMU_BINARY", wrapper.c_str(), 1);

  const fs::path out = dir_ / "batch";
  const Outcome o = RunWith(Batch("1-2", "fixed:0.5,fixed:1.0", out));
  EXPECT_EQ(o.code, kExitFailure) << o.out << o.err;
  EXPECT_NE(o.err.find("2 of 4 runs failed"), std::string::npos) << o.err;

  const std::vector<config::RunsRow> rows = config::ReadRunsCsv((out / "runs.csv").string()).rows;
  ASSERT_EQ(rows.size(), 4u);
  // Seed-major: (1, 0.5), (1, 1.0), (2, 0.5), (2, 1.0).
  EXPECT_EQ(rows[0].status, "ok");
  EXPECT_EQ(rows[1].status, "ok");
  EXPECT_EQ(rows[2].policy, "fixed:0.5");
  EXPECT_EQ(rows[2].status, "failed");
  EXPECT_EQ(rows[2].exit_code, 3);
  EXPECT_EQ(rows[3].policy, "fixed:1.0");
  EXPECT_EQ(rows[3].status, "failed");
  EXPECT_EQ(rows[3].exit_code, 2);
  const json killed = testing::ReadSummary(out / "runs" / "fixed-0.5-2" / "summary.json");
  EXPECT_FALSE(killed["complete"].get<bool>());

  const json c = ReadJson(out / "comparison.json");
  ASSERT_EQ(c["failures"].size(), 2u);
  std::set<int> codes;
  for (const json& f : c["failures"]) codes.insert(f["exit_code"].get<int>());
  EXPECT_EQ(codes, (std::set<int>{2, 3}));
  EXPECT_NE(c["failures"][1]["stderr_tail"].get<std::string>().find("min_spacing_m"),
            std::string::npos)
      << c["failures"][1];
  EXPECT_EQ(c["metrics"]["merges"]["per_policy"]["fixed:0.5"]["count"], 1);
  EXPECT_EQ(c["metrics"]["merges"]["vs_baseline"]["fixed:1.0"]["pairs"], 1);

  // The report: plots drawn (PNG and SVG), inline in the HTML page, the failures listed.
  for (const char* name : {"merge", "metrics", "mu"}) {
    EXPECT_TRUE(NonEmptyFile(out / "plots" / (std::string(name) + ".png"))) << name;
    EXPECT_TRUE(NonEmptyFile(out / "plots" / (std::string(name) + ".svg"))) << name;
    EXPECT_TRUE(NonEmptyFile(out / "plots" / (std::string(name) + ".gp"))) << name;
  }
  // One time-space diagram per policy, of the plot seed's run (mergemu plot's, shared).
  std::size_t time_space = 0;
  for (const auto& entry : fs::directory_iterator(out / "plots")) {
    const std::string name = entry.path().filename().string();
    time_space += name.rfind("time_space-", 0) == 0 && entry.path().extension() == ".png" ? 1 : 0;
  }
  EXPECT_EQ(time_space, 2u);
  for (const char* policy : {"fixed-0.5", "fixed-1.0"}) {
    const std::string name = std::string("time_space-") + policy;
    EXPECT_TRUE(NonEmptyFile(out / "plots" / (name + ".png"))) << name;
    EXPECT_TRUE(NonEmptyFile(out / "plots" / (name + ".svg"))) << name;
    // Its points are the plot seed's run's main-road rows.
    std::size_t main_rows = 0;
    config::ForEachTrajectoryRow(
        (out / "runs" / (std::string(policy) + "-1") / "trajectories.csv").string(),
        [&](const runtime::TrajectoryRow& r) {
          main_rows += r.road == runtime::Road::kMain ? 1 : 0;
        });
    std::ifstream data(out / "plots" / (name + ".dat"));
    std::size_t points = 0;
    for (std::string line; std::getline(data, line);)
      points += !line.empty() && line[0] != '#' ? 1 : 0;
    EXPECT_EQ(points, main_rows) << name;
    EXPECT_GT(points, 0u) << name;
  }
  EXPECT_TRUE(c["plots"]["merge_vehicle"].is_string()) << c["plots"];
  const std::string md = ReadText(out / "report.md");
  EXPECT_NE(md.find("![Seed 1: acceleration and speed"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 | fixed:0.5 | failed | 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 | fixed:1.0 | failed | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find(c["meta"]["config_hash"].get<std::string>()), std::string::npos);
  const std::string html = ReadText(out / "report.html");
  EXPECT_EQ(Count(html, "src=\"data:image/png;base64,"), 5u);  // merge, metrics, mu, 2 time-space.
  EXPECT_NE(html.find("min_spacing_m"), std::string::npos);

  // Without gnuplot: one line says so, the report is still written with the plots absent.
  ::setenv("MERGEMU_GNUPLOT", (dir_ / "no-such-gnuplot").c_str(), 1);
  const fs::path again = dir_ / "again";
  const Outcome r = RunWith({"report", out.string(), "--out", again.string()});
  EXPECT_EQ(r.code, kExitFailure);
  EXPECT_EQ(Count(r.err, "gnuplot not found"), 1u) << r.err;
  EXPECT_FALSE(fs::exists(again / "plots" / "merge.png"));
  EXPECT_TRUE(NonEmptyFile(again / "plots" / "merge.gp"));
  EXPECT_NE(ReadText(again / "report.md").find("*Absent: gnuplot not found.*"), std::string::npos);
  EXPECT_EQ(Count(ReadText(again / "report.html"), "data:image/png"), 0u);
  EXPECT_FALSE(ReadJson(again / "comparison.json")["plots"]["figures"][0]["drawn"].get<bool>());
}

}  // namespace
}  // namespace mergemu::cli
