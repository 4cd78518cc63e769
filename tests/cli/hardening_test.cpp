// What a careless or hostile user can hand the commands: inputs that are not regular files or
// are too large, values too large to quote, a folder of an earlier run or of other files as
// out_dir, a full disk under the outputs, and a reader that goes away (SIGPIPE). The runs drive
// a real sumo; the SIGPIPE cases run the real executable as a child process.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"

extern char** environ;

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using testing::Outcome;
using testing::RunWith;

const std::string kGood = R"({"positions": [0, -18, -36, -52], "speeds": [30, 31, 29, 33]})";
// An error line may quote this much of what it was given, and no more.
constexpr std::size_t kMaxErrorBytes = 600;

std::set<std::string> Names(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir)) out.insert(entry.path().filename());
  return out;
}

class HardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-hardening-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    fs::remove_all(dir_);
  }

  std::string Config() const {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  Outcome Run(const fs::path& out, std::vector<std::string> extra) const {
    std::vector<std::string> args{"run",   "--config", Config(), "--policy",
                                  "fixed", "--quiet",  "--out",  out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return RunWith(args);
  }
  std::string Write(const std::string& name, const std::string& content) const {
    std::ofstream(dir_ / name, std::ios::binary) << content;
    return (dir_ / name).string();
  }

  // `mergemu ARGS...` as a child process with its stdout a pipe whose reader has gone (as
  // `| head -c 10` after its ten bytes). Returns 128 + the signal that ended it, or its exit code.
  int RunIntoClosedPipe(std::vector<std::string> args) const {
    int pipe_fds[2];
    if (::pipe(pipe_fds) != 0) return -1;
    ::close(pipe_fds[0]);
    args.insert(args.begin(), MERGEMU_BINARY);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 1);
    const std::string err = (dir_ / "stderr.txt").string();
    posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // The child must see SIGPIPE at its default, whatever this test process does with it.
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t defaults;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGPIPE);
    posix_spawnattr_setsigdefault(&attributes, &defaults);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGDEF);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, MERGEMU_BINARY, &actions, &attributes, argv.data(), environ);
    posix_spawnattr_destroy(&attributes);
    posix_spawn_file_actions_destroy(&actions);
    ::close(pipe_fds[1]);
    if (rc != 0) return -1;
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

  fs::path dir_;
  bool mounted_{false};
};

