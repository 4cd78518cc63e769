// The network subcommands run in-process through mergemu::cli::Run: dataset, train, predict
// and eval-net, on small data sets in a temporary directory.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "mergemu/cli/cli.hpp"
#include "mergemu/config/net_json.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/runtime/network_policy.hpp"

namespace mergemu::cli {
namespace {

using testing::Outcome;
using testing::RunWith;

std::string Temp(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("net_cli_test_" + name)).string();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kDistributions = std::string(MERGEMU_SOURCE_DIR) + "/config/distributions.json";

// One small data set shared by the tests (made once: each sample costs an optimisation).
const std::string& SmallDataSet() {
  static const std::string path = [] {
    const std::string p = Temp("small.csv");
    const Outcome o =
        RunWith({"dataset", "--samples", "24", "--seed", "5", "--distribution", "post_merge",
                 "--distributions", kDistributions, "--out", p, "--jobs", "2"});
    EXPECT_EQ(o.code, kExitOk) << o.err;
    return p;
  }();
  return path;
}

const std::string& SmallWeights() {
  static const std::string path = [] {
    const std::string p = Temp("small_net.json");
    const Outcome o = RunWith({"train", "--data", SmallDataSet(), "--out", p, "--epochs", "3",
                               "--width", "8", "--merge-widths", "8", "--plot", Temp("none.png")});
    EXPECT_EQ(o.code, kExitOk) << o.err;
    return p;
  }();
  return path;
}

TEST(DatasetCommand, RequiresItsFlags) {
  const Outcome o = RunWith({"dataset", "--samples", "3", "--seed", "1", "--out", Temp("x.csv")});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("--distribution is required"), std::string::npos) << o.err;
}

TEST(DatasetCommand, NamesTheKnownDistributionsForAnUnknownOne) {
  const Outcome o = RunWith({"dataset", "--samples", "3", "--seed", "1", "--distribution", "nope",
                             "--distributions", kDistributions, "--out", Temp("x.csv")});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("post_merge"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("section4"), std::string::npos) << o.err;
}

TEST(DatasetCommand, RejectsAnUnknownExtension) {
  const Outcome o =
      RunWith({"dataset", "--samples", "3", "--seed", "1", "--distribution", "section4",
               "--distributions", kDistributions, "--out", Temp("x.txt")});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find(".csv"), std::string::npos) << o.err;
}

TEST(DatasetCommand, IsTheSameWhateverTheThreadCount) {
  const std::string one = Temp("jobs1.jsonl"), two = Temp("jobs2.jsonl");
  for (const auto& [file, jobs] : {std::pair{one, "1"}, std::pair{two, "2"}}) {
    const Outcome o =
        RunWith({"dataset", "--samples", "6", "--seed", "8", "--distribution", "section4",
                 "--distributions", kDistributions, "--out", file, "--jobs", jobs});
    ASSERT_EQ(o.code, kExitOk) << o.err;
  }
  EXPECT_EQ(Slurp(one), Slurp(two));
  const config::DataSet d = config::ReadDataSet(one);
  ASSERT_EQ(d.records.size(), 6u);
  EXPECT_EQ(d.recipe["seed"], 8);
  EXPECT_EQ(d.recipe["distribution_name"], "section4");
  for (const config::DataRecord& r : d.records) {
    EXPECT_GE(r.mu_star, 0.05);
    EXPECT_LE(r.mu_star, 2.0);
    EXPECT_EQ(r.feasible, r.status == "optimal");
  }
}

