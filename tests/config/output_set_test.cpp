#include "mergemu/config/output_set.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/temporaries.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::set<std::string> Names(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& entry : fs::directory_iterator(dir)) out.insert(entry.path().filename());
  return out;
}

const std::vector<std::string> kOutputs = {"trajectories.csv", "merges.jsonl", "summary.json"};

class OutputSetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("output_set_test." + std::to_string(::getpid()) + "." +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(root_);
    dir_ = root_ / "out";
  }
  void TearDown() override {
    if (mounted_) ::umount2(root_.c_str(), MNT_DETACH);
    fs::remove_all(root_);
  }

  // A committed set of `files` (name -> content) in dir_.
  void CommitSet(const std::map<std::string, std::string>& files) {
    const OutputLock lock(dir_);
    OutputSet set(dir_, kOutputs);
    for (const auto& [name, content] : files) WriteFileAtomically(set.Path(name), content);
    set.Commit();
  }

  fs::path root_;
  fs::path dir_;
  bool mounted_{false};
};

// Error paths first.
TEST_F(OutputSetTest, SecondLockOnTheFolderIsRefusedNamingItAndTheHolder) {
  const OutputLock first(dir_);
  try {
    const OutputLock second(dir_);
    FAIL() << "a second lock was taken";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.kind(), OutputError::Kind::kInUse);
    const std::string pid = std::to_string(::getpid());
    EXPECT_EQ(e.reason(), "pid " + pid + " holds " + (root_ / "out.lock").string());
    EXPECT_NE(std::string(e.what()).find(dir_.string() + " is in use by another mergemu run"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(OutputSetTest, OtherSpellingsOfTheFolderShareItsLock) {
  const OutputLock first(dir_);
  for (const fs::path& other : {fs::path(dir_.string() + "/"), root_ / "x" / ".." / "out"}) {
    EXPECT_THROW(OutputLock{other}, OutputError) << other;
  }
}

TEST_F(OutputSetTest, FolderHoldingAFolderIsNeverReplaced) {
  fs::create_directories(dir_ / "mine");
  std::ofstream(dir_ / "mine" / "notes.txt") << "mine";
  try {
    OutputSet set(dir_, kOutputs);
    FAIL() << "a folder holding a folder was accepted";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.kind(), OutputError::Kind::kForeign);
    EXPECT_NE(e.reason().find("\"mine\", which is not a file"), std::string::npos) << e.reason();
  }
  EXPECT_EQ(Read(dir_ / "mine" / "notes.txt"), "mine");
}

TEST_F(OutputSetTest, FilesThatAreNotOutputsAreCarriedOverAndStillWritten) {
  CommitSet({{"summary.json", "old"}, {"trajectories.csv", "old rows"}});
  // A log kept beside the outputs, held open by its writer across the commit.
  std::ofstream log(dir_ / "stderr.log");
  log << "before" << std::flush;
  CommitSet({{"summary.json", "new"}});
  log << " after" << std::flush;
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"stderr.log", "summary.json"}));
  EXPECT_EQ(Read(dir_ / "stderr.log"), "before after");
  EXPECT_EQ(Read(dir_ / "summary.json"), "new");
}

TEST_F(OutputSetTest, FileInTheWayIsRefused) {
  std::ofstream(dir_) << "a file";
  try {
    OutputSet set(dir_, kOutputs);
    FAIL();
  } catch (const OutputError& e) {
    EXPECT_EQ(e.kind(), OutputError::Kind::kInTheWay);
  }
}

TEST_F(OutputSetTest, UncommittedSetLeavesTheEarlierSetAndNoStagingFolder) {
  CommitSet({{"summary.json", "old"}, {"trajectories.csv", "old rows"}});
  {
    const OutputLock lock(dir_);
    OutputSet set(dir_, kOutputs);
    WriteFileAtomically(set.Path("summary.json"), "new");
    EXPECT_TRUE(fs::is_directory(set.staging()));
  }
  EXPECT_EQ(Read(dir_ / "summary.json"), "old");
  EXPECT_EQ(Read(dir_ / "trajectories.csv"), "old rows");
  EXPECT_EQ(Names(root_), (std::set<std::string>{"out"}));
}

// A full disk: a tmpfs of 64 KiB holding the earlier set, a new set that does not fit.
TEST_F(OutputSetTest, FullDiskLeavesTheEarlierSetUntouchedAndSaysWhy) {
  if (::geteuid() != 0 || ::mount("tmpfs", root_.c_str(), "tmpfs", 0, "size=64k") != 0) {
    GTEST_SKIP() << "mounting a small tmpfs needs root";
  }
  mounted_ = true;
  CommitSet({{"summary.json", "old"}, {"merges.jsonl", "old merges"}});
  {
    const OutputLock lock(dir_);
    OutputSet set(dir_, kOutputs);
    AtomicFile big(set.Path("trajectories.csv"));
    big.stream() << std::string(256 * 1024, 'x');
    try {
      big.Commit();
      FAIL() << "256 KiB fitted into 64 KiB";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"merges.jsonl", "summary.json"}));
  EXPECT_EQ(Read(dir_ / "summary.json"), "old");
  EXPECT_EQ(Names(root_), (std::set<std::string>{"out"}));
}

