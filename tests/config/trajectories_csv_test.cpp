// trajectories.csv: the version line and the columns refused by file and line when they are not
// this build's, a row that does not parse refused by its line and column, the torn last line of
// an interrupted run skipped, and the round trip of what a run writes.
#include "mergemu/config/trajectories_csv.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;
using runtime::TrajectoryRow;

class TrajectoriesCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    file_ = fs::temp_directory_path() /
            ("mergemu-trajectories-" +
             std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
             std::to_string(::getpid()) + ".csv");
  }
  void TearDown() override { fs::remove(file_); }

  void Write(const std::string& text) const { std::ofstream(file_) << text; }
  // The head this build writes, then `rows`.
  void WriteWithHead(const std::string& rows) const {
    std::ostringstream head;
    WriteTrajectoriesHead(head);
    Write(head.str() + rows);
  }
  // The ConfigError's message ForEachTrajectoryRow throws; "(no error)" when the file reads.
  std::string Error() const {
    try {
      (void)ReadTrajectories(file_.string());
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  }

  static TrajectoryRow Row(double t, const std::string& id) {
    TrajectoryRow r;
    r.time_s = t;
    r.vehicle = id;
    r.road = runtime::Road::kRamp;
    r.position_m = -123.456789;
    r.speed_mps = 27.125;
    r.accel_cmd_mps2 = -0.75;
    r.mu = 0.03125;
    r.edge = ":junction_0";
    r.lane = 1;
    r.lane_position_m = 12.5;
    r.x_m = 1234.5678;
    r.y_m = -98.25;
    return r;
  }

  fs::path file_;
};

TEST_F(TrajectoriesCsvTest, AFileWithoutThisVersionLineIsRefusedByItsFirstLine) {
  Write("t,vehicle,road,position,speed\n0,a,main,-10,30\n");
  EXPECT_EQ(Error(), file_.string() +
                         ":1 = t,vehicle,road,position,speed: expected \"# mergemu "
                         "trajectories.csv format_version 1\" (trajectories.csv as this build "
                         "writes it)");
  Write("# mergemu trajectories.csv format_version 2\n" + TrajectoryColumns() + "\n");
  EXPECT_NE(Error().find(file_.string() + ":1 = # mergemu trajectories.csv format_version 2:"),
            std::string::npos)
      << Error();
  Write("");
  EXPECT_NE(Error().find(file_.string() + ":1 = : expected"), std::string::npos) << Error();
}

TEST_F(TrajectoriesCsvTest, UnexpectedColumnsAreRefusedByTheSecondLine) {
  Write(TrajectoriesVersionLine() + "\nt,vehicle,road,position,speed\n0,a,main,-10,30\n");
  EXPECT_EQ(Error(), file_.string() +
                         ":2 = t,vehicle,road,position,speed: expected the columns "
                         "t,vehicle,road,position,speed,accel_cmd,mu,edge,lane,lane_position,x,y "
                         "(format_version 1)");
}

TEST_F(TrajectoriesCsvTest, ARowThatDoesNotParseIsRefusedByItsLineAndColumn) {
  const std::string good = "1,a,main,-10,30,,,e,0,5,1,2\n";
  WriteWithHead(good + "1.1,a,main,-9,fast,,,e,0,5,1,2\n" + good);
  EXPECT_EQ(Error(), file_.string() + ":4 speed = fast: expected a number (m/s)");
  WriteWithHead(good + "1.1,a,lane,-9,30,,,e,0,5,1,2\n" + good);
  EXPECT_EQ(Error(), file_.string() + ":4 road = lane: expected main, ramp or other");
  WriteWithHead(good + "1.1,a,main,-9,30,,,e,0.5,5,1,2\n" + good);
  EXPECT_EQ(Error(), file_.string() + ":4 lane = 0.5: expected a lane index");
  WriteWithHead("1.1,a,main,-9,30\n" + good);
  EXPECT_EQ(Error(), file_.string() +
                         ":3 = 1.1,a,main,-9,30: expected 12 cells: "
                         "t,vehicle,road,position,speed,accel_cmd,mu,edge,lane,lane_position,x,y");
}

TEST_F(TrajectoriesCsvTest, TheTornLastLineOfAnInterruptedRunIsSkipped) {
  WriteWithHead("1,a,main,-10,30,,,e,0,5,1,2\n2,a,main,-7,3");
  const std::vector<TrajectoryRow> rows = ReadTrajectories(file_.string());
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].time_s, 1.0);
  EXPECT_EQ(rows[0].position_m, -10.0);
}

TEST_F(TrajectoriesCsvTest, RowsReadBackAsWrittenWithNoneAsEmptyCells) {
  TrajectoryRow driven = Row(12.3, "ramp.4");
  TrajectoryRow observed = Row(12.4, "main.2");
  observed.road = runtime::Road::kMain;
  observed.accel_cmd_mps2 = runtime::kNone;
  observed.mu = runtime::kNone;
  {
    std::ofstream out(file_);
    WriteTrajectoriesHead(out);
    WriteTrajectoryRow(out, driven);
    WriteTrajectoryRow(out, observed);
  }
  const std::vector<TrajectoryRow> rows = ReadTrajectories(file_.string());
  ASSERT_EQ(rows.size(), 2u);
  // Nine significant digits: every field here has fewer, so they read back exactly.
  for (std::size_t k = 0; k < 2; ++k) {
    const TrajectoryRow& want = k == 0 ? driven : observed;
    const TrajectoryRow& got = rows[k];
    EXPECT_EQ(got.time_s, want.time_s);
    EXPECT_EQ(got.vehicle, want.vehicle);
    EXPECT_EQ(got.road, want.road);
    EXPECT_EQ(got.position_m, want.position_m);
    EXPECT_EQ(got.speed_mps, want.speed_mps);
    EXPECT_EQ(got.edge, want.edge);
    EXPECT_EQ(got.lane, want.lane);
    EXPECT_EQ(got.lane_position_m, want.lane_position_m);
    EXPECT_EQ(got.x_m, want.x_m);
    EXPECT_EQ(got.y_m, want.y_m);
  }
  EXPECT_EQ(rows[0].accel_cmd_mps2, -0.75);
  EXPECT_EQ(rows[0].mu, 0.03125);
  EXPECT_TRUE(std::isnan(rows[1].accel_cmd_mps2));
  EXPECT_TRUE(std::isnan(rows[1].mu));
  std::ifstream in(file_);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "# mergemu trajectories.csv format_version 1");
  std::getline(in, line);
  EXPECT_EQ(line, "t,vehicle,road,position,speed,accel_cmd,mu,edge,lane,lane_position,x,y");
  std::getline(in, line);
  std::getline(in, line);
  EXPECT_EQ(line, "12.4,main.2,main,-123.456789,27.125,,,:junction_0,1,12.5,1234.5678,-98.25");
}

}  // namespace
}  // namespace mergemu::config
