#include "mergemu/config/batch_json.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

class RunsCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = std::filesystem::temp_directory_path() /
            ("mergemu-runs-csv-" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()) + ".csv");
  }
  void TearDown() override { std::filesystem::remove(file_); }
  std::string Write(const std::string& text) const {
    std::ofstream(file_) << text;
    return file_.string();
  }
  std::filesystem::path file_;
};

TEST_F(RunsCsvTest, RefusesAFileThatIsNotRunsCsv) {
  EXPECT_THROW((void)ReadRunsCsv(Write("a,b\n1,2\n")), ConfigError);
  EXPECT_THROW((void)ReadRunsCsv(Write("seed,policy,status,exit_code,steps\n1,p,ok\n")),
               ConfigError);
  EXPECT_THROW((void)ReadRunsCsv(Write("seed,policy,status,exit_code,steps\n1,p,ok,0,x\n")),
               ConfigError);
}

TEST_F(RunsCsvTest, RowsRoundTripAndAnIncompleteRunHasNoMetrics) {
  std::vector<RunsCsvRow> rows = {
      {1, "fixed:0.5", "ok", 0, {{"steps", 1200}, {"min_merge_time_gap_s", 1.99974}}},
      {1, "learned", "failed", 3, {}},
      {2, "fixed:0.5", "ok_resumed", 0, {{"steps", 1200}}},
  };
  const std::string text = RunsCsv(rows);
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "seed,policy,status,exit_code,min_merge_time_gap_s,steps");
  const std::vector<RunsCsvRow> back = ReadRunsCsv(Write(text));
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[0].policy, "fixed:0.5");
  EXPECT_EQ(back[0].metrics.at("min_merge_time_gap_s"), 1.99974);
  EXPECT_EQ(back[0].metrics.at("steps"), 1200);
  EXPECT_TRUE(back[1].metrics.empty());
  EXPECT_EQ(back[1].exit_code, 3);
  EXPECT_EQ(back[2].metrics.count("min_merge_time_gap_s"), 0u);
  EXPECT_EQ(back[2].seed, 2u);
}

}  // namespace
}  // namespace mergemu::config