// Inputs that are not regular files: refused at once, by name, exit 2.
TEST_F(HardeningTest, DevicesAndFifosAreRefusedByName) {
  Outcome o = Run(dir_ / "out", {"--policy", "learned", "--weights", "/dev/zero"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("weights file = /dev/zero: expected a regular file (it is a character "
                       "device)"),
            std::string::npos)
      << o.err;
  o = RunWith({"run", "--config", "/dev/zero"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("config file = /dev/zero: expected a regular file"), std::string::npos)
      << o.err;
  o = RunWith({"simulate", "--input", "/dev/zero"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("--input = /dev/zero: expected a regular file"), std::string::npos) << o.err;
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  o = RunWith({"simulate", "--input", fifo});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("--input = " + fifo + ": expected a regular file (it is a FIFO)"),
            std::string::npos)
      << o.err;
  o = RunWith({"predict", "--weights", dir_.string()}, kGood + "\n");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("weights file = " + dir_.string() +
                       ": expected a regular file (it is a directory)"),
            std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(HardeningTest, InputLineOverTheLimitIsRefusedQuotingOnlyItsStart) {
  // A 10 MB number on standard input (no file to size): the line limit stops it.
  const std::string line = R"({"positions": [1)" + std::string(10'000'000, '0') + "]}";
  const Outcome o = RunWith({"simulate"}, kGood + "\n" + line + "\n");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(testing::Lines(o.out).size(), 1U);  // The good line's answer stays.
  EXPECT_NE(o.err.find("line 2: "), std::string::npos) << o.err.substr(0, kMaxErrorBytes);
  EXPECT_NE(o.err.find("expected a line of at most 1 MiB (1048576 bytes)"), std::string::npos)
      << o.err.substr(0, kMaxErrorBytes);
  EXPECT_LT(o.err.size(), kMaxErrorBytes);
}

TEST_F(HardeningTest, StandardInputOfZerosIsQuotedAsHex) {
  // `mergemu simulate < /dev/zero`: the line limit stops it; its start is quoted with NUL as
  // \x00, never as raw bytes on the terminal.
  std::string hex;
  for (int k = 0; k < 40; ++k) hex += "\\x00";
  const Outcome o = RunWith({"simulate"}, std::string(2 << 20, '\0'));
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu simulate: line 1: " + hex +
                       "...: expected a line of at most 1 MiB (1048576 bytes)\n");
}

TEST_F(HardeningTest, NumberTooLargeToQuoteIsCut) {
  // Under the line limit, a 500 kB number overflows double: the JSON library's message quotes
  // the whole token; the error line must not.
  const std::string line = R"({"positions": [1)" + std::string(500'000, '0') + "]}";
  const Outcome o = RunWith({"simulate"}, line + "\n");
  EXPECT_EQ(o.code, kExitBadInput);
  // The library's prefix dropped, the token cut to its start, what the problem is kept.
  EXPECT_EQ(o.err, "mergemu simulate: line 1: malformed JSON (number overflow parsing '1" +
                       std::string(31, '0') + "... (500001 bytes)')\n")
      << o.err.substr(0, kMaxErrorBytes);
  const Outcome flag = RunWith({"simulate", "--mu", "1e309"});
  EXPECT_EQ(flag.code, kExitBadInput);
  // Told the gain's range, not a double's.
  EXPECT_NE(flag.err.find("--mu = 1e309: expected a number in [0.05, 2]"), std::string::npos)
      << flag.err;
  EXPECT_NE(flag.err.find("out of range of a double"), std::string::npos) << flag.err;
}

TEST_F(HardeningTest, RunIntoAFolderHoldingAFolderIsRefused) {
  fs::create_directories(dir_ / "mine" / "sub");
  const Outcome o = Run(dir_ / "mine", {"--duration", "1"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("run.out_dir = \"" + (dir_ / "mine").string() +
                       "\": expected a folder of files only (it holds \"sub\", which is not a "
                       "file; a run replaces its folder whole)"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(Names(dir_ / "mine"), (std::set<std::string>{"sub"}));
}

TEST_F(HardeningTest, RunWithoutTrajectoriesLeavesNoEarlierTrajectories) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Run(out, {"--duration", "2"}).code, kExitOk);
  ASSERT_TRUE(fs::exists(out / "trajectories.csv"));
  std::ofstream(out / "notes.txt") << "mine";  // Not an output: kept.
  const Outcome o = Run(out, {"--duration", "2", "--no-trajectories"});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  EXPECT_EQ(Names(out), (std::set<std::string>{"merges.jsonl", "notes.txt", "summary.json"}));
  // Nothing beside the folder: no lock, no staging folder.
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"out"}));
}

TEST_F(HardeningTest, FullDiskLeavesTheEarlierRunWholeAndSaysWhy) {
  if (::geteuid() != 0 || ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=32k") != 0) {
    GTEST_SKIP() << "mounting a small tmpfs needs root";
  }
  mounted_ = true;
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Run(out, {"--duration", "2", "--no-trajectories"}).code, kExitOk);
  const nlohmann::json earlier = testing::ReadSummary(out / "summary.json");
  // Two simulated minutes of trajectories do not fit in what is left of 32 KiB.
  const Outcome o = Run(out, {"--duration", "120"});
  EXPECT_EQ(o.code, kExitFailure);
  EXPECT_NE(o.err.find("No space left on device"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find(out.string() + " is left as it was"), std::string::npos) << o.err;
  EXPECT_EQ(Names(out), (std::set<std::string>{"merges.jsonl", "summary.json"}));
  EXPECT_EQ(testing::ReadSummary(out / "summary.json"), earlier);
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"out"}));
}

TEST_F(HardeningTest, UnwritableSummaryLeavesTheEarlierRunWholeAndSaysWhy) {
  // A tmpfs of 7 inodes: the first run's set fits (root, lock, staging folder, merges, summary);
  // the second, beside the first set, gets its merges file and then no inode for summary.json,
  // the last file written.
  if (::geteuid() != 0 || ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=1m,nr_inodes=7") != 0) {
    GTEST_SKIP() << "mounting a small tmpfs needs root";
  }
  mounted_ = true;
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Run(out, {"--duration", "2", "--no-trajectories"}).code, kExitOk);
  const nlohmann::json earlier = testing::ReadSummary(out / "summary.json");
  const Outcome o = Run(out, {"--duration", "5", "--no-trajectories"});
  EXPECT_EQ(o.code, kExitFailure);
  EXPECT_NE(o.err.find("the outputs were not written: cannot write "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("/summary.json (opening "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("No space left on device); " + out.string() + " is left as it was"),
            std::string::npos)
      << o.err;
  EXPECT_EQ(testing::ReadSummary(out / "summary.json"), earlier);
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"out"}));
}