TEST(DatasetCommand, RangesHoldTheSamplesOfTheWholeRun) {
  const std::string whole = Temp("whole.jsonl"), tail = Temp("tail.jsonl");
  const Outcome a = RunWith({"dataset", "--samples", "5", "--seed", "9", "--distribution",
                             "post_merge", "--distributions", kDistributions, "--out", whole});
  ASSERT_EQ(a.code, kExitOk) << a.err;
  const Outcome b =
      RunWith({"dataset", "--samples", "2", "--first", "3", "--seed", "9", "--distribution",
               "post_merge", "--distributions", kDistributions, "--out", tail});
  ASSERT_EQ(b.code, kExitOk) << b.err;
  const config::DataSet w = config::ReadDataSet(whole);
  const config::DataSet t = config::ReadDataSet(tail);
  ASSERT_EQ(t.records.size(), 2u);
  EXPECT_EQ(t.recipe["first"], 3);
  for (std::size_t i = 0; i < 2; ++i) {
    const config::DataRecord& r = t.records[i];
    const config::DataRecord& expected = w.records[i + 3];
    EXPECT_EQ(r.index, expected.index);
    EXPECT_EQ(r.state.position_m, expected.state.position_m);
    EXPECT_EQ(r.state.speed_mps, expected.state.speed_mps);
    EXPECT_EQ(r.mu_star, expected.mu_star);
    EXPECT_EQ(r.cost_star, expected.cost_star);
  }
  const Outcome bad =
      RunWith({"dataset", "--samples", "2", "--first", "-1", "--seed", "9", "--distribution",
               "post_merge", "--distributions", kDistributions, "--out", tail});
  EXPECT_EQ(bad.code, kExitBadInput);
  EXPECT_NE(bad.err.find("--first"), std::string::npos) << bad.err;
}

TEST(TrainCommand, RefusesDataMadeForOtherParameters) {
  const std::string config = Temp("other.json");
  std::ofstream(config) << R"({"controller": {"desired_speed_mps": 28}})";
  const Outcome o = RunWith({"train", "--data", SmallDataSet(), "--out", Temp("o.json"), "--config",
                             config, "--epochs", "1"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("recipe.controller"), std::string::npos) << o.err;
}

TEST(TrainCommand, RefusesAnOvershootWeightOutsideItsRangeAndRecordsOneWithin) {
  const std::string out = Temp("overshoot.json");
  std::filesystem::remove(out);  // Left by an earlier run of this test.
  Outcome o = RunWith({"train", "--data", SmallDataSet(), "--out", out, "--epochs", "1",
                       "--overshoot-weight", "0"});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("--overshoot-weight"), std::string::npos) << o.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  o = RunWith({"train", "--data", SmallDataSet(), "--out", out, "--epochs", "2", "--width", "8",
               "--merge-widths", "8", "--overshoot-weight", "2.5", "--plot",
               Temp("none3.png")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  EXPECT_NE(o.out.find("overshoot weight 2.5"), std::string::npos) << o.out;
  EXPECT_EQ(config::LoadNetFile(out).training["options"]["overshoot_weight"], 2.5);
  EXPECT_EQ(config::LoadNetFile(SmallWeights()).training["options"]["overshoot_weight"], 1.0);
}

TEST(TrainCommand, WritesLoadableWeightsAndTheCurve) {
  const Outcome again =
      RunWith({"train", "--data", SmallDataSet(), "--out", Temp("again.json"), "--epochs", "3",
               "--width", "8", "--merge-widths", "8", "--plot", Temp("none2.png")});
  ASSERT_EQ(again.code, kExitOk) << again.err;
  EXPECT_NE(again.out.find("test set"), std::string::npos);
  const config::NetFile f = config::LoadNetFile(SmallWeights());
  EXPECT_EQ(f.weights.architecture.branch_widths, (std::vector<int>{8, 8}));
  EXPECT_EQ(f.training["samples"], 24);
  EXPECT_EQ(f.training["data"][0]["file"], "net_cli_test_small.csv");
  // Same data, flags and binary: the same file.
  EXPECT_EQ(config::LoadNetFile(Temp("again.json")).content_hash, f.content_hash);
  const std::string curve = Slurp(Temp("small_net.curve.csv"));
  EXPECT_EQ(curve.rfind("epoch,train_mse,validation_mse\n1,", 0), 0u) << curve;
}

TEST(PredictCommand, FailsOnAMissingWeightsFile) {
  const Outcome o = RunWith({"predict", "--weights", Temp("absent.json")}, "");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("weights file"), std::string::npos) << o.err;
}

TEST(PredictCommand, RefusesAConfigTheWeightsWereNotTrainedFor) {
  const std::string config = Temp("bounds.json");
  std::ofstream(config) << R"({"acceleration_bounds": {"max_mps2": 3.0}})";
  const Outcome o = RunWith({"predict", "--weights", SmallWeights(), "--config", config}, "");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("acceleration_bounds.max_mps2 = 3"), std::string::npos) << o.err;
}

