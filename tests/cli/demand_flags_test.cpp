// `mergemu run --main-flow/--ramp-flow` and the demand section's bad input: each stops the start
// with exit 2 and one line naming the flag or key, the value and what was expected, before any
// output is written or sumo is started (none starts here: the checks read the built scenario's
// files only).
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <tuple>

#include <gtest/gtest.h>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;

class DemandFlagsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    dir_ = fs::temp_directory_path() /
           ("mergemu-demand-flags-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Config() const {
    return std::string(MERGEMU_SOURCE_DIR) + "/config/bronx_river_parkway.json";
  }
  // `mergemu run` with `flags`, expected to stop at the start: exit 2, one line, nothing written.
  std::string Refused(const std::vector<std::string>& flags, const std::string& config) {
    std::vector<std::string> args = {"run",    "--config", config, "--out", (dir_ / "out").string(),
                                     "--quiet"};
    args.insert(args.end(), flags.begin(), flags.end());
    const Outcome o = RunWith(args);
    EXPECT_EQ(o.code, kExitBadInput) << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << "nothing may be written before the check";
    return o.err;
  }
  std::string WriteConfig(const std::string& demand) const {
    const fs::path file = dir_ / "demand.json";
    std::ofstream(file) << R"({"scenario": {"name": "bronx_river_parkway"}, "demand": )" << demand
                        << "}";
    return file.string();
  }
  fs::path dir_;
};

TEST_F(DemandFlagsTest, NegativeNotFiniteOrNotANumberNamesTheFlagAndValue) {
  struct Case {
    std::vector<std::string> flags;
    std::string line;
  };
  const std::vector<Case> cases = {
      {{"--main-flow", "-0.1"}, "--main-flow = -0.1: expected a finite rate >= 0 veh/s"},
      {{"--ramp-flow", "-1"}, "--ramp-flow = -1: expected a finite rate >= 0 veh/s"},
      {{"--main-flow", "nan"}, "--main-flow = nan: expected a finite rate >= 0 veh/s"},
      {{"--ramp-flow", "inf"}, "--ramp-flow = inf: expected a finite rate >= 0 veh/s"},
      {{"--main-flow", "0.3x"}, "--main-flow = 0.3x: expected a rate in veh/s"},
      {{"--main-flow", ""}, "--main-flow = : expected a rate in veh/s"},
  };
  for (const Case& c : cases) {
    const std::string err = Refused(c.flags, Config());
    EXPECT_NE(err.find(c.line), std::string::npos) << c.flags[1] << ": " << err;
  }
}

TEST_F(DemandFlagsTest, AboveTheInsertionLimitNamesTheFlagAndTheLimit) {
  // Bronx main road: 30 / (5 + 45 + 30 x 0.1) = 0.566 veh/s; ramp: 22.5 / (5 + 15 + 22.5).
  std::string err = Refused({"--main-flow", "0.6"}, Config());
  EXPECT_NE(err.find("--main-flow = 0.6: expected a rate in [0, 0.566] veh/s"), std::string::npos)
      << err;
  EXPECT_NE(err.find("v / (length + minGap + v tau)"), std::string::npos) << err;
  err = Refused({"--main-flow", "0.5", "--ramp-flow", "0.53"}, Config());
  EXPECT_NE(err.find("--ramp-flow = 0.53: expected a rate in [0, 0.529] veh/s"), std::string::npos)
      << err;
}

TEST_F(DemandFlagsTest, TheConfigKeysAreNamedAsKeys) {
  std::string err = Refused({}, WriteConfig(R"({"main_flow_vps": 0.9})"));
  EXPECT_NE(err.find("demand.main_flow_vps = 0.9: expected a rate in [0, 0.566] veh/s"),
            std::string::npos)
      << err;
  err = Refused({}, WriteConfig(R"({"ramp_flow_vps": -0.2})"));
  EXPECT_NE(err.find("demand.ramp_flow_vps = -0.2: expected a finite rate >= 0 veh/s"),
            std::string::npos)
      << err;
  err = Refused({}, WriteConfig(R"({"ramp_flow_id": "onramp", "ramp_flow_vps": 0.1})"));
  EXPECT_NE(err.find("demand.ramp_flow_id = \"onramp\": expected the id of a <flow>"),
            std::string::npos)
      << err;
  // A flag wins over the key and is named as the flag.
  err = Refused({"--main-flow", "0.7"}, WriteConfig(R"({"main_flow_vps": 0.3})"));
  EXPECT_NE(err.find("--main-flow = 0.7"), std::string::npos) << err;
}

TEST_F(DemandFlagsTest, AnAttachedSumoTakesNoRate) {
  const std::string err = Refused({"--main-flow", "0.3"}, [&] {
    const fs::path file = dir_ / "attach.json";
    std::ofstream(file) << R"({"sumo": {"attach": true, "attach_to": {"port": 1}}})";
    return file.string();
  }());
  EXPECT_NE(err.find("--main-flow = 0.3: expected no rate with sumo.attach"), std::string::npos)
      << err;
}

TEST_F(DemandFlagsTest, ABatchChecksItsRatesBeforeAnyRunStarts) {
  for (const auto& [flag, value, line] :
       {std::tuple{"--main-flow", "0.7", "--main-flow = 0.7: expected a rate in [0, 0.566] veh/s"},
        std::tuple{"--ramp-flow", "-1", "--ramp-flow = -1: expected a finite rate >= 0 veh/s"}}) {
    const Outcome o = RunWith({"batch", "--config", Config(), "--seeds", "1", "--policies",
                               "fixed:0.5", "--out", (dir_ / "batch").string(), flag, value});
    EXPECT_EQ(o.code, kExitBadInput) << o.err;
    EXPECT_NE(o.err.find(line), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(dir_ / "batch")) << "no run may start before the check";
  }
}

}  // namespace
}  // namespace mergemu::cli
