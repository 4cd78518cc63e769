// The ensemble file (network_set.hpp): what it refuses, by field, and what it reads.
#include "mergemu/config/network_set.hpp"

#include <filesystem>
#include <functional>
#include <fstream>

#include <gtest/gtest.h>

#include "mergemu/config/json_reader.hpp"
#include "mergemu/net/training.hpp"

namespace mergemu::config {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class NetworkSetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::path(::testing::TempDir()) / ("network_set_" + test);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    SaveNetFile(Path("a.json"), Member(1));
    SaveNetFile(Path("b.json"), Member(2));
  }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  static NetFile Member(std::uint64_t seed) {
    net::Architecture a;
    a.branch_widths = {6, 5};
    a.merge_widths = {4};
    NetFile f;
    f.weights = net::ShapedWeights(a);
    net::InitialiseWeights(f.weights, seed);
    f.training = {{"seed", seed}};
    return f;
  }
  // An ensemble file of a.json and b.json, edited by `edit` and re-hashed.
  std::string Ensemble(const std::function<void(json&)>& edit) const {
    SaveEnsembleFile(Path("e.json"), {"a.json", "b.json"});
    json j = json::parse(std::ifstream(Path("e.json")));
    edit(j);
    j["content_hash"] = ContentHash(j);
    std::ofstream(Path("e.json")) << j.dump(1);
    return Path("e.json");
  }
  // The error LoadNetworkSet gives, "" when it reads the file.
  static std::string ErrorOf(const std::string& file) {
    try {
      (void)LoadNetworkSet(file);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(NetworkSetTest, RefusesAnUnknownFormatNamingBoth) {
  const std::string e = ErrorOf(Ensemble([](json& j) { j["format"] = "mergemu-mu-forest"; }));
  EXPECT_NE(e.find("e.json: format = \"mergemu-mu-forest\": expected \"mergemu-mu-network\" or "
                   "\"mergemu-mu-ensemble\""),
            std::string::npos)
      << e;
}

TEST_F(NetworkSetTest, RefusesAnEditedFileByItsContentHash) {
  SaveEnsembleFile(Path("e.json"), {"a.json", "b.json"});
  json j = json::parse(std::ifstream(Path("e.json")));
  j["members"][1]["file"] = "a.json";  // Not re-hashed.
  std::ofstream(Path("e.json")) << j.dump(1);
  EXPECT_NE(ErrorOf(Path("e.json")).find("e.json: content_hash"), std::string::npos);
}

TEST_F(NetworkSetTest, RefusesAnotherCombinationRule) {
  const std::string e = ErrorOf(Ensemble([](json& j) { j["combine"] = "mean"; }));
  EXPECT_NE(e.find("combine = \"mean\": expected \"geometric_mean\""), std::string::npos) << e;
}

TEST_F(NetworkSetTest, RefusesNoMemberAndMoreThanFour) {
  EXPECT_NE(ErrorOf(Ensemble([](json& j) { j["members"] = json::array(); }))
                .find("members = 0 members: expected 1 to 4 members"),
            std::string::npos);
  const std::string e = ErrorOf(Ensemble([](json& j) {
    for (int k = 0; k < 3; ++k) j["members"].push_back(j["members"][0]);
  }));
  EXPECT_NE(e.find("members = 5 members"), std::string::npos) << e;
}

TEST_F(NetworkSetTest, RefusesAMissingMemberNamingItsIndexAndFile) {
  const std::string e = ErrorOf(Ensemble([](json& j) { j["members"][1]["file"] = "c.json"; }));
  EXPECT_NE(e.find("members[1]: weights file = " + Path("c.json") + ": expected a readable file"),
            std::string::npos)
      << e;
}

TEST_F(NetworkSetTest, RefusesAMemberThatChangedAfterItWasPinned) {
  const std::string file = Ensemble([](json&) {});
  SaveNetFile(Path("b.json"), Member(3));
  const std::string e = ErrorOf(file);
  EXPECT_NE(e.find("members[1].content_hash"), std::string::npos) << e;
  EXPECT_NE(e.find("write the ensemble again"), std::string::npos) << e;
}

TEST_F(NetworkSetTest, RefusesMembersTrainedForDifferentModels) {
  NetFile other = Member(2);
  other.trained_for.controller.min_spacing_m = 6.0;
  SaveNetFile(Path("b.json"), other);
  std::string e;
  try {
    SaveEnsembleFile(Path("e.json"), {"a.json", "b.json"});
  } catch (const ConfigError& error) {
    e = error.what();
  }
  EXPECT_NE(e.find("members[1].trained_for.controller.min_spacing_m = 6"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(Path("e.json")));  // Nothing written.
}

TEST_F(NetworkSetTest, RefusesAnEnsembleAsAMember) {
  SaveEnsembleFile(Path("inner.json"), {"a.json"});
  const std::string e = ErrorOf(Ensemble([](json& j) { j["members"][0]["file"] = "inner.json"; }));
  EXPECT_NE(e.find("members[0]: " + Path("inner.json") + ": format"), std::string::npos) << e;
}

TEST_F(NetworkSetTest, RefusesAnUnknownKey) {
  const std::string e = ErrorOf(Ensemble([](json& j) { j["members"][0]["weight"] = 2; }));
  EXPECT_NE(e.find("members[0].weight"), std::string::npos) << e;
}

TEST_F(NetworkSetTest, ReadsMembersRelativeToItsFolderInOrder) {
  SaveEnsembleFile(Path("e.json"), {"a.json", Path("b.json")});  // Relative and absolute.
  const NetworkSet set = LoadNetworkSet(Path("e.json"));
  EXPECT_TRUE(set.ensemble);
  ASSERT_EQ(set.members.size(), 2u);
  EXPECT_EQ(set.member_files[0], Path("a.json"));
  EXPECT_EQ(set.members[0].content_hash, LoadNetFile(Path("a.json")).content_hash);
  EXPECT_EQ(set.members[1].content_hash, LoadNetFile(Path("b.json")).content_hash);
  EXPECT_EQ(set.Ensemble().size(), 2u);
}

TEST_F(NetworkSetTest, ANetworkFileIsASetOfOne) {
  const NetworkSet set = LoadNetworkSet(Path("a.json"));
  EXPECT_FALSE(set.ensemble);
  ASSERT_EQ(set.members.size(), 1u);
  EXPECT_EQ(set.content_hash, set.members[0].content_hash);
}

}  // namespace
}  // namespace mergemu::config
