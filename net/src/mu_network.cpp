#include "mergemu/net/mu_network.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace mergemu::net {
namespace {

// Fixed-capacity vectors: Eigen keeps them on the stack, so inference never allocates.
using Buffer = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxWidth, 1>;
using WideBuffer = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxWidth, 1>;

using common::FieldError;
using MaybeError = std::optional<FieldError>;

std::string Shape(Eigen::Index rows, Eigen::Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

MaybeError CheckLayer(const DenseLayer& layer, const std::string& name, int inputs, int outputs) {
  if (layer.weight.rows() != outputs || layer.weight.cols() != inputs) {
    return FieldError{name + ".weight", Shape(layer.weight.rows(), layer.weight.cols()),
                      Shape(outputs, inputs) + " (outputs x inputs)"};
  }
  if (layer.bias.size() != outputs) {
    return FieldError{name + ".bias", std::to_string(layer.bias.size()) + " elements",
                      std::to_string(outputs)};
  }
  if (!layer.weight.allFinite()) return FieldError{name + ".weight", "not finite", "finite values"};
  if (!layer.bias.allFinite()) return FieldError{name + ".bias", "not finite", "finite values"};
  return std::nullopt;
}

MaybeError CheckStack(const std::vector<DenseLayer>& layers, const std::string& name, int inputs,
                      const std::vector<int>& widths) {
  if (layers.size() != widths.size()) {
    return FieldError{name, std::to_string(layers.size()) + " layers",
                      std::to_string(widths.size())};
  }
  int in = inputs;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    if (auto error = CheckLayer(layers[l], name + "[" + std::to_string(l) + "]", in, widths[l])) {
      return error;
    }
    in = widths[l];
  }
  return std::nullopt;
}

// The layers of a stack applied to `in` with ReLU after each; `linear_last` leaves the last
// one linear. Every intermediate lives in a stack buffer.
template <typename In>
void ApplyStack(const std::vector<DenseLayer>& layers, const In& in, bool linear_last,
                Buffer& out) {
  out.noalias() = layers[0].weight * in;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    if (l > 0) {
      const Buffer previous = out;
      out.noalias() = layers[l].weight * previous;
    }
    out += layers[l].bias;
    if (!(linear_last && l + 1 == layers.size())) out = out.cwiseMax(0.0);
  }
}

}  // namespace

std::optional<common::FieldError> Architecture::Validate() const {
  if (branch_widths.size() != 2) {
    return FieldError{"branch_widths", std::to_string(branch_widths.size()) + " layers",
                      "2 (the seed's two separate layers)"};
  }
  if (merge_widths.empty() || merge_widths.size() > 8) {
    return FieldError{"merge_widths", std::to_string(merge_widths.size()) + " layers",
                      "1 to 8 hidden merge layers"};
  }
  const std::string width = "an integer in [1, " + std::to_string(kMaxWidth) + "]";
  for (std::size_t i = 0; i < branch_widths.size(); ++i) {
    if (branch_widths[i] < 1 || branch_widths[i] > kMaxWidth) {
      return common::Invalid("branch_widths[" + std::to_string(i) + "]", branch_widths[i], width);
    }
  }
  for (std::size_t i = 0; i < merge_widths.size(); ++i) {
    if (merge_widths[i] < 1 || merge_widths[i] > kMaxWidth) {
      return common::Invalid("merge_widths[" + std::to_string(i) + "]", merge_widths[i], width);
    }
  }
  if (!std::isfinite(spacing_offset_m) || spacing_offset_m < 0.0) {
    return common::Invalid("spacing_offset_m", spacing_offset_m, "a finite value >= 0");
  }
  return std::nullopt;
}

std::optional<common::FieldError> MuNetworkWeights::Validate() const {
  using common::Invalid;
  if (auto error = architecture.Validate()) return error;
  const Normalisation& n = normalisation;
  for (int i = 0; i < kInputs; ++i) {
    const std::string index = "[" + std::to_string(i) + "]";
    if (!std::isfinite(n.input_mean(i))) {
      return Invalid("input_mean" + index, n.input_mean(i), "a finite value");
    }
    if (!std::isfinite(n.input_scale(i)) || n.input_scale(i) <= 0.0) {
      return Invalid("input_scale" + index, n.input_scale(i), "a finite value > 0");
    }
  }
  if (!std::isfinite(n.mu_min) || n.mu_min <= 0.0) {
    return Invalid("mu_min", n.mu_min, "a finite value > 0");
  }
  if (!std::isfinite(n.mu_max) || n.mu_max <= n.mu_min) {
    return Invalid("mu_max", n.mu_max, "a finite value > mu_min");
  }
  if (!std::isfinite(zone_rule.padding_spacing_m) || zone_rule.padding_spacing_m <= 0.0) {
    return Invalid("padding_spacing_m", zone_rule.padding_spacing_m, "a finite value > 0");
  }
  if (!std::isfinite(zone_rule.padding_speed_mps) || zone_rule.padding_speed_mps < 0.0) {
    return Invalid("padding_speed_mps", zone_rule.padding_speed_mps, "a finite value >= 0");
  }
  const std::vector<int>& b = architecture.branch_widths;
  if (auto error = CheckStack(speed_branch, "speed_branch", kZoneVehicles, b)) return error;
  if (auto error = CheckStack(position_branch, "position_branch", kZoneVehicles, b)) return error;
  std::vector<int> merge_out = architecture.merge_widths;
  merge_out.push_back(1);
  return CheckStack(merge, "merge", 2 * b.back(), merge_out);
}

