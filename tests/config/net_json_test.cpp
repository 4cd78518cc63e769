#include "mergemu/config/net_json.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/net/training.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;

std::string TempPath(const std::string& name) {
  return (std::filesystem::path(::testing::TempDir()) / ("net_json_test_" + name)).string();
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

NetFile SampleNetFile() {
  NetFile f;
  net::Architecture a;
  a.branch_widths = {6, 5};
  a.merge_widths = {4};
  f.weights = net::ShapedWeights(a);
  net::InitialiseWeights(f.weights, 3);
  f.weights.normalisation.input_mean(2) = 29.5;
  f.weights.normalisation.input_scale(9) = 3.25;
  f.training = {{"note", "test"}};
  return f;
}

// The error message of the ConfigError thrown by fn, or "" when none is thrown.
template <typename Fn>
std::string ErrorOf(Fn fn) {
  try {
    fn();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

// Re-stamps the content hash after an edit, so that the check under test is the one reached.
json Rehashed(json j) {
  j["content_hash"] = ContentHash(j);
  return j;
}

TEST(NetFile, RejectsAnEditedFileByItsContentHash) {
  json j = ToJson(SampleNetFile());
  j["layers"]["merge"][0]["bias"][1] = 0.125;
  const std::string e = ErrorOf([&] { static_cast<void>(NetFileFromJson(j)); });
  EXPECT_NE(e.find("content_hash"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
}

TEST(NetFile, RejectsAnotherFormatOrVersion) {
  json j = ToJson(SampleNetFile());
  j["version"] = 2;
  EXPECT_NE(ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); }).find("version = 2"),
            std::string::npos);
  j = ToJson(SampleNetFile());
  j["format"] = "something-else";
  EXPECT_NE(ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); }).find("format"),
            std::string::npos);
}

TEST(NetFile, NamesTheLayerAndRowOfAWrongShape) {
  json j = ToJson(SampleNetFile());
  j["layers"]["merge"][0]["weight"][2].erase(0);  // A row one element short.
  std::string e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("layers.merge[0].weight[2] = 9 elements: expected 10 elements"),
            std::string::npos)
      << e;
  j = ToJson(SampleNetFile());
  j["layers"]["speed_branch"].erase(1);
  e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("layers.speed_branch = 1 layers"), std::string::npos) << e;
  j = ToJson(SampleNetFile());
  j["architecture"]["merge_widths"] = json::array({4, 0});
  e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("architecture.merge_widths[1]"), std::string::npos) << e;
}

TEST(NetFile, RejectsBadValuesAndUnknownKeys) {
  json j = ToJson(SampleNetFile());
  j["normalisation"]["input_scale"][4] = -1.0;
  std::string e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("input_scale[4]"), std::string::npos) << e;
  j = ToJson(SampleNetFile());
  j["layers"]["position_branch"][0]["bias"][0] = nullptr;
  e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("layers.position_branch[0].bias[0] = null: expected a number"),
            std::string::npos)
      << e;
  j = ToJson(SampleNetFile());
  j["normalisation"]["mu_max"] = 3.0;  // No longer the optimiser's range it was trained for.
  e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("trained_for.optimizer"), std::string::npos) << e;
  j = ToJson(SampleNetFile());
  j["extra"] = 1;
  e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(j))); });
  EXPECT_NE(e.find("extra"), std::string::npos) << e;
}

TEST(NetFile, LoadNamesTheFileWhenUnreadableOrMalformed) {
  EXPECT_NE(ErrorOf([] {
              static_cast<void>(LoadNetFile(TempPath("missing.json")));
            }).find("weights file"),
            std::string::npos);
  const std::string bad = TempPath("bad.json");
  WriteText(bad, "{\"format\": ");
  EXPECT_NE(ErrorOf([&] { static_cast<void>(LoadNetFile(bad)); }).find("valid JSON"),
            std::string::npos);
}

TEST(NetFile, RoundTripsEveryNumberAndPredictsTheSame) {
  const NetFile f = SampleNetFile();
  const std::string path = TempPath("roundtrip.json");
  SaveNetFile(path, f);
  const NetFile g = LoadNetFile(path);
  EXPECT_EQ(g.content_hash, ContentHash(ToJson(f)));
  EXPECT_EQ(g.weights.normalisation.input_mean, f.weights.normalisation.input_mean);
  EXPECT_EQ(g.weights.merge[0].weight, f.weights.merge[0].weight);
  EXPECT_EQ(g.training, f.training);
  const net::MuNetwork a(f.weights), b(g.weights);
  const model::PlatoonState s = model::SampleBox(model::BoxDistribution{}, 5, 0);
  EXPECT_EQ(a.PredictMu(s), b.PredictMu(s));
}

