// The demand section and the run's route file (config/demand.hpp): bad rates first, then the
// insertion limit's closed form, then what the written route file holds.
#include "mergemu/config/demand.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config_support.hpp"
#include "mergemu/config/config.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ErrorPath;

constexpr double kExact = 1e-12;  // Closed forms of a few operations.

// A scenario in a fresh directory: the Bronx route file's two flows and vehicle types, and the
// lanes the flows depart on.
class DemandFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mergemu_demand_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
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
  std::string Routes() const {
    std::ifstream in(dir_ / "s.rou.xml");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  static constexpr const char* kRoutes = R"xml(<routes>
  <!-- a comment -->
  <vType id="main_car" length="5.00" minGap="45.00" tau="0.1" speedFactor="normc(1.0,0.04,0.9,1.1)"/>
  <vType id="ramp_car" length="5.00" minGap="15.00" tau="1.0" speedFactor="normc(0.9,0.04,0.8,1.0)"/>
  <route id="main" edges="main_up main_down"/>
  <route id="ramp" edges="ramp main_down"/>
  <flow id="main" type="main_car" route="main" begin="0" end="3600" period="exp(0.2)"
        departLane="0" departPos="base" departSpeed="desired"/>
  <flow id="ramp" type="ramp_car" route="ramp" begin="100" end="3600" period="exp(0.08)"
        departLane="0" departPos="base" departSpeed="desired"/>
</routes>
)xml";
  fs::path dir_;
};

TEST(DemandConfig, NegativeAndNonFiniteRatesNameTheirField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double bad : {-0.1, -1e-300, nan, inf, -inf}) {
    DemandConfig d;
    d.main_flow_vps = bad;
    ASSERT_TRUE(d.Validate().has_value()) << bad;
    EXPECT_EQ(d.Validate()->field, "main_flow_vps");
    EXPECT_EQ(d.Validate()->expected, "a finite rate >= 0 veh/s");
    d.main_flow_vps = 0.3;
    d.ramp_flow_vps = bad;
    ASSERT_TRUE(d.Validate().has_value()) << bad;
    EXPECT_EQ(d.Validate()->field, "ramp_flow_vps");
  }
  EXPECT_EQ(CheckFlowRate("--main-flow", -2.0)->Message(),
            "--main-flow = -2: expected a finite rate >= 0 veh/s");
}

TEST(DemandConfig, TheConfigFileNamesTheKey) {
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig(R"({"demand": {"main_flow_vps": -0.1}})", "c"); }),
            "demand.main_flow_vps");
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig(R"({"demand": {"ramp_flow_vps": "fast"}})", "c"); }),
            "demand.ramp_flow_vps");
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig(R"({"demand": {"main_flow": 0.3}})", "c"); }),
            "demand.main_flow");
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig(R"({"demand": {"main_flow_id": ""}})", "c"); }),
            "demand.main_flow_id");
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig(R"({"demand": {"ramp_flow_id": "main"}})", "c"); }),
            "demand.ramp_flow_id");
}

TEST(DemandConfig, NullIsTheScenarioOwnRateAndTheKeysAreTheFieldNames) {
  const Config cfg =
      ParseConfig(R"({"demand": {"main_flow_vps": null, "ramp_flow_vps": 0.1}})", "c");
  EXPECT_FALSE(cfg.demand.main_flow_vps.has_value());
  EXPECT_EQ(*cfg.demand.ramp_flow_vps, 0.1);
  const Config defaults;
  const json written = ToJson(defaults)["demand"];
  EXPECT_EQ(written, json::parse(R"({"main_flow_vps": null, "ramp_flow_vps": null,
                                     "main_flow_id": "main", "ramp_flow_id": "ramp"})"));
}

TEST_F(DemandFiles, AboveTheInsertionLimitNamesTheSourceTheValueAndTheLimit) {
  DemandConfig d;
  d.main_flow_vps = 0.6;  // Main-road limit 30 / 53 = 0.566 veh/s.
  try {
    (void)PrepareDemand(Cfg(), d, {"--main-flow", "--ramp-flow"});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "--main-flow");
    EXPECT_EQ(e.value(), "0.6");
    EXPECT_NE(e.expected().find("[0, 0.566] veh/s"), std::string::npos) << e.what();
  }
  d.main_flow_vps = 0.5;
  d.ramp_flow_vps = 0.53;  // Ramp limit 22.5 / 42.5 = 0.5294 veh/s.
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.ramp_flow_vps");
  d.ramp_flow_vps = -1.0;  // Validate() runs first.
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.ramp_flow_vps");
}

TEST_F(DemandFiles, AMissingFlowNamesItsIdKeyWhenARateIsSet) {
  DemandConfig d;
  d.ramp_flow_id = "onramp";
  EXPECT_FALSE(PrepareDemand(Cfg(), d).has_value());  // Nothing asked: not described.
  d.main_flow_vps = 0.3;
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.ramp_flow_id");
  Write("s.rou.xml", "<routes/>\n");
  EXPECT_FALSE(PrepareDemand(Cfg(), DemandConfig{}).has_value());  // Nothing asked, nothing there.
  DemandConfig rate;
  rate.main_flow_vps = 0.3;
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), rate); }), "demand.main_flow_id");
}

TEST_F(DemandFiles, UnreadableFilesNameThemselvesWhenARateIsSet) {
  DemandConfig d;
  d.main_flow_vps = 0.3;
  Write("s.rou.xml", "<routes><flow id=\"main\"");
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "scenario route file");
  EXPECT_FALSE(PrepareDemand(Cfg(), DemandConfig{}).has_value());  // SUMO will say it.
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand((dir_ / "none.sumocfg").string(), d); }),
            "scenario.sumocfg");
}