// The same failure injected without root: a file-size limit makes the write fail (EFBIG).
TEST_F(OutputSetTest, FailedWriteLeavesTheEarlierSetUntouchedAndSaysWhy) {
  CommitSet({{"summary.json", "old"}});
  struct rlimit saved {};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  const auto old_handler = ::signal(SIGXFSZ, SIG_IGN);
  std::string message;
  {
    const OutputLock lock(dir_);
    OutputSet set(dir_, kOutputs);
    AtomicFile big(set.Path("trajectories.csv"));
    struct rlimit small = saved;
    small.rlim_cur = 16 * 1024;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
    big.stream() << std::string(256 * 1024, 'x');
    try {
      big.Commit();
    } catch (const std::runtime_error& e) {
      message = e.what();
    }
    ::setrlimit(RLIMIT_FSIZE, &saved);
  }
  ::signal(SIGXFSZ, old_handler);
  EXPECT_NE(message.find("File too large"), std::string::npos) << message;
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"summary.json"}));
  EXPECT_EQ(Read(dir_ / "summary.json"), "old");
}

TEST_F(OutputSetTest, CommitCreatesTheFolderWithTheSet) {
  CommitSet({{"summary.json", "{}"}, {"merges.jsonl", ""}});
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"merges.jsonl", "summary.json"}));
  EXPECT_EQ(Names(root_), (std::set<std::string>{"out"}));  // No lock, no staging folder.
}

TEST_F(OutputSetTest, FoldersAboveTheOutputFolderAreCreated) {
  dir_ = root_ / "results" / "today" / "out";
  CommitSet({{"summary.json", "{}"}});
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"summary.json"}));
  EXPECT_EQ(Names(root_ / "results" / "today"), (std::set<std::string>{"out"}));
}

TEST_F(OutputSetTest, CommitReplacesTheEarlierSetWhole) {
  CommitSet({{"summary.json", "old"}, {"trajectories.csv", "old rows"}, {"merges.jsonl", "m"}});
  // A run without trajectories: the earlier trajectories.csv must not stay beside it.
  CommitSet({{"summary.json", "new"}, {"merges.jsonl", "n"}});
  EXPECT_EQ(Names(dir_), (std::set<std::string>{"merges.jsonl", "summary.json"}));
  EXPECT_EQ(Read(dir_ / "summary.json"), "new");
  EXPECT_EQ(Names(root_), (std::set<std::string>{"out"}));
}

TEST_F(OutputSetTest, StagingFoldersOfDeadRunsAreRemovedUnderTheLock) {
  fs::create_directories(root_ / ".out.partial-999999");
  std::ofstream(root_ / ".out.partial-999999" / "trajectories.csv") << "stale";
  CommitSet({{"summary.json", "new"}});
  EXPECT_EQ(Names(root_), (std::set<std::string>{"out"}));
}

TEST_F(OutputSetTest, LockLeftByADeadProcessIsTakenOver) {
  std::ofstream(root_ / "out.lock") << "999999\n";  // Not held by anyone.
  const OutputLock lock(dir_);
  EXPECT_EQ(Read(root_ / "out.lock"), std::to_string(::getpid()) + "\n");
}

TEST_F(OutputSetTest, RemoveTemporariesRemovesRegisteredFilesAndFoldersOnly) {
  const fs::path file = root_ / "a.tmp", folder = root_ / "staging", kept = root_ / "kept";
  std::ofstream(file) << "x";
  fs::create_directories(folder);
  std::ofstream(folder / "inside") << "y";
  std::ofstream(kept) << "z";
  {
    const TemporaryGuard gone(kept.c_str(), TemporaryGuard::Kind::kFile);
  }  // Unregistered again: not removed.
  const TemporaryGuard f(file.c_str(), TemporaryGuard::Kind::kFile);
  const TemporaryGuard d(folder.c_str(), TemporaryGuard::Kind::kFolder);
  RemoveTemporaries();
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(folder));
  EXPECT_TRUE(fs::exists(kept));
}

TEST_F(OutputSetTest, AtomicFileWritesAStreamDirectly) {
  // /dev/null is not a regular file: written as a stream, never replaced by a rename.
  AtomicFile null("/dev/null");
  null.stream() << "discarded";
  null.Commit();
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  EXPECT_FALSE(fs::exists("/dev/null.tmp." + std::to_string(::getpid())));
}

}  // namespace
}  // namespace mergemu::config