// The encodings round-trip by name; a file written before they existed (no such keys) reads as
// the seed's; an unknown name is refused with the names it may take.
TEST(NetFile, ReadsTheEncodingsByNameAndDefaultsThemWhenAbsent) {
  NetFile f = SampleNetFile();
  f.weights.architecture.position_input = net::PositionInput::kLogSpacing;
  f.weights.architecture.gain_target = net::GainTarget::kLog;
  f.weights.architecture.spacing_offset_m = 4.5;
  const json j = ToJson(f);
  EXPECT_EQ(j["architecture"]["position_input"], "log_spacing");
  const NetFile g = NetFileFromJson(j);
  EXPECT_EQ(g.weights.architecture.position_input, net::PositionInput::kLogSpacing);
  EXPECT_EQ(g.weights.architecture.gain_target, net::GainTarget::kLog);
  EXPECT_EQ(g.weights.architecture.spacing_offset_m, 4.5);

  json old = ToJson(SampleNetFile());
  for (const char* key : {"position_input", "gain_target", "spacing_offset_m"}) {
    old["architecture"].erase(key);
  }
  const NetFile h = NetFileFromJson(Rehashed(old));
  EXPECT_EQ(h.weights.architecture.position_input, net::PositionInput::kRelative);
  EXPECT_EQ(h.weights.architecture.gain_target, net::GainTarget::kLinear);

  json bad = j;
  bad["architecture"]["gain_target"] = "cubic";
  const std::string e = ErrorOf([&] { static_cast<void>(NetFileFromJson(Rehashed(bad))); });
  EXPECT_NE(e.find("architecture.gain_target = \"cubic\": expected one of \"linear\", \"log\""),
            std::string::npos)
      << e;
}

TEST(CheckTrainedFor, NamesTheFirstDifferingParameter) {
  const NetTrainedFor t;
  model::ControllerParams c;
  c.desired_speed_mps = 25.0;
  const std::string e = ErrorOf([&] {
    CheckTrainedFor(t, c, model::HorizonOptions{}, model::AccelBounds{}, model::OptimizerOptions{});
  });
  EXPECT_NE(e.find("controller.desired_speed_mps = 25"), std::string::npos) << e;
  EXPECT_EQ(ErrorOf([&] {
              CheckTrainedFor(t, model::ControllerParams{}, model::HorizonOptions{},
                              model::AccelBounds{}, model::OptimizerOptions{});
            }),
            "");
}

TEST(Distributions, RejectsUnknownKindsFieldsAndNames) {
  const std::string path = TempPath("distributions.json");
  WriteText(path, R"({"version": 1, "distributions": {"a": {"kind": "ring"}}})");
  EXPECT_NE(
      ErrorOf([&] { static_cast<void>(LoadDistributions(path)); }).find("distributions.a.kind"),
      std::string::npos);
  WriteText(path, R"({"version": 1, "distributions": {"a": {"kind": "merge", "gap": 3}}})");
  EXPECT_NE(
      ErrorOf([&] { static_cast<void>(LoadDistributions(path)); }).find("distributions.a.gap"),
      std::string::npos);
  WriteText(path,
            R"({"version": 1, "distributions": {"a": {"kind": "merge", "merged_gap_min_m": 20}}})");
  EXPECT_NE(ErrorOf([&] {
              static_cast<void>(LoadDistributions(path));
            }).find("distributions.a.spacing_min_m"),
            std::string::npos);
  WriteText(path,
            R"({"version": 1, "distributions": {"a": {"kind": "box"}, "b": {"kind": "merge"}}})");
  const std::string e = ErrorOf([&] { static_cast<void>(LoadDistribution(path, "c")); });
  EXPECT_NE(e.find("(a, b)"), std::string::npos) << e;
}