TEST(InsertionLimit, IsSpeedOverLengthMinGapAndSecureGap) {
  EXPECT_NEAR(InsertionLimitVps(5.0, 45.0, 0.1, 30.0), 30.0 / 53.0, kExact);
  EXPECT_NEAR(InsertionLimitVps(5.0, 15.0, 1.0, 22.5), 22.5 / 42.5, kExact);
  EXPECT_NEAR(InsertionLimitVps(5.0, 45.0, 1.0, 30.0), 0.375, kExact);  // tau 1 s caps it here.
  // It grows with v towards 1 / tau: a faster departure never lowers the bound.
  EXPECT_LT(InsertionLimitVps(5.0, 45.0, 0.1, 20.0), InsertionLimitVps(5.0, 45.0, 0.1, 30.0));
  EXPECT_EQ(InsertionLimitVps(5.0, 45.0, 0.1, 0.0), 0.0);
  EXPECT_EQ(InsertionLimitVps(5.0, 45.0, 0.1, std::nan("")), 0.0);
}

TEST_F(DemandFiles, UnconfiguredDescribesTheScenarioAndWritesNothing) {
  const std::optional<RunDemand> run = PrepareDemand(Cfg(), DemandConfig{});
  ASSERT_TRUE(run.has_value());
  EXPECT_FALSE(run->rewritten);
  EXPECT_TRUE(run->route_text.empty());
  EXPECT_EQ(run->main.rate_vps, 0.2);
  EXPECT_EQ(run->ramp.rate_vps, 0.08);
  EXPECT_NEAR(run->main.depart_speed_mps, 30.0, kExact);
  EXPECT_NEAR(run->ramp.depart_speed_mps, 22.5, kExact);
  EXPECT_NEAR(run->main.limit_vps, 30.0 / 53.0, kExact);
  EXPECT_NEAR(run->ramp.limit_vps, 22.5 / 42.5, kExact);
  // Due: the rate times the overlap of the flow's [begin, end] with the run.
  EXPECT_NEAR(run->main.Due(0.0, 600.0), 120.0, 1e-9);
  EXPECT_NEAR(run->ramp.Due(0.0, 600.0), 0.08 * 500.0, 1e-9);
  EXPECT_NEAR(run->ramp.Due(3500.0, 600.0), 0.08 * 100.0, 1e-9);
}

TEST_F(DemandFiles, WritesTheRatesAndKeepsTheRestAndTheScenario) {
  const std::string before = Routes();
  DemandConfig d;
  d.main_flow_vps = 0.4;
  const std::optional<RunDemand> run = PrepareDemand(Cfg(), d);
  ASSERT_TRUE(run.has_value());
  EXPECT_TRUE(run->rewritten);
  EXPECT_EQ(run->main.rate_vps, 0.4);
  EXPECT_EQ(run->ramp.rate_vps, 0.08);  // The scenario's own.
  const std::string& text = run->route_text;
  EXPECT_NE(text.find("period=\"exp(0.4)\""), std::string::npos) << text;
  EXPECT_NE(text.find("period=\"exp(0.08)\""), std::string::npos) << text;
  EXPECT_EQ(text.find("exp(0.2)"), std::string::npos) << text;
  EXPECT_NE(text.find("departSpeed=\"desired\""), std::string::npos) << text;
  EXPECT_NE(text.find("speedFactor=\"normc(1.0,0.04,0.9,1.1)\""), std::string::npos) << text;
  EXPECT_EQ(Routes(), before);  // The scenario's file is only read.
  // The written file reads back as the same demand.
  Write("s.rou.xml", text);
  const std::optional<RunDemand> again = PrepareDemand(Cfg(), DemandConfig{});
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->main.rate_vps, 0.4);
  EXPECT_EQ(again->ramp.begin_s, 100.0);
}

TEST_F(DemandFiles, ARateOfZeroRemovesTheFlow) {
  DemandConfig d;
  d.ramp_flow_vps = 0.0;
  const std::optional<RunDemand> run = PrepareDemand(Cfg(), d);
  ASSERT_TRUE(run.has_value());
  EXPECT_EQ(run->route_text.find("id=\"ramp\" type"), std::string::npos) << run->route_text;
  EXPECT_NE(run->route_text.find("<flow id=\"main\""), std::string::npos) << run->route_text;
  EXPECT_EQ(run->ramp.Due(0.0, 600.0), 0.0);
}

TEST_F(DemandFiles, AFlowOutsideTheMainFlowFileIsRefusedWhenRatesAreSet) {
  Write("s.sumocfg",
        "<configuration><input><net-file value=\"s.net.xml\"/>"
        "<route-files value=\"s.rou.xml, r.rou.xml\"/></input></configuration>\n");
  Write("r.rou.xml",
        "<routes><flow id=\"onramp\" type=\"ramp_car\" route=\"ramp\" period=\"exp(0.1)\"/>"
        "</routes>\n");
  DemandConfig d;
  d.ramp_flow_id = "onramp";
  EXPECT_TRUE(PrepareDemand(Cfg(), d).has_value());  // Described across files.
  d.main_flow_vps = 0.3;
  EXPECT_EQ(ErrorPath([&] { (void)PrepareDemand(Cfg(), d); }), "demand.ramp_flow_id");
}

}  // namespace
}  // namespace mergemu::config
