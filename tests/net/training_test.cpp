#include "mergemu/net/training.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "mergemu/model/sampling.hpp"

namespace mergemu::net {
namespace {

Architecture Small() {
  Architecture a;
  a.branch_widths = {5, 4};
  a.merge_widths = {6, 3};
  return a;
}

Eigen::MatrixXd RandomInputs(int count, std::uint64_t seed) {
  model::SplitMix64 rng(seed);
  Eigen::MatrixXd x(kInputs, count);
  for (int c = 0; c < count; ++c) {
    for (int r = 0; r < kInputs; ++r) x(r, c) = rng.Uniform(-1.5, 1.5);
  }
  return x;
}

TEST(TrainingOptions, RejectsBadValues) {
  std::string message;
  TrainingOptions o;
  o.learning_rate = 0.0;
  ASSERT_TRUE(o.Validate().has_value());
  message = o.Validate()->Message();
  EXPECT_NE(message.find("learning_rate"), std::string::npos);
  o = TrainingOptions{};
  o.validation_fraction = 0.2;
  ASSERT_TRUE(o.Validate().has_value());
  message = o.Validate()->Message();
  EXPECT_NE(message.find("validation_fraction"), std::string::npos);
  EXPECT_FALSE(TrainingOptions{}.Validate().has_value()) << TrainingOptions{}.Validate()->Message();
}

TEST(SplitIndices, PartitionsTheSetInTheSeedsProportions) {
  TrainingOptions o;
  const Split s = SplitIndices(5000, o);
  EXPECT_EQ(s.train.size(), 4250u);
  EXPECT_EQ(s.validation.size(), 375u);
  EXPECT_EQ(s.test.size(), 375u);
  std::set<int> all(s.train.begin(), s.train.end());
  all.insert(s.validation.begin(), s.validation.end());
  all.insert(s.test.begin(), s.test.end());
  EXPECT_EQ(all.size(), 5000u);
  EXPECT_EQ(*all.begin(), 0);
  EXPECT_EQ(*all.rbegin(), 4999);
  EXPECT_EQ(SplitIndices(5000, o).test, s.test);
  o.seed = 2;
  EXPECT_NE(SplitIndices(5000, o).test, s.test);
}

TEST(FitNormalisation, StandardisesAndLeavesConstantFeaturesAlone) {
  Eigen::MatrixXd x = RandomInputs(400, 3);
  x.row(7).setZero();  // The leader's relative position.
  std::vector<int> rows(400);
  for (int i = 0; i < 400; ++i) rows[i] = i;
  const Normalisation n = FitNormalisation(x, rows, 0.05, 2.0);
  EXPECT_EQ(n.input_scale(7), 1.0);
  EXPECT_EQ(n.input_mean(7), 0.0);
  const Eigen::MatrixXd z = (x.colwise() - n.input_mean).array().colwise() / n.input_scale.array();
  for (int r = 0; r < kInputs; ++r) {
    if (r == 7) continue;
    EXPECT_NEAR(z.row(r).mean(), 0.0, 1e-12);
    EXPECT_NEAR(z.row(r).squaredNorm() / 400.0, 1.0, 1e-12);
  }
}

TEST(LossAndGradient, MatchesFiniteDifferencesForEveryParameter) {
  constexpr double kStep = 1e-6;
  constexpr double kTolerance = 1e-7;
  MuNetworkWeights w = ShapedWeights(Small());
  InitialiseWeights(w, 11);
  model::SplitMix64 rng(12);
  for (auto* stack : {&w.speed_branch, &w.position_branch, &w.merge}) {
    for (DenseLayer& l : *stack) {
      for (Eigen::Index i = 0; i < l.bias.size(); ++i) l.bias(i) = rng.Uniform(-0.2, 0.2);
    }
  }
  const Eigen::MatrixXd x = RandomInputs(9, 13);
  Eigen::VectorXd t(9);
  for (int i = 0; i < 9; ++i) t(i) = rng.Uniform(0.0, 1.0);
  MuNetworkWeights g;
  static_cast<void>(LossAndGradient(w, x, t, &g));
  int checked = 0;
  auto check = [&](auto& param, const auto& grad, const std::string& name) {
    for (Eigen::Index i = 0; i < param.size(); ++i) {
      const double saved = param(i);
      param(i) = saved + kStep;
      const double up = LossAndGradient(w, x, t);
      param(i) = saved - kStep;
      const double down = LossAndGradient(w, x, t);
      param(i) = saved;
      EXPECT_NEAR(grad(i), (up - down) / (2.0 * kStep), kTolerance) << name << " " << i;
      ++checked;
    }
  };
  auto stack = [&](std::vector<DenseLayer>& layers, const std::vector<DenseLayer>& grads,
                   const std::string& name) {
    for (std::size_t l = 0; l < layers.size(); ++l) {
      check(layers[l].weight, grads[l].weight, name + "[" + std::to_string(l) + "].weight");
      check(layers[l].bias, grads[l].bias, name + "[" + std::to_string(l) + "].bias");
    }
  };
  stack(w.speed_branch, g.speed_branch, "speed_branch");
  stack(w.position_branch, g.position_branch, "position_branch");
  stack(w.merge, g.merge, "merge");
  EXPECT_GT(checked, 100);
}

// A smooth map of the inputs onto [0, 1], which a small network can learn.
Eigen::VectorXd Target(const Eigen::MatrixXd& x) {
  Eigen::VectorXd y(x.cols());
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    y(c) = 0.5 + 0.3 * std::tanh(0.5 * x(0, c) - 0.4 * x(9, c) + 0.2 * x(3, c) * x(11, c));
  }
  return y;
}

TEST(Train, LearnsASmoothMapAndKeepsTheBestValidationEpoch) {
  const Eigen::MatrixXd x = RandomInputs(600, 21);
  const double mu_min = 0.05, mu_max = 2.0;
  const Eigen::VectorXd mu = (mu_min + (mu_max - mu_min) * Target(x).array()).matrix();
  TrainingOptions o;
  o.epochs = 60;
  o.learning_rate = 3e-3;
  const TrainingResult r = Train(Small(), ZoneRule{}, x, mu, mu_min, mu_max, o);
  ASSERT_EQ(r.curve.size(), 60u);
  double best = r.curve[0].validation_mse;
  int best_epoch = 1;
  for (const EpochRecord& e : r.curve) {
    if (e.validation_mse < best) {
      best = e.validation_mse;
      best_epoch = e.epoch;
    }
  }
  EXPECT_EQ(r.best_epoch, best_epoch);
  EXPECT_EQ(r.best_validation_mse, best);
  // The targets' variance (normalised units) is about 0.3^2 / 2; learning cuts it well down.
  const Eigen::VectorXd y = Target(x);
  const double variance = (y.array() - y.mean()).square().mean();
  EXPECT_LT(r.curve.back().train_mse, 0.3 * variance);
  EXPECT_LT(r.test_mse, 0.5 * variance);
  // The kept weights give the recorded validation figure.
  Eigen::MatrixXd z(kInputs, static_cast<Eigen::Index>(r.split.validation.size()));
  Eigen::VectorXd t(z.cols());
  for (std::size_t i = 0; i < r.split.validation.size(); ++i) {
    const int c = r.split.validation[i];
    z.col(i) = (x.col(c) - r.best.normalisation.input_mean)
                   .cwiseQuotient(r.best.normalisation.input_scale);
    t(i) = y(c);
  }
  EXPECT_NEAR(LossAndGradient(r.best, z, t), r.best_validation_mse, 1e-12);
}

TEST(Train, IsDeterministicForASeed) {
  const Eigen::MatrixXd x = RandomInputs(200, 31);
  const Eigen::VectorXd mu = (0.05 + 1.95 * Target(x).array()).matrix();
  TrainingOptions o;
  o.epochs = 5;
  const TrainingResult a = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
  const TrainingResult b = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
  EXPECT_EQ(a.best.merge[0].weight, b.best.merge[0].weight);
  EXPECT_EQ(a.test_mse, b.test_mse);
  o.seed = 2;
  const TrainingResult c = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
  EXPECT_NE(a.best.merge[0].weight, c.best.merge[0].weight);
}

TEST(TrainingOptions, RejectsBadRegularisers) {
  TrainingOptions o;
  o.weight_decay = -1e-3;
  ASSERT_TRUE(o.Validate().has_value());
  EXPECT_EQ(o.Validate()->field, "weight_decay");
  o = TrainingOptions{};
  o.patience_epochs = -1;
  ASSERT_TRUE(o.Validate().has_value());
  EXPECT_EQ(o.Validate()->field, "patience_epochs");
}

TEST(TrainingOptions, RejectsAnOvershootWeightOutsideItsRange) {
  for (const double w : {0.0, -1.0, 1e-4, 2e3, std::nan("")}) {
    TrainingOptions o;
    o.overshoot_weight = w;
    ASSERT_TRUE(o.Validate().has_value()) << w;
    EXPECT_EQ(o.Validate()->field, "overshoot_weight");
  }
}

// A network whose weights are all zero outputs its last bias b for every input, so the loss and
// its gradient on b have closed forms: mean of w_i e_i^2 and 2 mean of w_i e_i, e_i = b - t_i,
// w_i = overshoot_weight where e_i > 0 and 1 elsewhere.
TEST(LossAndGradient, WeighsAnOvershootByTheOvershootWeight) {
  constexpr double kTolerance = 1e-12;  // Round-off of a few sums.
  MuNetworkWeights w = ShapedWeights(Small());
  const double b = 0.4;
  w.merge.back().bias(0) = b;
  const Eigen::MatrixXd z = RandomInputs(2, 71);
  const Eigen::VectorXd t = (Eigen::VectorXd(2) << b - 0.2, b + 0.1).finished();
  for (const double weight : {1.0, 3.0, 0.5}) {
    MuNetworkWeights g;
    const double loss = LossAndGradient(w, z, t, &g, weight);
    EXPECT_NEAR(loss, (weight * 0.04 + 0.01) / 2.0, kTolerance) << weight;
    EXPECT_NEAR(g.merge.back().bias(0), weight * 0.2 - 0.1, kTolerance) << weight;
  }
  EXPECT_NEAR(LossAndGradient(w, z, t), LossAndGradient(w, z, t, nullptr, 1.0), kTolerance);
}

// Mean of a network's outputs over normalised inputs z, from two losses: with every target at c,
// the loss is mean (y - c)^2, so loss(0) - loss(1) = 2 mean(y) - 1.
double MeanOutput(const MuNetworkWeights& w, const Eigen::MatrixXd& z) {
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(z.cols());
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(z.cols());
  return (LossAndGradient(w, z, zeros) - LossAndGradient(w, z, ones) + 1.0) / 2.0;
}

// One input repeated, with targets 0 or 1 (encoded) at even odds: the network can only output a
// constant, and the squared loss is least at the targets' mean p, the loss weighted by W above
// the target at their expectile p / (p + (1 - p) W). The kept epoch is the validation split's
// best, whose share of 1s differs from p by about 0.017 (900 samples): 0.0125 in the expectile.
TEST(Train, AnOvershootWeightFitsTheExpectileOfTheTargets) {
  constexpr double kTolerance = 0.04;  // Three standard deviations of that sampling error.
  const Eigen::MatrixXd x = RandomInputs(1, 81).replicate(1, 12000);
  model::SplitMix64 rng(82);
  Eigen::VectorXd mu(x.cols());
  for (Eigen::Index c = 0; c < mu.size(); ++c) mu(c) = rng.Uniform(0.0, 1.0) < 0.5 ? 0.05 : 2.0;
  TrainingOptions o;
  o.epochs = 10;
  o.learning_rate = 3e-3;
  const double p = (mu.array() > 1.0).cast<double>().mean();
  for (const double weight : {1.0, 3.0}) {
    o.overshoot_weight = weight;
    const TrainingResult r = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
    const Eigen::MatrixXd z = (x.colwise() - r.best.normalisation.input_mean).array().colwise() /
                              r.best.normalisation.input_scale.array();
    EXPECT_NEAR(MeanOutput(r.best, z), p / (p + (1.0 - p) * weight), kTolerance) << weight;
  }
}

// Early stopping ends the run patience_epochs after the best validation epoch; without it every
// epoch runs.
TEST(Train, StopsPatienceEpochsAfterTheBestValidationEpoch) {
  const Eigen::MatrixXd x = RandomInputs(200, 41);
  const Eigen::VectorXd mu = (0.05 + 1.95 * Target(x).array()).matrix();
  TrainingOptions o;
  o.epochs = 300;
  o.learning_rate = 3e-2;  // Fast and noisy: the validation minimum comes early.
  o.patience_epochs = 5;
  const TrainingResult r = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
  ASSERT_LT(r.curve.size(), 300u);
  EXPECT_EQ(static_cast<int>(r.curve.size()), r.best_epoch + o.patience_epochs);
}

// Decoupled decay pulls the weight matrices towards 0 (and leaves the biases to the loss).
TEST(Train, WeightDecayShrinksTheWeights) {
  const Eigen::MatrixXd x = RandomInputs(200, 51);
  const Eigen::VectorXd mu = (0.05 + 1.95 * Target(x).array()).matrix();
  TrainingOptions o;
  o.epochs = 20;
  const TrainingResult plain = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
  o.weight_decay = 0.5;
  const TrainingResult decayed = Train(Small(), ZoneRule{}, x, mu, 0.05, 2.0, o);
  EXPECT_LT(decayed.best.speed_branch[0].weight.norm(), plain.best.speed_branch[0].weight.norm());
}

// With the log target and log spacings the same data is learned, and the kept weights carry the
// encodings so that PredictMu decodes on the scale it was trained on.
TEST(Train, LearnsThroughTheLogEncodings) {
  // Zones as ZoneInput gives them: positions from the leader down, gaps of 6 to 40 m.
  Eigen::MatrixXd x = RandomInputs(400, 61);
  model::SplitMix64 rng(62);
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    x(kZoneVehicles, c) = 0.0;
    for (int i = 1; i < kZoneVehicles; ++i) {
      x(kZoneVehicles + i, c) = x(kZoneVehicles + i - 1, c) - rng.Uniform(6.0, 40.0);
    }
  }
  Eigen::VectorXd y(x.cols());  // A smooth map of speeds and one gap onto [0, 1].
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    const double gap = x(kZoneVehicles + 1, c) - x(kZoneVehicles + 2, c);
    y(c) = 0.5 + 0.3 * std::tanh(0.5 * x(0, c) - 0.05 * (gap - 23.0));
  }
  const Eigen::VectorXd mu = y.unaryExpr([](double v) { return 0.05 * std::pow(40.0, v); });
  Architecture a = Small();
  a.position_input = PositionInput::kLogSpacing;
  a.gain_target = GainTarget::kLog;
  TrainingOptions o;
  o.epochs = 60;
  o.learning_rate = 3e-3;
  const TrainingResult r = Train(a, ZoneRule{}, x, mu, 0.05, 2.0, o);
  EXPECT_EQ(r.best.architecture.gain_target, GainTarget::kLog);
  const double variance = (y.array() - y.mean()).square().mean();
  EXPECT_LT(r.test_mse, 0.5 * variance);  // y is the encoded target: mu = 0.05 * 40^y.
}

}  // namespace
}  // namespace mergemu::net
