// Gain reassignment when a merge completes (seed Remark 3 and Section 5): the vehicles of the
// control zone (zone.hpp) get a new mu from a policy. The policy is an interface so that the
// network of net/ (seed Section 3.2) plugs in beside the fixed gain and the online optimiser.
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "mergemu/coordinator/certificate.hpp"
#include "mergemu/coordinator/params.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

enum class GainStatus {
  kAssigned,        // mu is the policy's answer.
  kLeastViolation,  // The optimiser found no mu meeting the acceleration bounds (seed Remark 2);
                    // mu minimises the violation instead, or the cut loop's J
                    // (optimizer.infeasible_rule = cut_loop; the message says which).
  kInvalidInput,    // The zone's state was unusable (empty, outside seed eq. (7)); mu is empty.
};

[[nodiscard]] const char* ToString(GainStatus s);

struct GainDecision {
  GainStatus status{GainStatus::kInvalidInput};
  std::string message;
  Eigen::VectorXd mu;          // One gain per zone vehicle, in the zone's order.
  double compute_time_s{0.0};  // Wall time the policy took (a measurement, not deterministic).
  GainSource source{GainSource::kNone};  // How mu was decided.
  // The proposer's own doubt in mu: an ensemble's spread, max ln mu_k - min ln mu_k over its
  // members (net/mu_ensemble.hpp); 0 for a single network and for the other policies.
  double spread{0.0};
};

class GainPolicy {
 public:
  virtual ~GainPolicy() = default;
  // `zone` is the selected vehicles, leader first (positions relative to the merge point).
  [[nodiscard]] virtual GainDecision Assign(const model::PlatoonState& zone) const = 0;
  [[nodiscard]] virtual const char* Name() const = 0;
};

// The same mu for everyone (Karafyllis et al. 2022 use 0.5).
class FixedGainPolicy final : public GainPolicy {
 public:
  explicit FixedGainPolicy(double mu = model::kBaselineMu) : mu_(mu) {}
  [[nodiscard]] GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] const char* Name() const override { return "fixed"; }

 private:
  double mu_;
};

// Seed eq. (8) solved online for the zone's state with model::OptimizeMu: one uniform mu.
class OptimizerGainPolicy final : public GainPolicy {
 public:
  OptimizerGainPolicy(const model::ControllerParams& controller,
                      const model::HorizonOptions& horizon, const model::AccelBounds& bounds,
                      const model::OptimizerOptions& options)
      : controller_(controller), horizon_(horizon), bounds_(bounds), options_(options) {}
  [[nodiscard]] GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] const char* Name() const override { return "optimal"; }

 private:
  model::ControllerParams controller_;
  model::HorizonOptions horizon_;
  model::AccelBounds bounds_;
  model::OptimizerOptions options_;
};

// The learned gain with its certificate at every merge (certificate.hpp): the proposer's mu (the
// network's, runtime::NetworkGainPolicy) is checked against the baseline's and, where it fails,
// replaced by the local search's, the optimiser's or the baseline's.
class CertifiedGainPolicy final : public GainPolicy {
 public:
  // `proposer` must not be null; its first gain is the proposal.
  CertifiedGainPolicy(std::unique_ptr<GainPolicy> proposer, const CertificateModel& model);
  [[nodiscard]] GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] const char* Name() const override { return "learned"; }
  // The proposal's certificate, as Assign decides it (mergemu predict --certified prints it).
  // A proposer that gives no gain proposes NaN, so the search starts from the baseline.
  [[nodiscard]] CertifiedGain Certify(const model::PlatoonState& zone) const;

 private:
  std::unique_ptr<GainPolicy> proposer_;
  CertificateModel model_;
};

// The fixed or the optimal policy the params name; null for kLearned and kLearnedRaw, whose
// network the caller loads (runtime::NetworkGainPolicy). The optimiser uses the model's own config
// sections.
[[nodiscard]] std::unique_ptr<GainPolicy> MakeGainPolicy(const GainPolicyParams& params,
                                                         const model::ControllerParams& controller,
                                                         const model::HorizonOptions& horizon,
                                                         const model::AccelBounds& bounds,
                                                         const model::OptimizerOptions& options);

}  // namespace mergemu::coordinator
