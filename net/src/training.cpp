#include "mergemu/net/training.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <type_traits>

#include "mergemu/model/sampling.hpp"

namespace mergemu::net {
namespace {

// Activations of one stack on a batch, kept for backpropagation: activations[0] is the input,
// activations[l + 1] the output of layer l.
struct StackPass {
  std::vector<Eigen::MatrixXd> activations;
};

StackPass Forward(const std::vector<DenseLayer>& layers, const Eigen::MatrixXd& input,
                  bool linear_last) {
  StackPass pass;
  pass.activations.push_back(input);
  for (std::size_t l = 0; l < layers.size(); ++l) {
    Eigen::MatrixXd z = layers[l].weight * pass.activations.back();
    z.colwise() += layers[l].bias;
    if (!(linear_last && l + 1 == layers.size())) z = z.cwiseMax(0.0);
    pass.activations.push_back(std::move(z));
  }
  return pass;
}

// Given dLoss/d(stack output), accumulates the layer gradients and returns dLoss/d(input).
// For a ReLU layer, d(output)/d(pre-activation) is 1 where the output is > 0, else 0.
Eigen::MatrixXd Backward(const std::vector<DenseLayer>& layers, const StackPass& pass,
                         Eigen::MatrixXd d_out, bool linear_last,
                         std::vector<DenseLayer>& gradient) {
  for (std::size_t l = layers.size(); l-- > 0;) {
    const Eigen::MatrixXd& out = pass.activations[l + 1];
    if (!(linear_last && l + 1 == layers.size())) {
      d_out = d_out.cwiseProduct((out.array() > 0.0).cast<double>().matrix());
    }
    gradient[l].weight = d_out * pass.activations[l].transpose();
    gradient[l].bias = d_out.rowwise().sum();
    d_out = layers[l].weight.transpose() * d_out;
  }
  return d_out;
}

// Applies fn(parameter, gradient, first moment, second moment) to every weight matrix and bias
// vector of the four parallel weight sets.
template <typename Fn>
void ForEachParameter(MuNetworkWeights& w, const MuNetworkWeights& g, MuNetworkWeights& m,
                      MuNetworkWeights& v, Fn fn) {
  auto stacks = [&](auto member) {
    auto& ws = w.*member;
    const auto& gs = g.*member;
    auto& ms = m.*member;
    auto& vs = v.*member;
    for (std::size_t l = 0; l < ws.size(); ++l) {
      fn(ws[l].weight, gs[l].weight, ms[l].weight, vs[l].weight);
      fn(ws[l].bias, gs[l].bias, ms[l].bias, vs[l].bias);
    }
  };
  stacks(&MuNetworkWeights::speed_branch);
  stacks(&MuNetworkWeights::position_branch);
  stacks(&MuNetworkWeights::merge);
}

Eigen::MatrixXd Columns(const Eigen::MatrixXd& m, const std::vector<int>& columns) {
  Eigen::MatrixXd out(m.rows(), static_cast<Eigen::Index>(columns.size()));
  for (std::size_t c = 0; c < columns.size(); ++c) out.col(c) = m.col(columns[c]);
  return out;
}

Eigen::VectorXd Elements(const Eigen::VectorXd& v, const std::vector<int>& indices) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(indices.size()));
  for (std::size_t i = 0; i < indices.size(); ++i) out(i) = v(indices[i]);
  return out;
}

// Fisher-Yates with the project's generator, so shuffles do not depend on the standard library.
void Shuffle(std::vector<int>& v, model::SplitMix64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    const auto j = static_cast<std::size_t>(rng.Next() % i);
    std::swap(v[i - 1], v[j]);
  }
}

}  // namespace

std::optional<common::FieldError> TrainingOptions::Validate() const {
  if (epochs < 1 || epochs > 1000000) {
    return common::Invalid("epochs", epochs, "an integer in [1, 1000000]");
  }
  if (!std::isfinite(learning_rate) || learning_rate <= 0.0) {
    return common::Invalid("learning_rate", learning_rate, "a finite value > 0");
  }
  if (batch_size < 1 || batch_size > 1000000) {
    return common::Invalid("batch_size", batch_size, "an integer in [1, 1000000]");
  }
  if (!(adam_beta1 >= 0.0 && adam_beta1 < 1.0)) {
    return common::Invalid("adam_beta1", adam_beta1, "a value in [0, 1)");
  }
  if (!(adam_beta2 >= 0.0 && adam_beta2 < 1.0)) {
    return common::Invalid("adam_beta2", adam_beta2, "a value in [0, 1)");
  }
  if (!std::isfinite(adam_epsilon) || adam_epsilon <= 0.0) {
    return common::Invalid("adam_epsilon", adam_epsilon, "a finite value > 0");
  }
  if (!(train_fraction > 0.0 && train_fraction < 1.0)) {
    return common::Invalid("train_fraction", train_fraction, "a value in (0, 1)");
  }
  if (!(validation_fraction > 0.0 && train_fraction + validation_fraction < 1.0)) {
    return common::Invalid("validation_fraction", validation_fraction,
                           "a value > 0 with train_fraction + validation_fraction < 1");
  }
  if (!std::isfinite(weight_decay) || weight_decay < 0.0 || weight_decay >= 1.0) {
    return common::Invalid("weight_decay", weight_decay, "a value in [0, 1)");
  }
  if (patience_epochs < 0 || patience_epochs > 1000000) {
    return common::Invalid("patience_epochs", patience_epochs, "an integer in [0, 1000000]");
  }
  if (!(overshoot_weight >= 1e-3 && overshoot_weight <= 1e3)) {
    return common::Invalid("overshoot_weight", overshoot_weight, "a value in [0.001, 1000]");
  }
  return std::nullopt;
}

