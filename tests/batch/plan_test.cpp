// Seed lists, policy lists and shards of a batch.
#include "mergemu/batch/plan.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace mergemu::batch {
namespace {

TEST(ParseSeeds, RejectsMalformedDescendingAndRepeatedSeeds) {
  std::string message;
  for (const char* bad : {"", "a", "3-1", "1,1", "2,1", "1-", "-3", "1,,2", "1-3,3"}) {
    EXPECT_FALSE(ParseSeeds(bad, &message)) << bad;
    EXPECT_NE(message.find("--seeds = "), std::string::npos) << message;
  }
}

TEST(ParseSeeds, RangesAndSingles) {
  std::string message;
  const auto seeds = ParseSeeds("1-3,5,10-11", &message);
  ASSERT_TRUE(seeds) << message;
  EXPECT_EQ(*seeds, (std::vector<std::uint64_t>{1, 2, 3, 5, 10, 11}));
}

TEST(ParsePolicies, RejectsUnknownBadGainAndDuplicates) {
  std::string message;
  for (const char* bad : {"", "best", "fixed", "fixed:", "fixed:-1", "fixed:x", "learned_raw",
                          "learned-raw:0.5", "learned,learned"})
    EXPECT_FALSE(ParsePolicies(bad, &message)) << bad;
  EXPECT_NE(message.find("given twice"), std::string::npos) << message;
  EXPECT_FALSE(ParsePolicies("fixed:0.5,raw", &message));
  EXPECT_NE(message.find("expected fixed:M, learned, learned-raw or optimal"), std::string::npos)
      << message;
}

TEST(ParsePenetrations, RejectsSharesOutsideZeroOneRepeatsAndText) {
  std::string message;
  for (const char* bad : {"", "1.5", "-0.1", "0.5,", "a", "0.5,0.5", "nan", "0.5x", ",1"}) {
    EXPECT_FALSE(ParsePenetrations(bad, &message)) << bad;
    EXPECT_EQ(message.rfind("--penetrations = ", 0), 0u) << message;
  }
  EXPECT_FALSE(ParsePenetrations("0.25,1.5", &message));
  EXPECT_EQ(message, "--penetrations = 0.25,1.5: '1.5' expected a share in [0, 1]");
  const auto shares = ParsePenetrations("0.25,0.5,1,0", &message);
  ASSERT_TRUE(shares) << message;
  EXPECT_EQ(*shares, (std::vector<double>{0.25, 0.5, 1.0, 0.0}));
}

TEST(ParsePolicies, APolicyAtAPenetration) {
  std::string message;
  const auto p = ParsePolicies("fixed:0.5@0.25,learned@1", &message);
  ASSERT_TRUE(p) << message;
  EXPECT_EQ((*p)[0].kind, "fixed");
  EXPECT_DOUBLE_EQ(*(*p)[0].fixed_mu, 0.5);
  EXPECT_DOUBLE_EQ(*(*p)[0].penetration, 0.25);
  EXPECT_EQ((*p)[0].policy_label(), "fixed:0.5");
  EXPECT_EQ((*p)[0].dir_name(), "fixed-0.5@0.25");
  EXPECT_DOUBLE_EQ(*(*p)[1].penetration, 1.0);
  EXPECT_FALSE(ParsePolicies("learned", &message)->front().penetration);
  for (const char* bad :
       {"learned@", "learned@1.5", "learned@x", "fixed:0.5@-1", "optimal@0.5@1"}) {
    EXPECT_FALSE(ParsePolicies(bad, &message)) << bad;
  }
}

TEST(AtPenetrations, EveryPolicyAtEveryShareComparedWithinItsShare) {
  std::string message;
  const auto base = ParsePolicies("fixed:0.5,learned", &message);
  ASSERT_TRUE(base) << message;
  const auto p = AtPenetrations(*base, {0.25, 0.5, 1.0}, &message);
  ASSERT_TRUE(p) << message;
  std::vector<std::string> labels;
  for (const PolicySpec& s : *p) labels.push_back(s.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"fixed:0.5@0.25", "learned@0.25", "fixed:0.5@0.5",
                                              "learned@0.5", "fixed:0.5@1", "learned@1"}));
  EXPECT_DOUBLE_EQ(*(*p)[3].penetration, 0.5);
  EXPECT_EQ((*p)[3].policy_label(), "learned");
  // The labels read back as the same specs (mergemu report parses comparison.json's).
  std::string joined;
  for (const std::string& l : labels) joined += (joined.empty() ? "" : ",") + l;
  const auto again = ParsePolicies(joined, &message);
  ASSERT_TRUE(again) << message;
  EXPECT_EQ((*again)[5].penetration, (*p)[5].penetration);
  // learned at P against fixed:0.5 at the same P.
  EXPECT_EQ(BaselineIndices(*p), (std::vector<std::size_t>{0, 0, 2, 2, 4, 4}));
  EXPECT_EQ(BaselineIndices(*base), (std::vector<std::size_t>{0, 0}));
  // A policy that names its own penetration cannot be swept as well.
  EXPECT_FALSE(AtPenetrations(*ParsePolicies("learned@0.5", &message), {1.0}, &message));
  EXPECT_NE(message.find("already names its penetration"), std::string::npos) << message;
}

