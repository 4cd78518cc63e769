// Bad input, tried: a table of wrong configs given to `mergemu run --config FILE` in
// process. Each starts from the shipped config/bronx_river_parkway.json and sets or erases JSON
// pointers (or replaces the whole text, or points the learned policy at a damaged weights file);
// each must end the run before SUMO starts, with exit code 2 and one stderr line naming the
// JSON path and the value.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/config.hpp"
#include "mergemu/config/net_json.hpp"

namespace mergemu::cli {
namespace {

using nlohmann::json;
using testing::Outcome;
using testing::RunWith;

namespace fs = std::filesystem;

// Which weights file the learned policy is given.
enum class Weights {
  kShipped,    // net/weights/mu_net.json, as the shipped config names it.
  kAbsent,     // A path where no file is.
  kTruncated,  // The shipped file cut in half.
  kEdited,     // One bias changed, the content hash left as it was.
  kOtherZone,  // architecture.vehicles = 5, re-hashed: a network for another zone size.
  kEditedMember,  // An ensemble whose first member was edited and re-hashed after it was pinned.
};

struct BadConfig {
  std::string name{};  // The test's name.
  // JSON pointer -> value, set over the shipped config.
  std::vector<std::pair<std::string, json>> set{};
  std::vector<std::string> erase{};   // JSON pointers removed.
  std::optional<std::string> text{};  // The file's whole text, instead of a mutation.
  Weights weights{Weights::kShipped};
  std::string path{};   // Expected in stderr, followed by " = " ...
  std::string value{};  // ... and this value, on the same line.
};

void PrintTo(const BadConfig& c, std::ostream* out) { *out << c.name; }

std::string Source(const std::string& relative) {
  return std::string(MERGEMU_SOURCE_DIR) + "/" + relative;
}

json ReadJson(const std::string& file) { return json::parse(std::ifstream(file)); }

std::string ReadText(const std::string& file) {
  std::ostringstream text;
  text << std::ifstream(file).rdbuf();
  return text.str();
}

class BadConfigTest : public ::testing::TestWithParam<BadConfig> {
 protected:
  void SetUp() override {
    ::setenv("MERGEMU_SCENARIO_DIR", MERGEMU_SCENARIO_DIR, 1);
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "-" + info->name();
    for (char& c : name) {
      if (c == '/') c = '-';
    }
    dir_ = fs::temp_directory_path() / ("mergemu-bad-" + name + "-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The shipped config, made runnable from dir_: an absolute weights path, outputs in dir_ and
  // one simulated second, so a case that wrongly passed would fail fast rather than run 600 s.
  json Base() const {
    json j = ReadJson(Source("config/bronx_river_parkway.json"));
    j["coordinator"]["gain"]["weights"] = Source("net/weights/mu_net.json");
    j["run"]["out_dir"] = Out();
    j["run"]["duration_s"] = 1.0;
    return j;
  }

  std::string Out() const { return (dir_ / "out").string(); }

  std::string WeightsFile(Weights w) const {
    const std::string shipped = Source("net/weights/mu_net.json");
    const std::string member = Source("net/weights/mu_net_a.json");  // A network file.
    switch (w) {
      case Weights::kShipped:
        return shipped;
      case Weights::kAbsent:
        return (dir_ / "absent_weights.json").string();
      case Weights::kTruncated: {
        const std::string text = ReadText(shipped);
        const std::string file = (dir_ / "truncated.json").string();
        std::ofstream(file) << text.substr(0, text.size() / 2);
        return file;
      }
      case Weights::kEdited: {
        json j = ReadJson(member);
        j["layers"]["merge"][0]["bias"][0] = 0.25;
        const std::string file = (dir_ / "edited.json").string();
        std::ofstream(file) << j.dump(1);
        return file;
      }
      case Weights::kOtherZone: {
        json j = ReadJson(member);
        j["architecture"]["vehicles"] = 5;
        j["content_hash"] = config::ContentHash(j);
        const std::string file = (dir_ / "other_zone.json").string();
        std::ofstream(file) << j.dump(1);
        return file;
      }
      case Weights::kEditedMember: {
        json edited = ReadJson(member);
        edited["layers"]["merge"][0]["bias"][0] = 0.25;
        edited["content_hash"] = config::ContentHash(edited);
        std::ofstream((dir_ / "a.json").string()) << edited.dump(1);
        json ensemble = ReadJson(shipped);
        ensemble["members"][0]["file"] = "a.json";  // Still pinned to the shipped member's hash.
        ensemble["members"][1]["file"] = Source("net/weights/mu_net_b.json");
        ensemble["content_hash"] = config::ContentHash(ensemble);
        const std::string file = (dir_ / "ensemble.json").string();
        std::ofstream(file) << ensemble.dump(1);
        return file;
      }
    }
    return shipped;
  }

  // Writes the case's config and returns its file name.
  std::string Write(const BadConfig& c) const {
    const std::string file = (dir_ / "config.json").string();
    if (c.text) {
      std::ofstream(file) << *c.text;
      return file;
    }
    json j = Base();
    j["coordinator"]["gain"]["weights"] = WeightsFile(c.weights);
    for (const auto& [pointer, value] : c.set) j[json::json_pointer(pointer)] = value;
    for (const std::string& pointer : c.erase) {
      const json::json_pointer p(pointer);
      j[p.parent_pointer()].erase(p.back());
    }
    std::ofstream(file) << j.dump(1);
    return file;
  }

  fs::path dir_;
};

TEST_F(BadConfigTest, ShippedConfigPassesEveryCheckTheTableBreaks) {
  // The baseline of the table: what each case changes is what makes it fail.
  const std::string file = (dir_ / "base.json").string();
  std::ofstream(file) << Base().dump(1);
  const config::Config cfg = config::LoadConfig(file);
  EXPECT_EQ(cfg.coordinator.gain.policy, coordinator::GainPolicyKind::kLearned);
  const config::NetworkSet net = config::LoadNetworkSet(cfg.coordinator.gain.weights);
  EXPECT_NO_THROW(config::CheckTrainedFor(net, cfg.controller, cfg.horizon,
                                          cfg.acceleration_bounds, cfg.optimizer));
  EXPECT_TRUE(fs::exists(fs::path(MERGEMU_SCENARIO_DIR) / cfg.scenario.name /
                         (cfg.scenario.name + ".sumocfg")));
}

TEST_F(BadConfigTest, MissingConfigFileNamesTheFile) {
  const std::string file = (dir_ / "absent.json").string();
  const Outcome o = RunWith({"run", "--config", file, "--quiet"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("config file = " + file + ": expected a readable file"), std::string::npos)
      << o.err;
}

TEST_P(BadConfigTest, StopsBeforeSumoNamingPathAndValue) {
  const BadConfig& c = GetParam();
  const Outcome o = RunWith({"run", "--config", Write(c), "--quiet"});
  // The table of outcomes for docs/reliability.md: --gtest_output=xml records each line.
  RecordProperty("stderr", o.err);
  EXPECT_EQ(o.code, kExitBadInput) << o.err;
  // One line: "mergemu run: <path> = <value>: expected ...".
  ASSERT_FALSE(o.err.empty());
  EXPECT_EQ(o.err.find('\n'), o.err.size() - 1) << o.err;
  EXPECT_EQ(o.err.rfind("mergemu run: ", 0), 0u) << o.err;
  const auto at = o.err.find(c.path + " = ");
  ASSERT_NE(at, std::string::npos) << "path " << c.path << " not in: " << o.err;
  EXPECT_NE(o.err.find(c.value, at + c.path.size()), std::string::npos)
      << "value " << c.value << " not after the path in: " << o.err;
  // Stopped before SUMO: the run made no output directory and printed nothing.
  EXPECT_FALSE(fs::exists(Out())) << o.err;
  EXPECT_TRUE(o.out.empty()) << o.out;
}

const std::vector<BadConfig> kBadConfigs = {
    {.name = "MalformedJson",
     .text = R"({"run": {"duration_s": 5,}})",
     .path = "config file",
     // Where and what was expected, without the library's "[json.exception...]" prefix.
     .value = "config.json: expected valid JSON (parse error at line 1, column 26: syntax error "
              "while parsing object key - unexpected '}'; expected string literal)"},
    {.name = "NumberBeyondDouble",
     .text = R"({"run": {"duration_s": 1e999}})",
     .path = "config file",
     .value = "config.json: expected valid JSON (number overflow parsing '1e999')"},
    {.name = "TopLevelArray", .text = "[1, 2]", .path = "(top level)", .value = "[1,2]"},
    {.name = "SectionNotAnObject",
     .set = {{"/controller", 5}},
     .path = "controller",
     .value = "5: expected a JSON object"},
    {.name = "StringForNumber",
     .set = {{"/controller/max_speed_mps", "35"}},
     .path = "controller.max_speed_mps",
     .value = "\"35\""},
    {.name = "FractionForInteger", .set = {{"/run/seed", 4.5}}, .path = "run.seed", .value = "4.5"},
    {.name = "UnknownField",
     .set = {{"/controller/max_speed", 35}},
     .path = "controller.max_speed",
     .value = "35: expected no such key here"},
    {.name = "UnknownSection",
     .set = {{"/controler", json::object()}},
     .path = "controler",
     .value = "{}"},
    {.name = "NegativeSpacingL",
     .set = {{"/controller/min_spacing_m", -5.0}},
     .path = "controller.min_spacing_m",
     .value = "-5"},
    {.name = "LambdaEqualToL",
     .set = {{"/controller/interaction_range_m", 5.0}},
     .path = "controller.interaction_range_m",
     .value = "5: expected a finite value > min_spacing_m (lambda > L)"},
    {.name = "LambdaBelowL",
     .set = {{"/controller/interaction_range_m", 3.0}},
     .path = "controller.interaction_range_m",
     .value = "3"},
    {.name = "DesiredSpeedAtMax",
     .set = {{"/controller/desired_speed_mps", 35.0}},
     .path = "controller.desired_speed_mps",
     .value = "35: expected a value in (0, max_speed_mps)"},
    {.name = "DesiredSpeedAboveMax",
     .set = {{"/controller/desired_speed_mps", 40.0}},
     .path = "controller.desired_speed_mps",
     .value = "40"},
    {.name = "NegativeRampZoneLength",
     .set = {{"/coordinator/planner", {{"ramp_zone_length_m", -100.0}}}},
     .path = "coordinator.planner.ramp_zone_length_m",
     .value = "-100"},
    {.name = "NegativeZoneUpstreamLength",
     .set = {{"/coordinator/zone", {{"upstream_m", -1.0}}}},
     .path = "coordinator.zone.upstream_m",
     .value = "-1"},
    {.name = "FixedMuAboveTwo",
     .set = {{"/coordinator/gain/policy", "fixed"}, {"/coordinator/gain/fixed_mu", 2.5}},
     .path = "coordinator.gain.fixed_mu",
     .value = "2.5: expected a gain in [mu_min, mu_max] = [0.05, 2]"},
    {.name = "FixedMuZero",
     .set = {{"/coordinator/gain/policy", "fixed"}, {"/coordinator/gain/fixed_mu", 0}},
     .path = "coordinator.gain.fixed_mu",
     .value = "0"},
    {.name = "UnknownPolicy",
     .set = {{"/coordinator/gain/policy", "best"}},
     .path = "coordinator.gain.policy",
     .value = "\"best\""},
    {.name = "LearnedWithoutWeights",
     .set = {{"/coordinator/gain/weights", ""}},
     .path = "coordinator.gain.weights",
     .value = "\"\""},
    {.name = "WeightsFileMissing",
     .weights = Weights::kAbsent,
     .path = "weights file",
     .value = "absent_weights.json: expected a readable file"},
    {.name = "WeightsFileTruncated",
     .weights = Weights::kTruncated,
     .path = "weights file",
     // The line and column depend on the shipped file; the library's prefix must be gone.
     .value = "truncated.json: expected valid JSON (parse error at line "},
    {.name = "WeightsFileEditedHashKept",
     .weights = Weights::kEdited,
     .path = "edited.json: content_hash",
     .value = "\"fnv1a64:"},
    {.name = "WeightsForOtherZoneSize",
     .weights = Weights::kOtherZone,
     .path = "other_zone.json: architecture.vehicles",
     .value = "5: expected 7"},
    {.name = "EnsembleMemberChangedAfterItWasPinned",
     .weights = Weights::kEditedMember,
     .path = "ensemble.json: members[0].content_hash",
     .value = "\"fnv1a64:e731e1be4ea9c0f0\": expected fnv1a64:"},
    {.name = "WeightsTrainedForOtherDesiredSpeed",
     .set = {{"/controller/desired_speed_mps", 25.0}},
     .path = "controller.desired_speed_mps",
     .value = "25: expected 30 as the network was trained for"},
    {.name = "WeightsTrainedForOtherHorizon",
     .set = {{"/horizon", {{"horizon_s", 40.0}}}},
     .path = "horizon.horizon_s",
     .value = "40"},
    {.name = "NegativeDuration",
     .set = {{"/run/duration_s", -5.0}},
     .path = "run.duration_s",
     .value = "-5: expected a value in (0, 1e7] s"},
    {.name = "NegativeSeed", .set = {{"/run/seed", -1}}, .path = "run.seed", .value = "-1"},
    {.name = "SeedBeyondLong",
     .set = {{"/run/seed", 18446744073709551615ULL}},
     .path = "run.seed",
     .value = "18446744073709551615"},
    {.name = "EmptyOutDir", .set = {{"/run/out_dir", ""}}, .path = "run.out_dir", .value = "\"\""},
    {.name = "OutDirThatCannotBeCreated",
     .set = {{"/run/out_dir", "/proc/mergemu-out"}},
     .path = "run.out_dir",
     .value = "\"/proc/mergemu-out\": expected a directory that can be created"},
    {.name = "UnknownBackend",
     .set = {{"/sumo/backend", "tcp"}},
     .path = "sumo.backend",
     .value = "\"tcp\""},
    {.name = "EmptySumoBinary",
     .set = {{"/sumo/binary", ""}},
     .path = "sumo.binary",
     .value = "\"\""},
    {.name = "ZeroStepLength",
     .set = {{"/sumo/step_length_s", 0.0}},
     .path = "sumo.step_length_s",
     .value = "0"},
    {.name = "AttachToBadPort",
     .set = {{"/sumo/attach", true}, {"/sumo/attach_to", {{"port", 70000}}}},
     .path = "sumo.attach_to.port",
     .value = "70000: expected an integer in [1, 65535]"},
    {.name = "AttachWithLibsumo",
     .set = {{"/sumo/attach", true}, {"/sumo/backend", "libsumo"}},
     .path = "sumo.attach",
     .value = "true"},
    {.name = "ScenarioSumocfgMissing",
     .set = {{"/scenario/sumocfg", "nowhere.sumocfg"}},
     .path = "scenario.sumocfg",
     .value = "\"nowhere.sumocfg\""},
    {.name = "ScenarioUnknownName",
     .set = {{"/scenario/name", "atlantis"}},
     .path = "scenario.name",
     .value = "\"atlantis\""},
    {.name = "MergeEdgeNotOnMainRoad",
     .set = {{"/scenario/road/merge_edge", "ramp"}},
     .path = "scenario.road.merge_edge",
     .value = "\"ramp\""},
    {.name = "EmptyEdgeId",
     .set = {{"/scenario/road/main_edges/0", ""}},
     .path = "scenario.road.main_edges[0]",
     .value = "\"\""},
    {.name = "PositiveMinAcceleration",
     .set = {{"/acceleration_bounds", {{"min_mps2", 1.0}}}},
     .path = "acceleration_bounds.min_mps2",
     .value = "1"},
    {.name = "PenetrationAboveOne",
     .set = {{"/loop/penetration", 1.5}},
     .path = "loop.penetration",
     .value = "1.5"},
    {.name = "NegativeActuationLag",
     .set = {{"/loop/actuation_lag_s", -0.25}},
     .path = "loop.actuation_lag_s",
     .value = "-0.25"},
    {.name = "NegativeMainFlow",
     .set = {{"/demand/main_flow_vps", -0.1}},
     .path = "demand.main_flow_vps",
     .value = "-0.1: expected a finite rate >= 0 veh/s"},
    {.name = "MainFlowAboveTheInsertionLimit",
     .set = {{"/demand/main_flow_vps", 0.9}},
     .path = "demand.main_flow_vps",
     .value = "0.9: expected a rate in [0, 0.566] veh/s"},
    {.name = "RampFlowIdNotInTheRouteFile",
     .set = {{"/demand/ramp_flow_id", "onramp"}, {"/demand/ramp_flow_vps", 0.1}},
     .path = "demand.ramp_flow_id",
     .value = "\"onramp\": expected the id of a <flow>"},
    {.name = "ErasedMergeEdgeLeavesDefaultThatIsNotMainRoad",
     .set = {{"/scenario/road/main_edges", json::array({"a", "b"})}},
     .erase = {"/scenario/road/merge_edge"},
     .path = "scenario.road.merge_edge",
     .value = "\"main_down\": expected one of main_edges"},
};

INSTANTIATE_TEST_SUITE_P(Table, BadConfigTest, ::testing::ValuesIn(kBadConfigs),
                         [](const ::testing::TestParamInfo<BadConfig>& info) {
                           return info.param.name;
                         });

}  // namespace
}  // namespace mergemu::cli