Split SplitIndices(int count, const TrainingOptions& options) {
  std::vector<int> order(static_cast<std::size_t>(std::max(0, count)));
  for (int i = 0; i < count; ++i) order[i] = i;
  model::SplitMix64 rng = model::StreamFor(options.seed, 0);
  Shuffle(order, rng);
  const auto train = static_cast<std::size_t>(std::llround(options.train_fraction * count));
  const auto validation =
      static_cast<std::size_t>(std::llround(options.validation_fraction * count));
  Split split;
  split.train.assign(order.begin(), order.begin() + train);
  split.validation.assign(order.begin() + train, order.begin() + train + validation);
  split.test.assign(order.begin() + train + validation, order.end());
  return split;
}

Normalisation FitNormalisation(const Eigen::MatrixXd& inputs, const std::vector<int>& rows,
                               double mu_min, double mu_max) {
  constexpr double kMinScale = 1e-9;
  Normalisation n;
  n.mu_min = mu_min;
  n.mu_max = mu_max;
  const Eigen::MatrixXd x = Columns(inputs, rows);
  const auto count = static_cast<double>(x.cols());
  n.input_mean = x.rowwise().mean();
  const Eigen::MatrixXd centred = x.colwise() - n.input_mean;
  for (int i = 0; i < kInputs; ++i) {
    const double sd = std::sqrt(centred.row(i).squaredNorm() / std::max(1.0, count));
    n.input_scale(i) = sd > kMinScale ? sd : 1.0;
  }
  return n;
}

double LossAndGradient(const MuNetworkWeights& weights, const Eigen::MatrixXd& normalised_inputs,
                       const Eigen::VectorXd& targets, MuNetworkWeights* gradient,
                       double overshoot_weight) {
  const Eigen::MatrixXd speeds = normalised_inputs.topRows(kZoneVehicles);
  const Eigen::MatrixXd positions = normalised_inputs.bottomRows(kZoneVehicles);
  const StackPass speed_pass = Forward(weights.speed_branch, speeds, false);
  const StackPass position_pass = Forward(weights.position_branch, positions, false);
  const Eigen::MatrixXd& s = speed_pass.activations.back();
  const Eigen::MatrixXd& p = position_pass.activations.back();
  Eigen::MatrixXd merged(s.rows() + p.rows(), s.cols());
  merged << s, p;
  const StackPass merge_pass = Forward(weights.merge, merged, true);
  const Eigen::RowVectorXd error = merge_pass.activations.back().row(0) - targets.transpose();
  const Eigen::RowVectorXd weight =
      (error.array() > 0.0).select(Eigen::RowVectorXd::Constant(error.size(), overshoot_weight),
                                   Eigen::RowVectorXd::Ones(error.size()));
  const auto batch = static_cast<double>(targets.size());
  const double loss = (weight.array() * error.array().square()).sum() / batch;
  if (gradient == nullptr) return loss;

  *gradient = weights;
  const Eigen::MatrixXd d_y = (2.0 / batch) * (weight.array() * error.array()).matrix();
  const Eigen::MatrixXd d_merged = Backward(weights.merge, merge_pass, d_y, true, gradient->merge);
  Backward(weights.speed_branch, speed_pass, d_merged.topRows(s.rows()), false,
           gradient->speed_branch);
  Backward(weights.position_branch, position_pass, d_merged.bottomRows(p.rows()), false,
           gradient->position_branch);
  return loss;
}

void InitialiseWeights(MuNetworkWeights& weights, std::uint64_t seed) {
  model::SplitMix64 rng = model::StreamFor(seed, 1);
  // Box-Muller: two uniforms give one standard normal (the second is dropped for simplicity).
  auto normal = [&] {
    const double u1 = 1.0 - rng.Uniform(0.0, 1.0);  // In (0, 1], so the log is finite.
    const double u2 = rng.Uniform(0.0, 1.0);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  };
  auto init = [&](std::vector<DenseLayer>& layers) {
    for (DenseLayer& layer : layers) {
      const double sd = std::sqrt(2.0 / static_cast<double>(layer.weight.cols()));
      for (Eigen::Index c = 0; c < layer.weight.cols(); ++c) {
        for (Eigen::Index r = 0; r < layer.weight.rows(); ++r) layer.weight(r, c) = sd * normal();
      }
      layer.bias.setZero();
    }
  };
  init(weights.speed_branch);
  init(weights.position_branch);
  init(weights.merge);
}

