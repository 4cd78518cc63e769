// The policy POST /policy switches: what it refuses, what it records, and that the assignment
// follows the policy in use.
#include "mergemu/runtime/switchable_policy.hpp"

#include <memory>
#include <stdexcept>

#include <gtest/gtest.h>

namespace mergemu::runtime {
namespace {

using coordinator::GainPolicyKind;

constexpr double kTolerance = 1e-12;
constexpr double kMuMin = 0.05;
constexpr double kMuMax = 2.0;

// Gives every zone vehicle `mu`, recognisably.
class ConstantPolicy final : public coordinator::GainPolicy {
 public:
  ConstantPolicy(double mu, const char* name) : mu_(mu), name_(name) {}
  [[nodiscard]] coordinator::GainDecision Assign(const model::PlatoonState& zone) const override {
    coordinator::GainDecision d;
    d.status = coordinator::GainStatus::kAssigned;
    d.mu = Eigen::VectorXd::Constant(zone.position_m.size(), mu_);
    return d;
  }
  [[nodiscard]] const char* Name() const override { return name_; }

 private:
  double mu_;
  const char* name_;
};

constexpr double kLearnedMu = 1.25;
constexpr double kOptimalMu = 0.75;

model::PlatoonState Zone() {
  model::PlatoonState s;
  s.position_m = Eigen::Vector3d(40.0, 10.0, -20.0);
  s.speed_mps = Eigen::Vector3d(30.0, 29.0, 31.0);
  return s;
}

SwitchableGainPolicy Make(GainPolicyKind initial, bool with_network) {
  return SwitchableGainPolicy(
      initial, 0.5, kMuMin, kMuMax,
      with_network ? std::make_unique<ConstantPolicy>(kLearnedMu, "learned") : nullptr,
      "no weights named", std::make_unique<ConstantPolicy>(kOptimalMu, "optimal"));
}

double FirstMu(const SwitchableGainPolicy& p) {
  const coordinator::GainDecision d = p.Assign(Zone());
  EXPECT_EQ(d.mu.size(), 3);
  return d.mu(0);
}

TEST(SwitchableGainPolicy, CannotStartOnWhatItCannotOffer) {
  EXPECT_THROW((void)Make(GainPolicyKind::kLearned, false), std::invalid_argument);
  EXPECT_THROW((void)SwitchableGainPolicy(GainPolicyKind::kFixed, 5.0, kMuMin, kMuMax, nullptr, "",
                                          std::make_unique<ConstantPolicy>(1.0, "optimal")),
               std::invalid_argument);
  EXPECT_THROW(
      (void)SwitchableGainPolicy(GainPolicyKind::kFixed, 0.5, kMuMin, kMuMax, nullptr, "", nullptr),
      std::invalid_argument);
}

TEST(SwitchableGainPolicy, RefusesTheLearnedPolicyWithoutANetworkAndKeepsItsPolicy) {
  SwitchableGainPolicy p = Make(GainPolicyKind::kFixed, false);
  const SwitchResult r = p.Switch(GainPolicyKind::kLearned, 0.0, 12.0);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("no weights named"), std::string::npos) << r.message;
  EXPECT_EQ(p.learned_unavailable(), "no weights named");
  EXPECT_EQ(p.label(), "fixed:0.5");
  EXPECT_TRUE(p.switches().empty());
  EXPECT_NEAR(FirstMu(p), 0.5, kTolerance);
}

TEST(SwitchableGainPolicy, RefusesAFixedGainOutsideTheRange) {
  SwitchableGainPolicy p = Make(GainPolicyKind::kOptimal, true);
  for (double mu : {0.0, kMuMin / 2, kMuMax * 1.5, std::nan("")}) {
    const SwitchResult r = p.Switch(GainPolicyKind::kFixed, mu, 1.0);
    EXPECT_FALSE(r.ok) << mu;
    EXPECT_EQ(r.message.rfind("mu = ", 0), 0u) << r.message;
  }
  EXPECT_EQ(p.label(), "optimal");
  EXPECT_TRUE(p.switches().empty());
}

TEST(SwitchableGainPolicy, AssignsWithThePolicyInUseAndRecordsEverySwitch) {
  SwitchableGainPolicy p = Make(GainPolicyKind::kFixed, true);
  EXPECT_STREQ(p.Name(), "fixed");
  EXPECT_NEAR(FirstMu(p), 0.5, kTolerance);

  ASSERT_TRUE(p.Switch(GainPolicyKind::kLearned, 0.0, 10.0).ok);
  EXPECT_STREQ(p.Name(), "learned");
  EXPECT_NEAR(FirstMu(p), kLearnedMu, kTolerance);

  ASSERT_TRUE(p.Switch(GainPolicyKind::kFixed, 0.9, 20.0).ok);
  EXPECT_EQ(p.label(), "fixed:0.9");
  EXPECT_NEAR(FirstMu(p), 0.9, kTolerance);

  // The same policy again is no switch; another fixed gain is one.
  ASSERT_TRUE(p.Switch(GainPolicyKind::kFixed, 0.9, 25.0).ok);
  ASSERT_TRUE(p.Switch(GainPolicyKind::kFixed, kMuMax, 30.0).ok);
  ASSERT_TRUE(p.Switch(GainPolicyKind::kOptimal, 0.0, 40.0).ok);
  EXPECT_NEAR(FirstMu(p), kOptimalMu, kTolerance);

  const std::vector<PolicySwitch>& s = p.switches();
  ASSERT_EQ(s.size(), 4u);
  const struct {
    double time_s;
    const char* from;
    const char* to;
  } expected[] = {{10.0, "fixed:0.5", "learned"},
                  {20.0, "learned", "fixed:0.9"},
                  {30.0, "fixed:0.9", "fixed:2"},
                  {40.0, "fixed:2", "optimal"}};
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(s[i].time_s, expected[i].time_s, kTolerance) << i;
    EXPECT_EQ(s[i].from, expected[i].from) << i;
    EXPECT_EQ(s[i].to, expected[i].to) << i;
  }
}

}  // namespace
}  // namespace mergemu::runtime

