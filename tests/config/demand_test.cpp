#include "mergemu/config/demand.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "config_support.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;
using testing::ErrorPath;

constexpr double kExact = 1e-12;

// A scenario in a fresh directory: the Bronx route file's two flows and vehicle types, and the
// two lanes the flows depart on.
class DemandFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mergemu_demand_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    Write("s.sumocfg",
          "<configuration><input><net-file value=\"s.net.xml\"/>"
          "<route-files value=\"s.rou.xml\"/></input></configuration>\n");
    Write("s.net.xml",
          "<net><edge id=\"main_up\"><lane id=\"main_up_0\" index=\"0\" speed=\"30.00\" "
          "length=\"600\"/></edge><edge id=\"ramp\"><lane id=\"ramp_0\" index=\"0\" "
          "speed=\"25.00\" length=\"250\"/></edge></net>\n");
    Write("s.rou.xml", kRoutes);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name) << text;
  }
  std::string Cfg() const { return (dir_ / "s.sumocfg").string(); }

  static constexpr const char* kRoutes = R"xml(<routes>
  <vType id="main_car" length="5.00" minGap="45.00" tau="0.1" speedFactor="normc(1.0,0.04,0.9,1.1)"/>
  <vType id="ramp_car" length="5.00" minGap="15.00" tau="1.0" speedFactor="normc(0.9,0.04,0.8,1.0)"/>
  <route id="main" edges="main_up main_down"/>
  <route id="ramp" edges="ramp main_down"/>
  <flow id="main" type="main_car" route="main" begin="0" end="3600" period="exp(0.2)"
        departLane="0" departSpeed="desired"/>
  <flow id="ramp" type="ramp_car" route="ramp" begin="100" end="3600" period="exp(0.08)"
        departLane="0" departSpeed="desired"/>
</routes>
)xml";
  fs::path dir_;
};

TEST(InsertionLimit, IsSpeedOverLengthMinGapAndSecureGap) {
  // Bronx main road: 30 / (5 + 45 + 3) veh/s; ramp: 22.5 / (5 + 15 + 22.5).
  EXPECT_NEAR(InsertionLimitVps(5.0, 45.0, 0.1, 30.0), 30.0 / 53.0, kExact);
  EXPECT_NEAR(InsertionLimitVps(5.0, 15.0, 1.0, 22.5), 22.5 / 42.5, kExact);
  EXPECT_EQ(InsertionLimitVps(5.0, 45.0, 0.1, 0.0), 0.0);
  EXPECT_EQ(InsertionLimitVps(5.0, 45.0, 0.1, std::nan("")), 0.0);
}

TEST(DemandConfig, RejectsNegativeNonNumericAndUnknownKeys) {
  DemandConfig d;
  EXPECT_EQ(ErrorPath([&] {
              FromJson({{"main_flow_vps", -0.1}}, "demand", d);
            }),
            "demand.main_flow_vps");
  EXPECT_EQ(ErrorPath([&] {
              FromJson({{"ramp_flow_vps", "fast"}}, "demand", d);
            }),
            "demand.ramp_flow_vps");
  EXPECT_EQ(ErrorPath([&] { FromJson({{"main_flow", 0.3}}, "demand", d); }), "demand.main_flow");
  EXPECT_NO_THROW(FromJson({{"main_flow_vps", nullptr}, {"ramp_flow_vps", 0.1}}, "demand", d));
  EXPECT_FALSE(d.main_flow_vps.has_value());
  EXPECT_EQ(*d.ramp_flow_vps, 0.1);
  EXPECT_EQ(ErrorPath([] { CheckFlowValue(std::nan(""), "--main-flow"); }), "--main-flow");
  EXPECT_EQ(ErrorPath([] { CheckFlowValue(INFINITY, "--ramp-flow"); }), "--ramp-flow");
}

TEST_F(DemandFiles, AboveTheInsertionLimitNamesTheSourceAndTheLimit) {
  DemandConfig d;
  d.main_flow_vps = 0.6;
  d.main_flow_source = "--main-flow";
  try {
    (void)PrepareDemand(Cfg(), d);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "--main-flow");
    EXPECT_NE(e.expected().find("0.566"), std::string::npos) << e.what();
  }
  d.main_flow_vps = 0.5;
  d.ramp_flow_vps = 0.6;  // Ramp limit 0.529.
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.ramp_flow_vps");
}

TEST_F(DemandFiles, AMissingFlowIdNamesItsKey) {
  DemandConfig d;
  d.ramp_flow_id = "onramp";
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.ramp_flow_id");
}

TEST_F(DemandFiles, ScenarioWithoutFlowsAndNothingConfiguredHasNoDemand) {
  Write("s.rou.xml", "<routes/>\n");
  EXPECT_FALSE(PrepareDemand(Cfg(), DemandConfig{}).has_value());
  DemandConfig d;
  d.main_flow_vps = 0.3;
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.main_flow_id");
}

TEST_F(DemandFiles, WritesTheRatesAndKeepsTheRest) {
  DemandConfig d;
  d.main_flow_vps = 0.4;
  const std::optional<RunDemand> run = PrepareDemand(Cfg(), d);
  ASSERT_TRUE(run.has_value());
  EXPECT_EQ(run->main.rate_vps, 0.4);
  EXPECT_EQ(run->ramp.rate_vps, 0.08);  // The scenario's own.
  EXPECT_NE(run->route_text.find("period=\"exp(0.4)\""), std::string::npos) << run->route_text;
  EXPECT_NE(run->route_text.find("period=\"exp(0.08)\""), std::string::npos);
  EXPECT_EQ(run->route_text.find("exp(0.2)"), std::string::npos);
  EXPECT_NE(run->route_text.find("departSpeed=\"desired\""), std::string::npos);
  EXPECT_NEAR(run->main.limit_vps, 30.0 / 53.0, kExact);
  EXPECT_NEAR(run->main.depart_speed_mps, 30.0, kExact);
  EXPECT_NEAR(run->ramp.depart_speed_mps, 22.5, kExact);
  // Due: rate times the overlap of the flow's [begin, end] with the run.
  EXPECT_NEAR(RunDemand::Due(run->main, 0.0, 600.0), 240.0, 1e-9);
  EXPECT_NEAR(RunDemand::Due(run->ramp, 0.0, 600.0), 0.08 * 500.0, 1e-9);
}

TEST_F(DemandFiles, ARateOfZeroRemovesTheFlow) {
  DemandConfig d;
  d.ramp_flow_vps = 0.0;
  const std::optional<RunDemand> run = PrepareDemand(Cfg(), d);
  ASSERT_TRUE(run.has_value());
  EXPECT_EQ(run->route_text.find("<flow id=\"ramp\""), std::string::npos) << run->route_text;
  EXPECT_NE(run->route_text.find("<flow id=\"main\""), std::string::npos);
  EXPECT_EQ(RunDemand::Due(run->ramp, 0.0, 600.0), 0.0);
}

}  // namespace
}  // namespace mergemu::config