TEST(Distributions, MapsFieldsOverTheStructDefaults) {
  const std::string path = TempPath("distributions_ok.json");
  WriteText(path, R"({"version": 1, "distributions": {
      "box": {"kind": "box", "vehicles": 5, "speed_max_mps": 31},
      "m": {"kind": "merge", "merged_speed_min_mps": 21}}})");
  const auto all = LoadDistributions(path);
  const auto& box = std::get<model::BoxDistribution>(all.at("box"));
  EXPECT_EQ(box.vehicles, 5);
  EXPECT_EQ(box.speed_max_mps, 31.0);
  EXPECT_EQ(box.spacing_min_m, model::BoxDistribution{}.spacing_min_m);
  const auto& m = std::get<net::MergeDistribution>(all.at("m"));
  EXPECT_EQ(m.merged_speed_min_mps, 21.0);
  const json back = ToJson(all.at("m"));
  EXPECT_EQ(back["kind"], "merge");
  EXPECT_EQ(back["merged_speed_min_mps"], 21.0);
}

DataSet SampleDataSet() {
  DataSet d;
  d.recipe = {{"seed", 4}, {"distribution_name", "x"}};
  for (std::uint64_t i = 0; i < 3; ++i) {
    DataRecord r;
    r.index = i;
    r.state = model::SampleBox(model::BoxDistribution{}, 4, i);
    r.mu_star = 0.1 + 0.3 * static_cast<double>(i) + 1e-13;
    r.cost_star = 12.345678901234567;
    r.feasible = i != 1;
    r.status = r.feasible ? "optimal" : "infeasible";
    r.violation_mps2 =
        i == 2 ? std::numeric_limits<double>::infinity() : 0.1 * static_cast<double>(i);
    r.max_accel_mps2 = 3.1;
    r.min_accel_mps2 = -2.9;
    r.cost_0_5 = 20.0 / 3.0;
    r.feasible_0_5 = i == 0;
    d.records.push_back(r);
  }
  return d;
}

TEST(DataSet, FormatFollowsTheExtension) {
  EXPECT_EQ(DataFormatFor("a/b.CSV", "--out"), DataFormat::kCsv);
  EXPECT_EQ(DataFormatFor("b.jsonl", "--out"), DataFormat::kJsonLines);
  EXPECT_NE(
      ErrorOf([] { static_cast<void>(DataFormatFor("b.txt", "--out")); }).find("--out = b.txt"),
      std::string::npos);
}

TEST(DataSet, RoundTripsExactlyInBothFormats) {
  const DataSet d = SampleDataSet();
  for (const char* name : {"set.csv", "set.jsonl"}) {
    const std::string path = TempPath(name);
    {
      std::ofstream out(path);
      WriteDataSet(out, DataFormatFor(path, "--out"), d);
    }
    const DataSet e = ReadDataSet(path);
    EXPECT_EQ(e.recipe, d.recipe) << name;
    ASSERT_EQ(e.records.size(), d.records.size()) << name;
    for (std::size_t i = 0; i < d.records.size(); ++i) {
      const DataRecord &a = d.records[i], &b = e.records[i];
      EXPECT_EQ(b.index, a.index);
      EXPECT_EQ(b.state.position_m, a.state.position_m) << name;
      EXPECT_EQ(b.state.speed_mps, a.state.speed_mps) << name;
      EXPECT_EQ(b.mu_star, a.mu_star) << name;
      EXPECT_EQ(b.cost_star, a.cost_star);
      EXPECT_EQ(b.feasible, a.feasible);
      EXPECT_EQ(b.status, a.status);
      EXPECT_EQ(b.violation_mps2, a.violation_mps2) << name;
      EXPECT_EQ(b.cost_0_5, a.cost_0_5);
      EXPECT_EQ(b.feasible_0_5, a.feasible_0_5);
    }
  }
}

TEST(DataSet, NamesTheFileLineAndColumnOfABadCell) {
  const std::string path = TempPath("bad.csv");
  {
    std::ofstream out(path);
    WriteDataSet(out, DataFormat::kCsv, SampleDataSet());
  }
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const auto third_line = s.find('\n', s.find('\n') + 1) + 1;  // The first data row.
  s.replace(s.find(',', third_line) + 1, 0, "x");              // "x<number>" in column x0.
  WriteText(path, s);
  const std::string e = ErrorOf([&] { static_cast<void>(ReadDataSet(path)); });
  EXPECT_NE(e.find(path + ":3: x0"), std::string::npos) << e;
}

}  // namespace
}  // namespace mergemu::config
