// The readers of a run's and a batch's outputs (mergemu plot, mergemu report): the same size
// limits and regular-file check as the config and weights readers (docs/reliability.md,
// "Bounded inputs"). Error paths only; no sumo: the folders are made by hand. A FIFO without a
// writer would block a plain open forever, so each test bounds its own wait: the command runs in
// a thread and must be done within kPromptS.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "mergemu/batch/plan.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/trajectories_csv.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using testing::Outcome;
using testing::RunWith;

// A refusal is at once; this only keeps a hang from blocking the suite.
constexpr auto kPromptS = std::chrono::seconds(20);

class RunFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mergemu-run-files-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "run");
  }
  void TearDown() override { fs::remove_all(dir_); }

  // RunWith in a thread, failing the test (instead of hanging) when it does not return in time.
  static Outcome Prompt(const std::vector<std::string>& args) {
    auto future = std::async(std::launch::async, [args] { return RunWith(args); });
    if (future.wait_for(kPromptS) != std::future_status::ready) {
      ADD_FAILURE() << "mergemu " << args.front() << " did not return within " << kPromptS.count()
                    << " s";
      std::_Exit(1);  // The blocked thread cannot be joined.
    }
    return future.get();
  }
  void Fifo(const fs::path& file) const { ASSERT_EQ(::mkfifo(file.c_str(), 0644), 0); }
  void Write(const fs::path& file, const std::string& text) const {
    std::ofstream(file, std::ios::binary) << text;
  }
  // trajectories.csv's version and column lines, as a run writes them.
  static std::string Head() {
    std::ostringstream head;
    config::WriteTrajectoriesHead(head);
    return head.str();
  }
  // A batch folder of one policy (fixed 0.5) and one seed, whose run folder is returned.
  fs::path Batch() const {
    const fs::path batch = dir_ / "batch";
    std::string message;
    const auto policies = batch::ParsePolicies("fixed:0.5", &message);
    EXPECT_TRUE(policies.has_value()) << message;
    const fs::path run = batch / "runs" / (policies->front().dir_name() + "-1");
    fs::create_directories(run);
    Write(batch / "comparison.json", R"({"meta": {"policies": ["fixed:0.5"], "seeds": [1]}})");
    return run;
  }

  fs::path dir_;
};

TEST_F(RunFilesTest, PlotRefusesAFifoAsTrajectoriesByNameWithoutWaiting) {
  const fs::path file = dir_ / "run" / "trajectories.csv";
  Fifo(file);
  const Outcome o = Prompt({"plot", (dir_ / "run").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu plot: trajectories file = " + file.string() +
                       ": expected a regular file (it is a FIFO)\n");
  EXPECT_FALSE(fs::exists(dir_ / "run" / "plots"));  // Refused before its output is made.
}

TEST_F(RunFilesTest, PlotRefusesAMergesFileThatIsADirectory) {
  Write(dir_ / "run" / "trajectories.csv", Head() + "0,a,main,-10,30,,,e,0,5,1,2\n");
  fs::create_directories(dir_ / "run" / "merges.jsonl");
  const Outcome o = Prompt({"plot", (dir_ / "run").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu plot: merges file = " + (dir_ / "run" / "merges.jsonl").string() +
                       ": expected a regular file (it is a directory)\n");
}

TEST_F(RunFilesTest, PlotRefusesATrajectoriesLineOverTheLimitQuotingItsStart) {
  const fs::path file = dir_ / "run" / "trajectories.csv";
  Write(file, Head() + "1" + std::string(2 << 20, '0') + "\n");
  const Outcome o = Prompt({"plot", (dir_ / "run").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu plot: " + file.string() + ":3 = 1" + std::string(39, '0') +
                       "...: expected a line of at most 1 MiB (1048576 bytes)\n");
}

TEST_F(RunFilesTest, PlotRefusesTrajectoriesOfAnotherFormatByFileAndLine) {
  const fs::path file = dir_ / "run" / "trajectories.csv";
  Write(file, "t,vehicle,road,position,speed\n0,a,main,-10,30\n");
  const Outcome o = Prompt({"plot", (dir_ / "run").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu plot: " + file.string() +
                       ":1 = t,vehicle,road,position,speed: expected \"# mergemu trajectories.csv "
                       "format_version 1\" (trajectories.csv as this build writes it)\n");
  EXPECT_FALSE(fs::exists(dir_ / "run" / "plots"));
}

TEST_F(RunFilesTest, ReportRefusesAFifoAsComparisonByName) {
  fs::create_directories(dir_ / "batch");
  const fs::path file = dir_ / "batch" / "comparison.json";
  Fifo(file);
  const Outcome o = Prompt({"report", (dir_ / "batch").string(), "--out", (dir_ / "o").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu report: comparison file = " + file.string() +
                       ": expected a regular file (it is a FIFO)\n");
}

TEST_F(RunFilesTest, ReportRefusesASummaryThatIsAFifo) {
  const fs::path summary = Batch() / "summary.json";
  Fifo(summary);
  const Outcome o = Prompt({"report", (dir_ / "batch").string(), "--out", (dir_ / "o").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu report: summary file = " + summary.string() +
                       ": expected a regular file (it is a FIFO)\n");
}

TEST_F(RunFilesTest, ReportRefusesASummaryOfAnotherFormatByFile) {
  const fs::path summary = Batch() / "summary.json";
  Write(summary, R"({"complete": true, "metrics": {"merges": 3}})");
  const Outcome o = Prompt({"report", (dir_ / "batch").string(), "--out", (dir_ / "o").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu report: " + summary.string() +
                       " format_version = (missing): expected 1 (summary.json as this build "
                       "writes it)\n");
}

TEST_F(RunFilesTest, ReportRefusesASummaryOverTheLimitBeforeReadingIt) {
  const fs::path summary = Batch() / "summary.json";
  { std::ofstream out(summary); }
  fs::resize_file(summary, (std::uintmax_t{64} << 20) + 1);  // Sparse: no 64 MiB written.
  const Outcome o = Prompt({"report", (dir_ / "batch").string(), "--out", (dir_ / "o").string()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu report: summary file = " + summary.string() +
                       ": expected a file of at most 64 MiB (67108864 bytes) (it has 67108865 "
                       "bytes)\n");
}

}  // namespace
}  // namespace mergemu::cli
