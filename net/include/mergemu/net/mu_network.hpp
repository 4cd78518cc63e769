// The mu network of seed Section 3.2: a map from a control zone's initial condition to the gain
// mu of seed eq. (8), learned offline from the optimiser and evaluated in microseconds online.
//
// Architecture (seed Fig. "Neural network architecture"; docs/network.md): the n = 7
// speeds and the n = 7 positions (relative to the leader, x_i - x_1) are normalised,
// z = (u - mean) / scale, and processed by two branches that do not see each other,
//   speeds    -> ReLU(W_s1 z_v + b_s1) -> ReLU(W_s2 . + b_s2)   (widths branch_widths)
//   positions -> ReLU(W_p1 z_x + b_p1) -> ReLU(W_p2 . + b_p2),
// then concatenated and merged by ReLU layers (widths merge_widths) into one linear output y.
// The output is normalised over the gain range: mu = mu_min + y (mu_max - mu_min), and the
// prediction is clamped into [mu_min, mu_max] so the coordinator never receives a gain the
// optimiser could not have returned (an unclamped y may leave [0, 1] slightly).
//
// Encodings (Architecture; docs/network.md measures each): the seed's inputs are the positions
// relative to the leader and its target the gain on a linear scale. Two alternatives:
// - position_input = log_spacing: the position branch sees 0 for the leader and
//   log(max(s_i - offset, kMinLogGapM)) for each follower, s_i = x_{i-1} - x_i, offset = L:
//   one-to-one with the positions, but spread where the interaction V'(s) ~ (s - L)^-2 is steep
//   and compressed beyond lambda, where it is 0;
// - gain_target = log: y = (ln mu - ln mu_min) / (ln mu_max - ln mu_min), so an error in y is a
//   relative error in mu (mu* spans 0.05 to 2 and sits at mu_min in much of the post-merge data).
//
// Zones with other than 7 vehicles (seed: "not limited to this number"):
// - fewer than 7: neutral padding. Virtual followers are appended behind the last vehicle at
//   padding_spacing_m each (>= lambda, so V' = 0 between them) and at padding_speed_mps (v*),
//   so their F_i is 0 at t = 0 and stays near 0 while the gaps stay >= lambda: J(mu) of the
//   padded zone is that of the real one, and so is its optimal mu.
// - more than 7: the window of 7 consecutive vehicles centred on a focus vehicle (3 ahead and
//   3 behind, shifted to fit at the ends). The default focus is the follower of the tightest
//   pair (smallest x_{i-1} - x_i), where the repulsive forces and so the choice of mu matter;
//   the coordinator may pass the merged vehicle instead.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/model/closed_loop.hpp"

namespace mergemu::net {

// The seed's zone size n, fixed by the input layer.
inline constexpr int kZoneVehicles = 7;
inline constexpr int kInputs = 2 * kZoneVehicles;  // Speeds first, then positions.
// Widest layer inference supports; its buffers live on the stack (no allocation).
inline constexpr int kMaxWidth = 256;

using InputVector = Eigen::Matrix<double, kInputs, 1>;

// What the position branch sees (header comment). Config spelling: "relative", "log_spacing".
enum class PositionInput { kRelative, kLogSpacing };
inline constexpr common::EnumName<PositionInput> kPositionInputNames[] = {
    {PositionInput::kRelative, "relative"}, {PositionInput::kLogSpacing, "log_spacing"}};
constexpr std::span<const common::EnumName<PositionInput>> EnumNames(PositionInput) {
  return kPositionInputNames;
}

// The scale of the output y over [mu_min, mu_max]. Config spelling: "linear", "log".
enum class GainTarget { kLinear, kLog };
inline constexpr common::EnumName<GainTarget> kGainTargetNames[] = {{GainTarget::kLinear, "linear"},
                                                                    {GainTarget::kLog, "log"}};
constexpr std::span<const common::EnumName<GainTarget>> EnumNames(GainTarget) {
  return kGainTargetNames;
}

// log_spacing's floor on s - offset (m): a zone at or below L is outside the model's state space,
// and the network still answers for it.
inline constexpr double kMinLogGapM = 1e-3;

// y = W x + b, W of shape outputs x inputs.
struct DenseLayer {
  Eigen::MatrixXd weight;
  Eigen::VectorXd bias;
};

struct Architecture {
  std::vector<int> branch_widths{32, 32};  // Two layers per branch (the seed's "first and second").
  std::vector<int> merge_widths{32, 16};   // Hidden merge layers; the 1-wide output follows.
  PositionInput position_input{PositionInput::kRelative};
  GainTarget gain_target{GainTarget::kLinear};
  double spacing_offset_m{5.0};  // log_spacing's offset: the controller's L.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(branch_widths));
    a->Visit(MERGEMU_NVP(merge_widths));
    a->Visit(MERGEMU_NVP(position_input));
    a->Visit(MERGEMU_NVP(gain_target));
    a->Visit(MERGEMU_NVP(spacing_offset_m));
  }
  // Two branch layers, at least one merge layer, every width in [1, kMaxWidth], a finite
  // spacing_offset_m >= 0.
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Input normalisation z = (u - input_mean) / input_scale (units of u: m/s, then m) and the
// output range; both fixed by the training set and stored with the weights.
struct Normalisation {
  InputVector input_mean{InputVector::Zero()};
  InputVector input_scale{InputVector::Ones()};
  double mu_min{0.05};
  double mu_max{2.0};
};

// How zones of other sizes are brought to 7 vehicles (see the header comment).
struct ZoneRule {
  double padding_spacing_m{60.0};  // Spacing of the virtual followers; must be >= lambda.
  double padding_speed_mps{30.0};  // Their speed: v* of the controller trained for.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(padding_spacing_m));
    a->Visit(MERGEMU_NVP(padding_speed_mps));
  }
};