TEST_F(HardeningTest, ReadOnlyFolderOfAnEarlierRunIsRefusedAsSuch) {
  // The folder exists (an earlier run's) but nothing can be written beside it: said as that,
  // not as a folder to be created.
  if (::geteuid() != 0 || ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, "size=1m") != 0) {
    GTEST_SKIP() << "mounting a tmpfs needs root";
  }
  mounted_ = true;
  const fs::path out = dir_ / "out";
  ASSERT_EQ(Run(out, {"--duration", "2", "--no-trajectories"}).code, kExitOk);
  ASSERT_EQ(::mount("tmpfs", dir_.c_str(), "tmpfs", MS_REMOUNT | MS_RDONLY, "size=1m"), 0);
  const Outcome o = Run(out, {"--duration", "2"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err, "mergemu run: run.out_dir = \"" + out.string() +
                       "\": expected a folder whose parent this run can write (the lock and the "
                       "staging folder go beside it) (Read-only file system)\n");
  EXPECT_EQ(Names(out), (std::set<std::string>{"merges.jsonl", "summary.json"}));
}

TEST_F(HardeningTest, TrainRefusesASplitWithoutValidationOrTestSamples) {
  const std::string data = (dir_ / "one.csv").string();
  const std::string distributions = std::string(MERGEMU_SOURCE_DIR) + "/config/distributions.json";
  const Outcome made = RunWith({"dataset", "--samples", "1", "--seed", "3", "--distribution",
                                "section4", "--distributions", distributions, "--out", data});
  ASSERT_EQ(made.code, kExitOk) << made.err;
  const std::string weights = (dir_ / "w.json").string();
  const Outcome o = RunWith({"train", "--data", data, "--out", weights, "--epochs", "2"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("--data = 1 sample, split 1 / 0 / 0 (train / validation / test): expected "
                       "at least 2 samples in validation and in test (at least "),
            std::string::npos)
      << o.err;
  EXPECT_FALSE(fs::exists(weights));
}

TEST_F(HardeningTest, PlanMergeRefusesAPrecedingPlanNoVehicleCanDrive) {
  const std::string request =
      R"({"time": 0, "position": -150, "speed": 25, "terminal_speed": 28, "ramp_plans": [)";
  Outcome o = RunWith({"plan-merge"},
                      request + R"({"t_f": 5, "coefficients": [1e308, 1e308, 1e308, -50]}]})"
                                "\n");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("line 1: ramp_plans[0] = "), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("expected a plan a vehicle can drive (its"), std::string::npos) << o.err;
  // Finite coefficients, a t_f so far that the position there overflows: said of t_f.
  o = RunWith({"plan-merge"}, request + R"({"t_f": 1e308, "coefficients": [0, 0, 20, -50]}]})"
                                        "\n");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_EQ(o.err,
            "mergemu plan-merge: line 1: ramp_plans[0] = {\"coefficients\":[0,0,20,-50],\"t_f\":"
            "1e+308}: expected a plan a vehicle can drive (its position is not finite at t_f = "
            "1e+308 s)\n");
  // Finite but far too fast: 0 to 1000 m/s within the window.
  o = RunWith({"plan-merge"}, request + R"({"t_f": 4, "coefficients": [0, 0, 1000, -4000]}]})"
                                        "\n");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("its speed is 1000 m/s at t = 0 s, outside [0, 35] m/s"), std::string::npos)
      << o.err;
}

// SIGPIPE: the reader of standard output has gone; the command dies of it with no temporary
// left, the trajectory file named by --trajectory included.
TEST_F(HardeningTest, ClosedPipeEndsSimulateWithItsTemporariesRemoved) {
  const std::string input = Write("input.jsonl", kGood + "\n" + kGood + "\n");
  const std::string trajectory = (dir_ / "trajectory.csv").string();
  EXPECT_EQ(RunIntoClosedPipe({"simulate", "--input", input, "--trajectory", trajectory}),
            128 + SIGPIPE);
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"input.jsonl", "stderr.txt"}));
  // The time series itself to the pipe.
  EXPECT_EQ(RunIntoClosedPipe({"simulate", "--input", input, "--trajectory", "/dev/stdout"}),
            128 + SIGPIPE);
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"input.jsonl", "stderr.txt"}));
  EXPECT_EQ(RunIntoClosedPipe({"optimize", "--input", input}), 128 + SIGPIPE);
}

}  // namespace
}  // namespace mergemu::cli
