// Gain reassignment when a merge completes (seed Remark 3 and Section 5): the vehicles of the
// control zone (zone.hpp) get a new mu from a policy. The policy is an interface so that the
// network of net/ (seed Section 3.2) plugs in beside the fixed gain and the online optimiser.
#pragma once

#include <memory>
#include <optional>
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

// The merged vehicle's comfort bound (coordinator.gain.comfort_mps2) at one decision.
enum class ComfortOutcome {
  kOff,      // No comfort bound: none configured, or the merged vehicle is not in the zone.
  kMet,      // mu keeps the merged vehicle within the comfort bound over the horizon (model).
  kRelaxed,  // No gain found meets it as well as the bounds: mu is the plain problem's.
};
[[nodiscard]] const char* ToString(ComfortOutcome outcome);

struct GainDecision {
  GainStatus status{GainStatus::kInvalidInput};
  std::string message;
  Eigen::VectorXd mu;          // One gain per zone vehicle, in the zone's order.
  double compute_time_s{0.0};  // Wall time the policy took (a measurement, not deterministic).
  GainSource source{GainSource::kNone};  // How mu was decided.
  // The proposer's own doubt in mu: an ensemble's spread, max ln mu_k - min ln mu_k over its
  // members (net/mu_ensemble.hpp); 0 for a single network and for the other policies.
  double spread{0.0};
  // mu meets the bounds it was decided under in the loop as the daemon runs it: the printed
  // loop (kAssigned), or with the cut-loop rule the cut loop the optimiser's answer minimised.
  bool within_bounds{false};
  ComfortOutcome comfort{ComfortOutcome::kOff};
};

class GainPolicy {
 public:
  virtual ~GainPolicy() = default;
  // `zone` is the selected vehicles, leader first (positions relative to the merge point).
  [[nodiscard]] virtual GainDecision Assign(const model::PlatoonState& zone) const = 0;
  // The zone of a completed merge, `merged` the merged vehicle's index in it (-1: not in it).
  // A policy with a comfort bound holds that vehicle to it; the others decide as Assign does.
  [[nodiscard]] virtual GainDecision AssignAfterMerge(const model::PlatoonState& zone,
                                                      int merged) const {
    (void)merged;
    return Assign(zone);
  }
  [[nodiscard]] virtual const char* Name() const = 0;
};

// The merged vehicle's comfort bound as a lexicographic choice: the gain is sought first under
// the bounds with vehicle `merged` held within [-comfort_mps2, comfort_mps2]
// (model::AccelBounds::comfort_vehicle), and only where no gain is found that meets both, under
// the bounds alone. Off (comfort_mps2 = 0, or `merged` outside the zone): nullopt. Also nullopt
// when no gain of [mu_min, mu_max] meets the comfort bound at t = 0
// (model::StartFeasibleGains): no search could find one then.
[[nodiscard]] std::optional<model::AccelBounds> ComfortBounds(
    const model::ControllerParams& controller, const model::AccelBounds& bounds,
    const model::OptimizerOptions& options, const model::PlatoonState& zone, int merged,
    double comfort_mps2);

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
  // comfort_mps2 > 0: the merged vehicle's comfort bound (ComfortBounds); 0: none.
  OptimizerGainPolicy(const model::ControllerParams& controller,
                      const model::HorizonOptions& horizon, const model::AccelBounds& bounds,
                      const model::OptimizerOptions& options, double comfort_mps2 = 0.0)
      : controller_(controller),
        horizon_(horizon),
        bounds_(bounds),
        options_(options),
        comfort_mps2_(comfort_mps2) {}
  [[nodiscard]] GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] GainDecision AssignAfterMerge(const model::PlatoonState& zone,
                                              int merged) const override;
  [[nodiscard]] const char* Name() const override { return "optimal"; }

 private:
  [[nodiscard]] GainDecision Decide(const model::PlatoonState& zone,
                                    const model::AccelBounds& bounds) const;

  model::ControllerParams controller_;
  model::HorizonOptions horizon_;
  model::AccelBounds bounds_;
  model::OptimizerOptions options_;
  double comfort_mps2_;
};

// The learned gain with its certificate at every merge (certificate.hpp): the proposer's mu (the
// network's, runtime::NetworkGainPolicy) is checked against the baseline's and, where it fails,
// replaced by the local search's, the optimiser's or the baseline's.
class CertifiedGainPolicy final : public GainPolicy {
 public:
  // `proposer` must not be null; its first gain is the proposal. comfort_mps2 > 0: the merged
  // vehicle's comfort bound (ComfortBounds), certified against as the bounds are; 0: none.
  CertifiedGainPolicy(std::unique_ptr<GainPolicy> proposer, const CertificateModel& model,
                      double comfort_mps2 = 0.0);
  [[nodiscard]] GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] GainDecision AssignAfterMerge(const model::PlatoonState& zone,
                                              int merged) const override;
  [[nodiscard]] const char* Name() const override { return "learned"; }
  // The proposal's certificate, as Assign decides it (mergemu predict --certified prints it).
  // A proposer that gives no gain proposes NaN, so the search starts from the baseline.
  [[nodiscard]] CertifiedGain Certify(const model::PlatoonState& zone) const;

 private:
  [[nodiscard]] CertifiedGain Certify(const model::PlatoonState& zone,
                                      const CertificateModel& model) const;
  [[nodiscard]] GainDecision Decide(const model::PlatoonState& zone,
                                    const CertificateModel& model) const;

  std::unique_ptr<GainPolicy> proposer_;
  CertificateModel model_;
  double comfort_mps2_;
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
