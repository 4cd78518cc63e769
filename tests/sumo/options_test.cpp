#include "mergemu/sumo/options.hpp"

#include <algorithm>

#include <gtest/gtest.h>

namespace mergemu::sumo {
namespace {

// The value following `flag` in the argument list, or "" when the flag is absent.
std::string ValueOf(const std::vector<std::string>& args, const std::string& flag) {
  const auto it = std::find(args.begin(), args.end(), flag);
  if (it == args.end() || it + 1 == args.end()) return "";
  return *(it + 1);
}

LaunchOptions Valid() {
  LaunchOptions options;
  options.config_file = "scenario.sumocfg";
  return options;
}

TEST(LaunchOptions, RejectsAMissingConfig) {
  LaunchOptions options;
  std::string message;
  ASSERT_TRUE(options.Validate().has_value());
  message = options.Validate()->Message();
  EXPECT_EQ(message.rfind("config_file = ", 0), 0u) << message;
}

TEST(LaunchOptions, RejectsOutOfRangeValuesNamingTheField) {
  std::string message;
  LaunchOptions options = Valid();
  options.step_length_s = 0.0;
  ASSERT_TRUE(options.Validate().has_value());
  message = options.Validate()->Message();
  EXPECT_EQ(message.rfind("step_length_s = 0: expected", 0), 0u) << message;
  options = Valid();
  options.seed = 1ull << 40;
  ASSERT_TRUE(options.Validate().has_value());
  message = options.Validate()->Message();
  EXPECT_EQ(message.rfind("seed = ", 0), 0u) << message;
  options = Valid();
  options.collision_action = "explode";
  ASSERT_TRUE(options.Validate().has_value());
  message = options.Validate()->Message();
  EXPECT_EQ(message.rfind("collision_action = \"explode\"", 0), 0u) << message;
  options = Valid();
  options.num_clients = 0;
  ASSERT_TRUE(options.Validate().has_value());
  message = options.Validate()->Message();
  EXPECT_EQ(message.rfind("num_clients = 0", 0), 0u) << message;
}

TEST(AttachOptions, RejectsABadPort) {
  AttachOptions options;
  options.port = 70000;
  std::string message;
  ASSERT_TRUE(options.Validate().has_value());
  message = options.Validate()->Message();
  EXPECT_EQ(message.rfind("port = 70000", 0), 0u) << message;
  options.port = 8813;
  EXPECT_FALSE(options.Validate().has_value()) << options.Validate()->Message();
}

TEST(Backend, ParsesItsOwnNames) {
  for (const Backend b : {Backend::kLibtraci, Backend::kLibsumo}) {
    EXPECT_EQ(ParseBackend(ToString(b)), b);
  }
  EXPECT_FALSE(ParseBackend("fake"));
  EXPECT_FALSE(ParseBackend("LIBSUMO"));
}

TEST(SumoArguments, CarryTheCoSimulationFlags) {
  LaunchOptions options = Valid();
  options.step_length_s = 0.05;
  options.seed = 7;
  options.end_time_s = 120.0;
  options.extra_args = {"--summary-output", "s.xml"};
  const std::vector<std::string> args = SumoArguments(options, std::nullopt);
  EXPECT_EQ(args.front(), "sumo");
  EXPECT_EQ(ValueOf(args, "-c"), "scenario.sumocfg");
  EXPECT_EQ(ValueOf(args, "--step-method.ballistic"), "true");
  EXPECT_EQ(ValueOf(args, "--collision.mingap-factor"), "0");
  EXPECT_EQ(ValueOf(args, "--collision.action"), "warn");
  EXPECT_EQ(ValueOf(args, "--seed"), "7");
  EXPECT_EQ(std::stod(ValueOf(args, "--step-length")), 0.05);
  EXPECT_EQ(std::stod(ValueOf(args, "--end")), 120.0);
  EXPECT_EQ(ValueOf(args, "--remote-port"), "");
  EXPECT_EQ(args.back(), "s.xml");
}

TEST(SumoArguments, RemotePortAddsTheClientCount) {
  LaunchOptions options = Valid();
  options.num_clients = 2;
  options.time_to_teleport_s = 0.0;
  const std::vector<std::string> args = SumoArguments(options, 40123);
  EXPECT_EQ(ValueOf(args, "--remote-port"), "40123");
  EXPECT_EQ(ValueOf(args, "--num-clients"), "2");
  EXPECT_EQ(ValueOf(args, "--time-to-teleport"), "-1");
}

TEST(FindProgram, FindsAShellButNotANonsenseName) {
  EXPECT_FALSE(FindProgram("sh").empty());
  EXPECT_TRUE(FindProgram("mergemu-no-such-program-here").empty());
  EXPECT_TRUE(FindProgram("/nonexistent/sumo").empty());
}

}  // namespace
}  // namespace mergemu::sumo