TEST(ParsePolicies, FixedLearnedOptimal) {
  std::string message;
  const auto p = ParsePolicies("fixed:0.5,learned,optimal", &message);
  ASSERT_TRUE(p) << message;
  ASSERT_EQ(p->size(), 3u);
  EXPECT_EQ((*p)[0].kind, "fixed");
  EXPECT_DOUBLE_EQ(*(*p)[0].fixed_mu, 0.5);
  EXPECT_EQ((*p)[0].dir_name(), "fixed-0.5");
  EXPECT_EQ((*p)[1].kind, "learned");
  EXPECT_FALSE((*p)[1].fixed_mu);
  EXPECT_EQ((*p)[2].label, "optimal");
}

TEST(ParsePolicies, LearnedRawBesideLearned) {
  std::string message;
  const auto p = ParsePolicies("fixed:0.1,learned-raw,learned", &message);
  ASSERT_TRUE(p) << message;
  ASSERT_EQ(p->size(), 3u);
  EXPECT_EQ((*p)[1].kind, "learned-raw");
  EXPECT_EQ((*p)[1].label, "learned-raw");
  EXPECT_FALSE((*p)[1].fixed_mu);
  EXPECT_EQ((*p)[1].dir_name(), "learned-raw");
  EXPECT_EQ((*p)[2].kind, "learned");
}

TEST(ParseShard, RejectsOutOfRange) {
  std::string message;
  for (const char* bad : {"0/2", "3/2", "1/0", "x", "1/", "/2", "1-2"}) {
    EXPECT_FALSE(ParseShard(bad, &message)) << bad;
    EXPECT_NE(message.find("--shard = "), std::string::npos) << message;
  }
  const auto s = ParseShard("2/3", &message);
  ASSERT_TRUE(s) << message;
  EXPECT_EQ(s->index, 2u);
  EXPECT_EQ(s->count, 3u);
}

TEST(ShardSlice, ShardsPartitionThePairsEvenly) {
  const std::vector<std::uint64_t> seeds = {1, 2, 3, 4, 5, 6, 7};
  constexpr std::size_t kPolicies = 3;
  const std::vector<RunKey> all = ShardSlice(seeds, kPolicies, {1, 1});
  ASSERT_EQ(all.size(), seeds.size() * kPolicies);
  for (std::size_t count : {2u, 4u, 5u}) {
    std::vector<RunKey> joined;
    for (std::size_t i = 1; i <= count; ++i) {
      const std::vector<RunKey> slice = ShardSlice(seeds, kPolicies, {i, count});
      EXPECT_LE(slice.size(), all.size() / count + 1);
      EXPECT_GE(slice.size(), all.size() / count);
      joined.insert(joined.end(), slice.begin(), slice.end());
    }
    ASSERT_EQ(joined.size(), all.size());
    for (const RunKey& k : all)
      EXPECT_EQ(std::count(joined.begin(), joined.end(), k), 1) << k.seed << " " << k.policy;
  }
  // Deterministic: the same slice each time.
  EXPECT_EQ(ShardSlice(seeds, kPolicies, {2, 4}), ShardSlice(seeds, kPolicies, {2, 4}));
}

}  // namespace
}  // namespace mergemu::batch