MuNetworkWeights ShapedWeights(const Architecture& architecture) {
  MuNetworkWeights w;
  w.architecture = architecture;
  auto stack = [](int inputs, const std::vector<int>& widths) {
    std::vector<DenseLayer> layers;
    for (int width : widths) {
      layers.push_back({Eigen::MatrixXd::Zero(width, inputs), Eigen::VectorXd::Zero(width)});
      inputs = width;
    }
    return layers;
  };
  w.speed_branch = stack(kZoneVehicles, architecture.branch_widths);
  w.position_branch = stack(kZoneVehicles, architecture.branch_widths);
  std::vector<int> merge_out = architecture.merge_widths;
  merge_out.push_back(1);
  w.merge = stack(2 * architecture.branch_widths.back(), merge_out);
  return w;
}

namespace {

// First index of the 7-vehicle window (see the header comment); 0 for zones of <= 7.
int WindowStart(const model::PlatoonState& zone, int focus) {
  const int n = static_cast<int>(zone.position_m.size());
  if (n <= kZoneVehicles) return 0;
  if (focus < 0 || focus >= n) {
    focus = 1;
    double tightest = zone.position_m(0) - zone.position_m(1);
    for (int i = 2; i < n; ++i) {
      const double s = zone.position_m(i - 1) - zone.position_m(i);
      if (s < tightest) {
        tightest = s;
        focus = i;
      }
    }
  }
  return std::clamp(focus - kZoneVehicles / 2, 0, n - kZoneVehicles);
}

}  // namespace

InputVector ZoneInput(const model::PlatoonState& zone, const ZoneRule& rule, int focus) {
  const int n = static_cast<int>(zone.position_m.size());
  const int start = WindowStart(zone, focus);
  const int real = std::min(n, kZoneVehicles);
  InputVector u;
  const double leader = real > 0 ? zone.position_m(start) : 0.0;
  for (int i = 0; i < real; ++i) {
    u(i) = zone.speed_mps(start + i);
    u(kZoneVehicles + i) = zone.position_m(start + i) - leader;
  }
  for (int i = real; i < kZoneVehicles; ++i) {
    u(i) = rule.padding_speed_mps;
    u(kZoneVehicles + i) = i == 0 ? 0.0 : u(kZoneVehicles + i - 1) - rule.padding_spacing_m;
  }
  return u;
}

InputVector EncodeInput(const InputVector& raw, const Architecture& architecture) {
  if (architecture.position_input == PositionInput::kRelative) return raw;
  InputVector u = raw;
  u(kZoneVehicles) = 0.0;
  for (int i = 1; i < kZoneVehicles; ++i) {
    const double gap = raw(kZoneVehicles + i - 1) - raw(kZoneVehicles + i);
    u(kZoneVehicles + i) = std::log(std::max(gap - architecture.spacing_offset_m, kMinLogGapM));
  }
  return u;
}

double EncodeGain(double mu, const Normalisation& n, GainTarget target) {
  if (target == GainTarget::kLinear) return (mu - n.mu_min) / (n.mu_max - n.mu_min);
  return std::log(mu / n.mu_min) / std::log(n.mu_max / n.mu_min);
}

double DecodeGain(double y, const Normalisation& n, GainTarget target) {
  if (target == GainTarget::kLinear) return n.mu_min + y * (n.mu_max - n.mu_min);
  return n.mu_min * std::exp(y * std::log(n.mu_max / n.mu_min));
}

model::PlatoonState ZoneState(const model::PlatoonState& zone, const ZoneRule& rule, int focus) {
  const InputVector u = ZoneInput(zone, rule, focus);
  model::PlatoonState s;
  s.speed_mps = u.head<kZoneVehicles>();
  s.position_m = u.tail<kZoneVehicles>();
  return s;
}

MuNetwork::MuNetwork(MuNetworkWeights weights) : weights_(std::move(weights)) {
  if (const auto error = weights_.Validate()) throw std::invalid_argument(error->Message());
}

double MuNetwork::PredictNormalised(const InputVector& encoded_input) const {
  const Normalisation& n = weights_.normalisation;
  const InputVector z = (encoded_input - n.input_mean).cwiseQuotient(n.input_scale);
  Buffer speed, position;
  ApplyStack(weights_.speed_branch, z.head<kZoneVehicles>(), false, speed);
  ApplyStack(weights_.position_branch, z.tail<kZoneVehicles>(), false, position);
  WideBuffer merged(speed.size() + position.size());
  merged << speed, position;
  Buffer out;
  ApplyStack(weights_.merge, merged, true, out);
  return out(0);
}

double MuNetwork::PredictMu(const model::PlatoonState& zone, int focus) const {
  const Normalisation& n = weights_.normalisation;
  const Architecture& a = weights_.architecture;
  const double y = PredictNormalised(EncodeInput(ZoneInput(zone, weights_.zone_rule, focus), a));
  return std::clamp(DecodeGain(y, n, a.gain_target), n.mu_min, n.mu_max);
}

}  // namespace mergemu::net
