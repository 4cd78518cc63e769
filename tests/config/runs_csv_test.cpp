// runs.csv: the round trip of what the report writes (integers as integers, absent metrics as
// empty cells), and another version, other leading columns or a bad cell refused by file and
// line.
#include "mergemu/config/runs_csv.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;

class RunsCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = fs::temp_directory_path() /
            ("mergemu-runs-" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()) + ".csv");
  }
  void TearDown() override { fs::remove(file_); }
  void Write(const std::string& text) const { std::ofstream(file_) << text; }
  std::string Error() const {
    try {
      (void)ReadRunsCsv(file_.string());
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path file_;
};

TEST_F(RunsCsvTest, AnotherVersionOrOtherLeadingColumnsAreRefusedByLine) {
  Write("seed,policy,status,exit_code,merges\n1,fixed:0.5,ok,0,3\n");
  EXPECT_EQ(Error(), file_.string() +
                         ":1 = seed,policy,status,exit_code,merges: expected \"# mergemu runs.csv "
                         "format_version 1\" (runs.csv as this build writes it)");
  Write(RunsVersionLine() + "\nseed,status,policy,exit_code\n");
  EXPECT_EQ(Error(), file_.string() +
                         ":2 = seed,status,policy,exit_code: expected seed,policy,status,exit_code "
                         "then the metrics' names (format_version 1)");
  Write(RunsVersionLine() + "\nseed,policy,status,exit_code,merges\n1,fixed:0.5,ok,x,3\n");
  EXPECT_EQ(Error(), file_.string() + ":3 exit_code = x: expected an integer");
  Write(RunsVersionLine() + "\nseed,policy,status,exit_code,merges\n1,fixed:0.5,ok,0,many\n");
  EXPECT_EQ(Error(), file_.string() + ":3 merges = many: expected a number");
  Write(RunsVersionLine() + "\nseed,policy,status,exit_code,merges\n1,fixed:0.5,ok,0\n");
  EXPECT_EQ(Error(),
            file_.string() + ":3 = 1,fixed:0.5,ok,0: expected 5 cells, as the column line names");
}

TEST_F(RunsCsvTest, RowsReadBackAsWritten) {
  RunsTable table;
  table.metrics = {"merges", "min_spacing_m"};
  table.rows.push_back({7, "fixed:0.5", "ok", 0, {{"merges", 12}, {"min_spacing_m", 8.25}}});
  table.rows.push_back({7, "learned", "failed", 2, {}});
  const std::string text = RunsCsvText(table);
  EXPECT_EQ(text,
            "# mergemu runs.csv format_version 1\n"
            "seed,policy,status,exit_code,merges,min_spacing_m\n"
            "7,fixed:0.5,ok,0,12,8.25\n"
            "7,learned,failed,2,,\n");
  Write(text);
  const RunsTable read = ReadRunsCsv(file_.string());
  EXPECT_EQ(read.metrics, table.metrics);
  ASSERT_EQ(read.rows.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(read.rows[k].seed, table.rows[k].seed);
    EXPECT_EQ(read.rows[k].policy, table.rows[k].policy);
    EXPECT_EQ(read.rows[k].status, table.rows[k].status);
    EXPECT_EQ(read.rows[k].exit_code, table.rows[k].exit_code);
    EXPECT_EQ(read.rows[k].metrics, table.rows[k].metrics);
  }
  EXPECT_TRUE(read.rows[0].metrics.at("merges").is_number_integer());
}

}  // namespace
}  // namespace mergemu::config