TEST(EnsembleCommand, RequiresItsFlagsAndWritesNothingForAMissingMember) {
  Outcome o = RunWith({"ensemble", "--members", SmallWeights()});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("--members and --out are required"), std::string::npos) << o.err;
  const std::string out = Temp("refused_ensemble.json");
  o = RunWith({"ensemble", "--members", SmallWeights() + "," + Temp("absent.json"), "--out", out});
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("members[1]: weights file = " + Temp("absent.json")), std::string::npos)
      << o.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(EnsembleCommand, WritesAFileThatPredictReadsWithTheMembersSpread) {
  const std::string second = Temp("small_net_seed2.json");
  Outcome o = RunWith({"train", "--data", SmallDataSet(), "--out", second, "--epochs", "3",
                       "--width", "8", "--merge-widths", "8", "--seed", "2", "--plot",
                       Temp("none.png")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const std::string ensemble = Temp("small_ensemble.json");
  o = RunWith({"ensemble", "--members", SmallWeights() + "," + second, "--out", ensemble});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const std::string zone =
      "{\"positions\": [0, -20, -41, -60, -80, -99, -120], \"speeds\": [30, 31, 29, 28, 33, 30, "
      "27]}\n";
  const auto predict = [&](const std::string& weights) {
    const Outcome p = RunWith({"predict", "--weights", weights}, zone);
    EXPECT_EQ(p.code, kExitOk) << p.err;
    return nlohmann::json::parse(p.out);
  };
  const nlohmann::json a = predict(SmallWeights()), b = predict(second), e = predict(ensemble);
  EXPECT_FALSE(a.contains("spread"));  // A network file has none.
  const double mu_a = a["mu"], mu_b = b["mu"];
  constexpr double kRounding = 1e-12;
  EXPECT_NEAR(e["mu"].get<double>(), std::sqrt(mu_a * mu_b), kRounding);
  EXPECT_NEAR(e["spread"].get<double>(), std::abs(std::log(mu_a / mu_b)), kRounding);
}

TEST(PredictCommand, WritesAGainPerLineAndStopsAtABadLine) {
  const std::string input =
      "{\"positions\": [0, -20, -41, -60, -80, -99, -120], \"speeds\": [30, 31, 29, 28, 33, 30, "
      "27]}\n"
      "{\"positions\": [100, 70, 45], \"speeds\": [30, 25, 31]}\n"
      "{\"positions\": [0, -3], \"speeds\": [30, 30]}\n"
      "{\"positions\": [0], \"speeds\": [30]}\n";
  const Outcome o = RunWith({"predict", "--weights", SmallWeights()}, input);
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("line 3"), std::string::npos) << o.err;
  std::istringstream lines(o.out);
  std::string line;
  int count = 0;
  const net::MuNetwork network(config::LoadNetFile(SmallWeights()).weights);
  model::PlatoonState first;
  first.position_m = Eigen::Vector<double, 7>(0, -20, -41, -60, -80, -99, -120);
  first.speed_mps = Eigen::Vector<double, 7>(30, 31, 29, 28, 33, 30, 27);
  while (std::getline(lines, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    if (count == 0) {
      EXPECT_EQ(j["mu"].get<double>(), network.PredictMu(first));
    }
    EXPECT_GE(j["mu"].get<double>(), 0.05);
    EXPECT_LE(j["mu"].get<double>(), 2.0);
    EXPECT_GE(j["micros"].get<double>(), 0.0);
    ++count;
  }
  EXPECT_EQ(count, 2);
}

TEST(PredictCommand, LoadsTheShippedWeights) {
  const std::string shipped = std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
  const Outcome o = RunWith({"predict", "--weights", shipped},
                            "{\"positions\": [0, -18, -36, -55, -75, -92, -110], "
                            "\"speeds\": [30, 31, 29, 28, 33, 30, 27]}\n");
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_GE(j["mu"].get<double>(), 0.05);
  EXPECT_LE(j["mu"].get<double>(), 2.0);
}

// --certified through the daemon's code: the decision CertifiedGainPolicy makes for the zone.
TEST(PredictCommand, CertifiedRefusesABaselineOutsideTheGainRange) {
  const std::string shipped = std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
  const std::string config = Temp("baseline.json");
  std::ofstream(config) << R"({"coordinator": {"gain": {"certificate": {"baseline_mu": 3}}}})";
  const Outcome o =
      RunWith({"predict", "--certified", "--weights", shipped, "--config", config}, "");
  EXPECT_EQ(o.code, kExitBadInput);
  EXPECT_NE(o.err.find("coordinator.gain.certificate.baseline_mu = 3: expected a gain in"),
            std::string::npos)
      << o.err;
}

TEST(PredictCommand, CertifiedPrintsTheDaemonsDecisionPerZone) {
  const std::string shipped = std::string(MERGEMU_SOURCE_DIR) + "/net/weights/mu_net.json";
  const std::string input =
      "{\"positions\": [0, -18, -36, -55, -75, -92, -110], "
      "\"speeds\": [30, 31, 29, 28, 33, 30, 27]}\n"
      "{\"positions\": [0, -17, -33, -50, -67, -84, -100], "
      "\"speeds\": [34, 27, 34, 27, 34, 27, 34]}\n";
  const Outcome o = RunWith({"predict", "--certified", "--weights", shipped}, input);
  ASSERT_EQ(o.code, kExitOk) << o.err;
  const net::MuEnsemble network = config::LoadNetworkSet(shipped).Ensemble();
  const coordinator::CertifiedGainPolicy policy(
      std::make_unique<runtime::NetworkGainPolicy>(network), coordinator::CertificateModel{});
  std::istringstream lines(o.out), zones(input);
  std::string line, zone_line;
  int count = 0;
  while (std::getline(lines, line) && std::getline(zones, zone_line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    const nlohmann::json z = nlohmann::json::parse(zone_line);
    model::PlatoonState zone;
    const auto x = z["positions"].get<std::vector<double>>();
    const auto v = z["speeds"].get<std::vector<double>>();
    zone.position_m = Eigen::Map<const Eigen::VectorXd>(x.data(), 7);
    zone.speed_mps = Eigen::Map<const Eigen::VectorXd>(v.data(), 7);
    const coordinator::CertifiedGain c = policy.Certify(zone);
    EXPECT_EQ(j.size(), 5u) << line;
    EXPECT_EQ(j["mu"].get<double>(), c.mu);
    EXPECT_EQ(j["decision"].get<std::string>(), coordinator::ToString(c.source));
    EXPECT_EQ(j["cost"].get<double>(), c.at_mu.cost);
    EXPECT_EQ(j["cost_at_baseline"].get<double>(), c.at_baseline.cost);
    EXPECT_GT(j["micros"].get<double>(), 0.0);
    ++count;
  }
  EXPECT_EQ(count, 2);
}

TEST(EvalNetCommand, ReportsTheFiguresOnTheTestSplit) {
  const Outcome o =
      RunWith({"eval-net", "--weights", SmallWeights(), "--data", SmallDataSet(), "--subset",
               "test", "--time-optimizer", "1", "--out", Temp("eval.json")});
  ASSERT_EQ(o.code, kExitOk) << o.err;
  EXPECT_NE(o.out.find("regret"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(Slurp(Temp("eval.json")));
  EXPECT_EQ(j["samples"], 24 - 20 - 2);  // 85 % of 24 rounds to 20, 7.5 % to 2.
  EXPECT_GE(j["rmse_mu"].get<double>(), 0.0);
  // A feasible gain meets the bounds at t = 0 and a decoupled zone's mu_min is its optimum, so
  // the closed forms never add a break.
  EXPECT_LE(j["closed_forms_breaks_bounds"].get<int>(), j["net_breaks_bounds"].get<int>());
  EXPECT_TRUE(j.contains("closed_forms_regret_p90"));
  // Another data list than the one trained on has no recorded test split.
  const Outcome wrong = RunWith({"eval-net", "--weights", SmallWeights(), "--data",
                                 SmallDataSet() + "," + SmallDataSet(), "--subset", "test"});
  EXPECT_EQ(wrong.code, kExitBadInput);
}

}  // namespace
}  // namespace mergemu::cli
