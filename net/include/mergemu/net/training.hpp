// Training of the mu network (seed Section 3.2): mean squared error on the encoded gain
// (EncodeGain), Adam (Kingma & Ba 2015) with learning rate 0.00075, 400 epochs over
// mini-batches, an 85 / 7.5 / 7.5 % split drawn from a recorded seed, and the weights of the best
// validation epoch kept. Two regularisers, off by default (the seed's recipe): decoupled weight
// decay (AdamW, Loshchilov & Hutter 2019: w <- w - lr * weight_decay * w after each Adam step,
// weight matrices only, not biases) and early stopping (stop once the validation MSE has not
// improved for patience_epochs). An optional expectile loss (overshoot_weight) weights the
// squared error where the prediction lies above its target. Plain Eigen, small on purpose.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mergemu/net/mu_network.hpp"

namespace mergemu::net {

struct TrainingOptions {
  int epochs{400};
  double learning_rate{0.00075};
  int batch_size{32};
  double adam_beta1{0.9};
  double adam_beta2{0.999};
  double adam_epsilon{1e-8};
  double train_fraction{0.85};
  double validation_fraction{0.075};  // The rest is the test set.
  std::uint64_t seed{1};              // Split, shuffles and initial weights.
  double weight_decay{0.0};           // Per step, relative to the learning rate; 0: none.
  int patience_epochs{0};             // Early stopping; 0: every epoch is run.
  // Weight of a squared error where the prediction lies above its target (an expectile
  // loss, Newey & Powell 1987); 1 is the plain mean squared error.
  double overshoot_weight{1.0};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(epochs));
    a->Visit(MERGEMU_NVP(learning_rate));
    a->Visit(MERGEMU_NVP(batch_size));
    a->Visit(MERGEMU_NVP(adam_beta1));
    a->Visit(MERGEMU_NVP(adam_beta2));
    a->Visit(MERGEMU_NVP(adam_epsilon));
    a->Visit(MERGEMU_NVP(train_fraction));
    a->Visit(MERGEMU_NVP(validation_fraction));
    a->Visit(MERGEMU_NVP(seed));
    a->Visit(MERGEMU_NVP(weight_decay));
    a->Visit(MERGEMU_NVP(patience_epochs));
    a->Visit(MERGEMU_NVP(overshoot_weight));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Indices of a data set of `count` samples, shuffled by `seed` and cut by the fractions.
struct Split {
  std::vector<int> train;
  std::vector<int> validation;
  std::vector<int> test;
};
[[nodiscard]] Split SplitIndices(int count, const TrainingOptions& options);

// Per-feature mean and scale (standard deviation; 1 where it is below 1e-9, as for the leader's
// position, which is always 0) over the columns `rows` of `inputs` (kInputs x count).
[[nodiscard]] Normalisation FitNormalisation(const Eigen::MatrixXd& inputs,
                                             const std::vector<int>& rows, double mu_min,
                                             double mu_max);

// Loss = mean over the columns of w (y - target)^2, w = overshoot_weight where y > target and 1
// elsewhere, for normalised inputs (kInputs x batch) and normalised targets. When `gradient` is
// given it receives dLoss/dparameter in the shapes of `weights` (by backpropagation).
[[nodiscard]] double LossAndGradient(const MuNetworkWeights& weights,
                                     const Eigen::MatrixXd& normalised_inputs,
                                     const Eigen::VectorXd& targets,
                                     MuNetworkWeights* gradient = nullptr,
                                     double overshoot_weight = 1.0);

// He-normal weights (std sqrt(2 / fan_in)) and zero biases, from a seeded stream.
void InitialiseWeights(MuNetworkWeights& weights, std::uint64_t seed);

struct EpochRecord {
  int epoch{0};
  double train_mse{0.0};  // Normalised units, over the whole training split after the epoch.
  double validation_mse{0.0};
};

struct TrainingResult {
  MuNetworkWeights best;  // At the epoch of least validation MSE.
  std::vector<EpochRecord> curve;
  int best_epoch{0};
  double best_validation_mse{0.0};
  double test_mse{0.0};  // Of `best` on the test split, normalised units.
  Split split;
};

// Trains on raw inputs (kInputs x count, as ZoneInput gives; encoded here by the architecture)
// and gains mu (count) within [mu_min, mu_max]. `on_epoch` is called after every epoch (for
// printing the curve).
[[nodiscard]] TrainingResult Train(const Architecture& architecture, const ZoneRule& zone_rule,
                                   const Eigen::MatrixXd& inputs, const Eigen::VectorXd& mu,
                                   double mu_min, double mu_max, const TrainingOptions& options,
                                   const std::function<void(const EpochRecord&)>& on_epoch = {});

}  // namespace mergemu::net