namespace mergemu::runtime {
namespace {

constexpr double kRawMu = 1.75;

TEST(SwitchableGainPolicy, LearnedRawIsTheUncertifiedNetworkAndIsRefusedWithoutIt) {
  SwitchableGainPolicy without = Make(GainPolicyKind::kFixed, true);
  const SwitchResult refused = without.Switch(GainPolicyKind::kLearnedRaw, 0.0, 3.0);
  EXPECT_FALSE(refused.ok);
  EXPECT_NE(refused.message.find("learned-raw"), std::string::npos) << refused.message;
  EXPECT_EQ(without.label(), "fixed:0.5");
  SwitchableGainPolicy p(GainPolicyKind::kLearnedRaw, 0.5, kMuMin, kMuMax,
                         std::make_unique<ConstantPolicy>(kLearnedMu, "learned"), "",
                         std::make_unique<ConstantPolicy>(kOptimalMu, "optimal"),
                         std::make_unique<ConstantPolicy>(kRawMu, "learned"));
  EXPECT_EQ(p.label(), "learned-raw");
  EXPECT_STREQ(p.Name(), "learned-raw");
  EXPECT_NEAR(FirstMu(p), kRawMu, kTolerance);
  ASSERT_TRUE(p.Switch(GainPolicyKind::kLearned, 0.0, 4.0).ok);
  EXPECT_STREQ(p.Name(), "learned");
  EXPECT_NEAR(FirstMu(p), kLearnedMu, kTolerance);
  ASSERT_EQ(p.switches().size(), 1u);
  EXPECT_EQ(p.switches()[0].from, "learned-raw");
  EXPECT_EQ(p.switches()[0].to, "learned");
}

}  // namespace
}  // namespace mergemu::runtime
