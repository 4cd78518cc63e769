// Seed lists, policy lists and shards of a batch.
#include "mergemu/batch/plan.hpp"

#include <algorithm>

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
