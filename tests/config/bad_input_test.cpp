// Bad input at the config layer: text that is not a usable config or weights file is
// a ConfigError naming where and what, never another exception. The cases here are those the
// fuzz targets (tests/fuzz) and the bad-config table (tests/cli/bad_config_test.cpp) found.
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "config_support.hpp"
#include "mergemu/config/config.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/net_json.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;
using testing::ErrorPath;

// A network file: the shipped ensemble's first member.
std::string ShippedWeightsText() {
  std::ostringstream text;
  text << std::ifstream(std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net_a.json").rdbuf();
  return text.str();
}

TEST(ParseConfig, NumberBeyondDoubleIsAConfigErrorNamingTheFile) {
  // nlohmann::json throws out_of_range, not parse_error, for 1e999.
  try {
    (void)ParseConfig(R"({"run": {"duration_s": 1e999}})", "daemon.json");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "config file");
    EXPECT_EQ(e.value(), "daemon.json");
    EXPECT_NE(e.expected().find("number overflow"), std::string::npos) << e.what();
  }
}

TEST(ParseConfig, MalformedTextIsAConfigErrorNamingTheFile) {
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig("{\"run\": ", "daemon.json"); }), "config file");
  EXPECT_EQ(ErrorPath([] { (void)ParseConfig("", "daemon.json"); }), "config file");
}

TEST(ParseConfig, AppliesTheTextOverTheDefaults) {
  const Config defaults;
  const Config cfg = ParseConfig(R"({"run": {"duration_s": 5}})", "daemon.json");
  EXPECT_EQ(cfg.run.duration_s, 5.0);
  EXPECT_EQ(cfg.run.seed, defaults.run.seed);
}

TEST(ObjectReader, UnsignedBeyondLongIsRejectedWithTheValueAsWritten) {
  // 2^64 - 1 once wrapped to -1, so the message named a value the file does not hold.
  const json j = json::parse(R"({"seed": 18446744073709551615})");
  ObjectReader r(j, "run");
  long seed = 0;
  try {
    r.Read("seed", seed);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "run.seed");
    EXPECT_EQ(e.value(), "18446744073709551615");
  }
}

TEST(ObjectReader, LargestLongIsStillRead) {
  const json j = {{"seed", std::numeric_limits<long>::max()}};
  ObjectReader r(j, "run");
  long seed = 0;
  r.Read("seed", seed);
  EXPECT_EQ(seed, std::numeric_limits<long>::max());
}

TEST(ApplyJson, LearnedPolicyWithoutWeightsNamesTheConfigKey) {
  Config cfg;
  const json j = json::parse(R"({"coordinator": {"gain": {"policy": "learned", "weights": ""}}})");
  EXPECT_EQ(ErrorPath([&] { ApplyJson(j, cfg); }), "coordinator.gain.weights");
}

TEST(ApplyJson, EmptySumoBinaryNamesTheConfigKey) {
  Config cfg;
  const json j = json::parse(R"({"sumo": {"binary": ""}})");
  EXPECT_EQ(ErrorPath([&] { ApplyJson(j, cfg); }), "sumo.binary");
}

TEST(ApplyJson, NegativeDurationShowsTheValueAsWritten) {
  Config cfg;
  try {
    ApplyJson(json::parse(R"({"run": {"duration_s": -5}})"), cfg);
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "run.duration_s");
    EXPECT_EQ(e.value(), "-5");
  }
}

TEST(ParseNetFile, NumberBeyondDoubleIsAConfigErrorNamingTheFile) {
  std::string text = ShippedWeightsText();
  const std::string field = "\"mu_max\": 2.0";
  const auto at = text.find(field);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, field.size(), "\"mu_max\": 2e999");
  try {
    (void)ParseNetFile(text, "mu_net.json");
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "weights file");
    EXPECT_EQ(e.value(), "mu_net.json");
  }
}

TEST(LoadNetworkSet, ReadsTheShippedEnsembleAndItsMembers) {
  const std::string file = std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
  const NetworkSet set = LoadNetworkSet(file);
  EXPECT_TRUE(set.ensemble);
  ASSERT_EQ(set.members.size(), 2u);
  EXPECT_EQ(set.members[0].content_hash, ParseNetFile(ShippedWeightsText(), "a").content_hash);
  std::ostringstream text;
  text << std::ifstream(file).rdbuf();
  EXPECT_EQ(set.content_hash, ContentHash(json::parse(text.str())));
  EXPECT_EQ(set.trained_for().controller.desired_speed_mps, 30.0);
  EXPECT_EQ(set.Ensemble().size(), 2u);
}

TEST(ParseNetFile, ReadsTheShippedWeights) {
  const NetFile f = ParseNetFile(ShippedWeightsText(), "mu_net.json");
  EXPECT_EQ(f.content_hash, ContentHash(json::parse(ShippedWeightsText())));
  EXPECT_EQ(f.trained_for.controller.desired_speed_mps, 30.0);
}

}  // namespace
}  // namespace mergemu::config