// Every number of a network. Layer shapes follow from the architecture.
struct MuNetworkWeights {
  Architecture architecture;
  Normalisation normalisation;
  ZoneRule zone_rule;
  std::vector<DenseLayer> speed_branch;     // kZoneVehicles -> w0 -> w1
  std::vector<DenseLayer> position_branch;  // kZoneVehicles -> w0 -> w1
  std::vector<DenseLayer> merge;            // 2 w1 -> m0 -> ... -> 1 (last layer linear)

  // Checks every shape against the architecture and every value for finiteness, scales > 0,
  // 0 < mu_min < mu_max and the padding; the error names the field ("merge[1].weight").
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Zero weights of the right shapes for an architecture (training initialises them).
[[nodiscard]] MuNetworkWeights ShapedWeights(const Architecture& architecture);

// The raw (unnormalised) input of the network for a zone of any size >= 1 (leader first):
// speeds in m/s, then positions relative to the leader in m, after the zone rule.
// `focus` picks the window for zones larger than 7; -1 means the default (tightest pair).
[[nodiscard]] InputVector ZoneInput(const model::PlatoonState& zone, const ZoneRule& rule,
                                    int focus = -1);

// The input the network's first layers see for a raw ZoneInput, by the architecture's
// position_input (speeds unchanged).
[[nodiscard]] InputVector EncodeInput(const InputVector& raw, const Architecture& architecture);

// The training target y of a gain, and the gain of an output y (not clamped), by gain_target.
[[nodiscard]] double EncodeGain(double mu, const Normalisation& n, GainTarget target);
[[nodiscard]] double DecodeGain(double y, const Normalisation& n, GainTarget target);

// The 7-vehicle state the network sees (for tests and for evaluating the zone rule).
[[nodiscard]] model::PlatoonState ZoneState(const model::PlatoonState& zone, const ZoneRule& rule,
                                            int focus = -1);

class MuNetwork {
 public:
  // Throws std::invalid_argument with Validate's message for inconsistent weights.
  explicit MuNetwork(MuNetworkWeights weights);

  // The gain for a zone: mu in [mu_min, mu_max]. No allocation; const, so one network may be
  // shared by threads. The zone must hold >= 1 vehicle with positions leader first.
  [[nodiscard]] double PredictMu(const model::PlatoonState& zone, int focus = -1) const;

  // The network's output y before decoding and clamping, from an encoded input vector
  // (EncodeInput of a ZoneInput).
  [[nodiscard]] double PredictNormalised(const InputVector& encoded_input) const;

  [[nodiscard]] const MuNetworkWeights& weights() const { return weights_; }

 private:
  MuNetworkWeights weights_;
};

}  // namespace mergemu::net
