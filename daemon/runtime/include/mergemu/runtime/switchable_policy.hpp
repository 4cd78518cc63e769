// A gain policy that can be switched while the loop runs (POST /policy, docs/service.md): the
// fixed gain, the learned network (seed Section 3.2) with its certificate or without it
// ("learned-raw"), or the online optimiser (seed eq. 8). The
// control loop holds it as its one GainPolicy; the run switches it between steps, on the loop's
// own thread, and every switch is recorded with the simulation time so the outputs say which
// policy assigned which gains.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/coordinator/params.hpp"

namespace mergemu::runtime {

struct PolicySwitch {
  double time_s{0.0};
  std::string from;  // Labels: "fixed:0.5", "learned", "learned-raw", "optimal".
  std::string to;
};

struct SwitchResult {
  bool ok{false};
  std::string message;  // Why not, when not ok: "mu = 5: expected ...", "learned: ...".
};

class SwitchableGainPolicy final : public coordinator::GainPolicy {
 public:
  // `learned` (the certified network, coordinator::CertifiedGainPolicy) and `learned_raw` (the
  // network alone) are null when the network is not loaded, with `learned_unavailable` saying
  // why; `optimal` must not be null. Fixed gains are accepted in [mu_min, mu_max]. Starts on
  // `initial` (kFixed with `fixed_mu`); throws std::invalid_argument when that is not possible.
  SwitchableGainPolicy(coordinator::GainPolicyKind initial, double fixed_mu, double mu_min,
                       double mu_max, std::unique_ptr<coordinator::GainPolicy> learned,
                       std::string learned_unavailable,
                       std::unique_ptr<coordinator::GainPolicy> optimal,
                       std::unique_ptr<coordinator::GainPolicy> learned_raw = nullptr);

  [[nodiscard]] coordinator::GainDecision Assign(const model::PlatoonState& zone) const override;
  [[nodiscard]] coordinator::GainDecision AssignAfterMerge(const model::PlatoonState& zone,
                                                           int merged) const override;
  // The kind in use: "fixed", "learned", "learned-raw" or "optimal".
  [[nodiscard]] const char* Name() const override;

  // Switches to `kind` (with `fixed_mu` for kFixed) from the next assignment on and records the
  // switch at `time_s` when the label changes. Nothing changes when it is not ok.
  [[nodiscard]] SwitchResult Switch(coordinator::GainPolicyKind kind, double fixed_mu,
                                    double time_s);

  // "fixed:0.5", "learned", "learned-raw" or "optimal".
  [[nodiscard]] const std::string& label() const { return label_; }
  [[nodiscard]] coordinator::GainPolicyKind kind() const { return kind_; }
  // Empty when the learned policy can be chosen (learned-raw too, when it was given).
  [[nodiscard]] const std::string& learned_unavailable() const { return learned_unavailable_; }
  [[nodiscard]] double mu_min() const { return mu_min_; }
  [[nodiscard]] double mu_max() const { return mu_max_; }
  [[nodiscard]] const std::vector<PolicySwitch>& switches() const { return switches_; }

 private:
  [[nodiscard]] SwitchResult Check(coordinator::GainPolicyKind kind, double fixed_mu) const;
  void Select(coordinator::GainPolicyKind kind, double fixed_mu);

  double mu_min_;
  double mu_max_;
  std::unique_ptr<coordinator::GainPolicy> learned_;
  std::unique_ptr<coordinator::GainPolicy> learned_raw_;
  std::string learned_unavailable_;
  std::unique_ptr<coordinator::GainPolicy> optimal_;
  std::unique_ptr<coordinator::GainPolicy> fixed_;
  const coordinator::GainPolicy* current_{nullptr};
  coordinator::GainPolicyKind kind_{coordinator::GainPolicyKind::kFixed};
  std::string label_;
  std::vector<PolicySwitch> switches_;
};

}  // namespace mergemu::runtime
