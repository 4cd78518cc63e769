#include "mergemu/runtime/switchable_policy.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mergemu::runtime {

namespace {

std::string Number(double v) {
  std::ostringstream out;
  out.precision(6);
  out << v;
  return out.str();
}

}  // namespace

SwitchableGainPolicy::SwitchableGainPolicy(coordinator::GainPolicyKind initial, double fixed_mu,
                                           double mu_min, double mu_max,
                                           std::unique_ptr<coordinator::GainPolicy> learned,
                                           std::string learned_unavailable,
                                           std::unique_ptr<coordinator::GainPolicy> optimal,
                                           std::unique_ptr<coordinator::GainPolicy> learned_raw)
    : mu_min_(mu_min),
      mu_max_(mu_max),
      learned_(std::move(learned)),
      learned_raw_(std::move(learned_raw)),
      learned_unavailable_(learned_ ? "" : std::move(learned_unavailable)),
      optimal_(std::move(optimal)) {
  if (!optimal_) throw std::invalid_argument("SwitchableGainPolicy: no optimal policy");
  if (!learned_ && learned_unavailable_.empty()) learned_unavailable_ = "no network loaded";
  const SwitchResult r = Check(initial, fixed_mu);
  if (!r.ok) throw std::invalid_argument(r.message);
  Select(initial, fixed_mu);
}

coordinator::GainDecision SwitchableGainPolicy::Assign(const model::PlatoonState& zone) const {
  return current_->Assign(zone);
}

coordinator::GainDecision SwitchableGainPolicy::AssignAfterMerge(const model::PlatoonState& zone,
                                                                 int merged) const {
  return current_->AssignAfterMerge(zone, merged);
}

// The kind's name, not the policy's: the uncertified network is "learned-raw".
const char* SwitchableGainPolicy::Name() const { return coordinator::ToString(kind_); }

SwitchResult SwitchableGainPolicy::Check(coordinator::GainPolicyKind kind, double fixed_mu) const {
  switch (kind) {
    case coordinator::GainPolicyKind::kFixed:
      if (!std::isfinite(fixed_mu) || fixed_mu < mu_min_ || fixed_mu > mu_max_) {
        return {false, "mu = " + Number(fixed_mu) + ": expected a gain in [mu_min, mu_max] = [" +
                           Number(mu_min_) + ", " + Number(mu_max_) + "]"};
      }
      return {true, ""};
    case coordinator::GainPolicyKind::kLearned:
      if (!learned_) return {false, "policy = learned: unavailable (" + learned_unavailable_ + ")"};
      return {true, ""};
    case coordinator::GainPolicyKind::kLearnedRaw:
      if (!learned_raw_) {
        return {false, "policy = learned-raw: unavailable (" +
                           (learned_ ? std::string("no uncertified network given")
                                     : learned_unavailable_) +
                           ")"};
      }
      return {true, ""};
    case coordinator::GainPolicyKind::kOptimal:
      return {true, ""};
  }
  return {false, "policy: unknown kind"};
}

void SwitchableGainPolicy::Select(coordinator::GainPolicyKind kind, double fixed_mu) {
  kind_ = kind;
  switch (kind) {
    case coordinator::GainPolicyKind::kFixed:
      fixed_ = std::make_unique<coordinator::FixedGainPolicy>(fixed_mu);
      current_ = fixed_.get();
      label_ = "fixed:" + Number(fixed_mu);
      return;
    case coordinator::GainPolicyKind::kLearned:
      current_ = learned_.get();
      label_ = "learned";
      return;
    case coordinator::GainPolicyKind::kLearnedRaw:
      current_ = learned_raw_.get();
      label_ = "learned-raw";
      return;
    case coordinator::GainPolicyKind::kOptimal:
      current_ = optimal_.get();
      label_ = "optimal";
      return;
  }
}

SwitchResult SwitchableGainPolicy::Switch(coordinator::GainPolicyKind kind, double fixed_mu,
                                          double time_s) {
  SwitchResult r = Check(kind, fixed_mu);
  if (!r.ok) return r;
  const std::string from = label_;
  Select(kind, fixed_mu);
  if (label_ != from) switches_.push_back({time_s, from, label_});
  return r;
}

}  // namespace mergemu::runtime