TrainingResult Train(const Architecture& architecture, const ZoneRule& zone_rule,
                     const Eigen::MatrixXd& inputs, const Eigen::VectorXd& mu, double mu_min,
                     double mu_max, const TrainingOptions& options,
                     const std::function<void(const EpochRecord&)>& on_epoch) {
  TrainingResult result;
  result.split = SplitIndices(static_cast<int>(mu.size()), options);
  const Split& split = result.split;

  MuNetworkWeights w = ShapedWeights(architecture);
  w.zone_rule = zone_rule;
  Eigen::MatrixXd encoded(inputs.rows(), inputs.cols());
  for (Eigen::Index c = 0; c < inputs.cols(); ++c) {
    encoded.col(c) = EncodeInput(inputs.col(c), architecture);
  }
  w.normalisation = FitNormalisation(encoded, split.train, mu_min, mu_max);
  InitialiseWeights(w, options.seed);

  const Eigen::MatrixXd z = (encoded.colwise() - w.normalisation.input_mean).array().colwise() /
                            w.normalisation.input_scale.array();
  const Eigen::VectorXd y = mu.unaryExpr(
      [&](double m) { return EncodeGain(m, w.normalisation, architecture.gain_target); });
  const Eigen::MatrixXd z_train = Columns(z, split.train);
  const Eigen::VectorXd y_train = Elements(y, split.train);
  const Eigen::MatrixXd z_validation = Columns(z, split.validation);
  const Eigen::VectorXd y_validation = Elements(y, split.validation);
  // Start the output at the mean target, so early epochs fit the shape rather than the offset.
  w.merge.back().bias(0) = y_train.size() > 0 ? y_train.mean() : 0.5;

  MuNetworkWeights m = ShapedWeights(architecture), v = ShapedWeights(architecture);
  MuNetworkWeights gradient;
  model::SplitMix64 rng = model::StreamFor(options.seed, 2);
  std::vector<int> order(split.train.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  long step = 0;
  result.best_validation_mse = std::numeric_limits<double>::infinity();
  result.best = w;
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    Shuffle(order, rng);
    for (std::size_t begin = 0; begin < order.size();
         begin += static_cast<std::size_t>(options.batch_size)) {
      const std::size_t end =
          std::min(order.size(), begin + static_cast<std::size_t>(options.batch_size));
      const std::vector<int> batch(order.begin() + begin, order.begin() + end);
      static_cast<void>(
          LossAndGradient(w, Columns(z_train, batch), Elements(y_train, batch), &gradient,
                          options.overshoot_weight));
      ++step;
      const double c1 = 1.0 - std::pow(options.adam_beta1, static_cast<double>(step));
      const double c2 = 1.0 - std::pow(options.adam_beta2, static_cast<double>(step));
      ForEachParameter(w, gradient, m, v, [&](auto& param, const auto& g, auto& m1, auto& m2) {
        m1 = options.adam_beta1 * m1 + (1.0 - options.adam_beta1) * g;
        m2 = options.adam_beta2 * m2 + (1.0 - options.adam_beta2) * g.cwiseProduct(g);
        // Decoupled decay shrinks weight matrices only, not biases.
        constexpr bool kMatrix = std::is_same_v<std::decay_t<decltype(param)>, Eigen::MatrixXd>;
        const double decay = kMatrix ? options.learning_rate * options.weight_decay : 0.0;
        param.array() -= options.learning_rate * (m1.array() / c1) /
                             ((m2.array() / c2).sqrt() + options.adam_epsilon) +
                         decay * param.array();
      });
    }
    EpochRecord record;
    record.epoch = epoch;
    // The objective itself (weighted where overshoot_weight != 1) picks the kept epoch.
    record.train_mse = LossAndGradient(w, z_train, y_train, nullptr, options.overshoot_weight);
    record.validation_mse =
        split.validation.empty()
            ? record.train_mse
            : LossAndGradient(w, z_validation, y_validation, nullptr, options.overshoot_weight);
    if (record.validation_mse < result.best_validation_mse) {
      result.best_validation_mse = record.validation_mse;
      result.best_epoch = epoch;
      result.best = w;
    }
    result.curve.push_back(record);
    if (on_epoch) on_epoch(record);
    if (options.patience_epochs > 0 && epoch - result.best_epoch >= options.patience_epochs) break;
  }
  result.test_mse = split.test.empty() ? 0.0
                                       : LossAndGradient(result.best, Columns(z, split.test),
                                                         Elements(y, split.test));
  return result;
}

}  // namespace mergemu::net
