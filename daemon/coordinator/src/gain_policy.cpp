#include "mergemu/coordinator/gain_policy.hpp"

#include <chrono>
#include <limits>
#include <optional>
#include <stdexcept>

#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/start_gains.hpp"

namespace mergemu::coordinator {
namespace {

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

const char* ToString(GainStatus s) {
  switch (s) {
    case GainStatus::kAssigned:
      return "assigned";
    case GainStatus::kLeastViolation:
      return "least_violation";
    case GainStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

GainDecision FixedGainPolicy::Assign(const model::PlatoonState& zone) const {
  GainDecision decision;
  if (zone.position_m.size() == 0) {
    decision.message = "the control zone holds no vehicle";
    return decision;
  }
  decision.status = GainStatus::kAssigned;
  decision.source = GainSource::kFixed;
  decision.mu = Eigen::VectorXd::Constant(zone.position_m.size(), mu_);
  return decision;
}

const char* ToString(ComfortOutcome outcome) {
  switch (outcome) {
    case ComfortOutcome::kOff:
      return "off";
    case ComfortOutcome::kMet:
      return "met";
    case ComfortOutcome::kRelaxed:
      return "relaxed";
  }
  return "unknown";
}

namespace {

// A comfort bound is asked for this zone: one is configured and the merged vehicle is in it.
bool ComfortAsked(double comfort_mps2, const model::PlatoonState& zone, int merged) {
  return comfort_mps2 > 0.0 && merged >= 0 && merged < zone.position_m.size();
}

}  // namespace

std::optional<model::AccelBounds> ComfortBounds(const model::ControllerParams& controller,
                                                const model::AccelBounds& bounds,
                                                const model::OptimizerOptions& options,
                                                const model::PlatoonState& zone, int merged,
                                                double comfort_mps2) {
  if (!ComfortAsked(comfort_mps2, zone, merged)) return std::nullopt;
  model::AccelBounds out = bounds;
  out.comfort_vehicle = merged;
  out.comfort_mps2 = comfort_mps2;
  if (model::StartFeasibleGains(controller, out, options.mu_min, options.mu_max, zone).Empty()) {
    return std::nullopt;
  }
  return out;
}

namespace {

// The lexicographic choice of ComfortBounds: `decide` under the comfort bounds, kept when its
// gain meets them; else under the bounds alone.
template <class Decide>
GainDecision WithComfort(const std::optional<model::AccelBounds>& comfort, bool asked,
                         const Decide& decide) {
  const auto start = std::chrono::steady_clock::now();
  if (comfort) {
    GainDecision met = decide(*comfort);
    if (met.within_bounds) {
      met.comfort = ComfortOutcome::kMet;
      met.compute_time_s = SecondsSince(start);
      return met;
    }
  }
  GainDecision plain = decide(std::nullopt);
  if (asked && plain.status != GainStatus::kInvalidInput) {
    plain.comfort = ComfortOutcome::kRelaxed;
  }
  plain.compute_time_s = SecondsSince(start);
  return plain;
}

}  // namespace

GainDecision OptimizerGainPolicy::Assign(const model::PlatoonState& zone) const {
  return Decide(zone, bounds_);
}

GainDecision OptimizerGainPolicy::AssignAfterMerge(const model::PlatoonState& zone,
                                                   int merged) const {
  return WithComfort(
      ComfortBounds(controller_, bounds_, options_, zone, merged, comfort_mps2_),
      ComfortAsked(comfort_mps2_, zone, merged),
      [&](const std::optional<model::AccelBounds>& b) { return Decide(zone, b ? *b : bounds_); });
}

GainDecision OptimizerGainPolicy::Decide(const model::PlatoonState& zone,
                                         const model::AccelBounds& bounds) const {
  const auto start = std::chrono::steady_clock::now();
  GainDecision decision;
  if (zone.position_m.size() == 0) {
    decision.message = "the control zone holds no vehicle";
    return decision;
  }
  const model::MuSearchResult r = model::OptimizeMu(controller_, horizon_, bounds, options_, zone);
  decision.compute_time_s = SecondsSince(start);
  decision.message = r.message;
  switch (r.status) {
    case model::MuStatus::kOptimal:
      decision.status = GainStatus::kAssigned;
      break;
    case model::MuStatus::kInfeasible:
      decision.status = GainStatus::kLeastViolation;
      if (decision.message.empty()) {
        decision.message = "no mu meets the acceleration bounds; mu minimises the violation";
      }
      break;
    case model::MuStatus::kInvalidInput:
      decision.status = GainStatus::kInvalidInput;
      return decision;
  }
  decision.source = GainSource::kOptimiser;
  decision.within_bounds = r.status == model::MuStatus::kOptimal || r.cut_loop.has_value();
  decision.mu = Eigen::VectorXd::Constant(zone.position_m.size(), r.best.mu);
  return decision;
}

CertifiedGainPolicy::CertifiedGainPolicy(std::unique_ptr<GainPolicy> proposer,
                                         const CertificateModel& model, double comfort_mps2)
    : proposer_(std::move(proposer)), model_(model), comfort_mps2_(comfort_mps2) {
  if (!proposer_) throw std::invalid_argument("CertifiedGainPolicy: no proposer");
}

CertifiedGain CertifiedGainPolicy::Certify(const model::PlatoonState& zone) const {
  return Certify(zone, model_);
}

CertifiedGain CertifiedGainPolicy::Certify(const model::PlatoonState& zone,
                                           const CertificateModel& model) const {
  const GainDecision proposal = proposer_->Assign(zone);
  const bool proposed = proposal.status == GainStatus::kAssigned && proposal.mu.size() > 0;
  return CertifyGain(model, zone,
                     proposed ? proposal.mu(0) : std::numeric_limits<double>::quiet_NaN(),
                     proposed ? proposal.spread : 0.0);
}

GainDecision CertifiedGainPolicy::Assign(const model::PlatoonState& zone) const {
  return Decide(zone, model_);
}

GainDecision CertifiedGainPolicy::AssignAfterMerge(const model::PlatoonState& zone,
                                                   int merged) const {
  return WithComfort(ComfortBounds(model_.controller, model_.bounds, model_.options, zone, merged,
                                   comfort_mps2_),
                     ComfortAsked(comfort_mps2_, zone, merged),
                     [&](const std::optional<model::AccelBounds>& b) {
                       if (!b) return Decide(zone, model_);
                       CertificateModel with = model_;
                       with.bounds = *b;
                       return Decide(zone, with);
                     });
}

GainDecision CertifiedGainPolicy::Decide(const model::PlatoonState& zone,
                                         const CertificateModel& model) const {
  const auto start = std::chrono::steady_clock::now();
  const CertifiedGain c = Certify(zone, model);
  GainDecision decision;
  decision.message = c.message;
  decision.source = c.source;
  decision.spread = c.spread;
  switch (c.status) {
    case CertificateStatus::kCertified:
      decision.status = GainStatus::kAssigned;
      break;
    case CertificateStatus::kLeastViolation:
      decision.status = GainStatus::kLeastViolation;
      break;
    case CertificateStatus::kInvalidInput:
      decision.status = GainStatus::kInvalidInput;
      decision.compute_time_s = SecondsSince(start);
      return decision;
  }
  decision.within_bounds =
      c.status == CertificateStatus::kCertified || c.cut_loop.has_value();
  decision.mu = Eigen::VectorXd::Constant(zone.position_m.size(), c.mu);
  decision.compute_time_s = SecondsSince(start);
  return decision;
}

std::unique_ptr<GainPolicy> MakeGainPolicy(const GainPolicyParams& params,
                                           const model::ControllerParams& controller,
                                           const model::HorizonOptions& horizon,
                                           const model::AccelBounds& bounds,
                                           const model::OptimizerOptions& options) {
  switch (params.policy) {
    case GainPolicyKind::kFixed:
      return std::make_unique<FixedGainPolicy>(params.fixed_mu);
    case GainPolicyKind::kOptimal:
      return std::make_unique<OptimizerGainPolicy>(controller, horizon, bounds, options,
                                                   params.comfort_mps2);
    case GainPolicyKind::kLearned:
    case GainPolicyKind::kLearnedRaw:
      break;  // Needs the network's weights, which this layer does not read.
  }
  return nullptr;
}

}  // namespace mergemu::coordinator
