#include "mergemu/coordinator/gain_policy.hpp"

#include <chrono>
#include <limits>
#include <stdexcept>

#include "mergemu/model/optimizer.hpp"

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

GainDecision OptimizerGainPolicy::Assign(const model::PlatoonState& zone) const {
  const auto start = std::chrono::steady_clock::now();
  GainDecision decision;
  if (zone.position_m.size() == 0) {
    decision.message = "the control zone holds no vehicle";
    return decision;
  }
  const model::MuSearchResult r = model::OptimizeMu(controller_, horizon_, bounds_, options_, zone);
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
  decision.mu = Eigen::VectorXd::Constant(zone.position_m.size(), r.best.mu);
  return decision;
}

CertifiedGainPolicy::CertifiedGainPolicy(std::unique_ptr<GainPolicy> proposer,
                                         const CertificateModel& model)
    : proposer_(std::move(proposer)), model_(model) {
  if (!proposer_) throw std::invalid_argument("CertifiedGainPolicy: no proposer");
}

CertifiedGain CertifiedGainPolicy::Certify(const model::PlatoonState& zone) const {
  const GainDecision proposal = proposer_->Assign(zone);
  const bool proposed = proposal.status == GainStatus::kAssigned && proposal.mu.size() > 0;
  return CertifyGain(model_, zone,
                     proposed ? proposal.mu(0) : std::numeric_limits<double>::quiet_NaN(),
                     proposed ? proposal.spread : 0.0);
}

GainDecision CertifiedGainPolicy::Assign(const model::PlatoonState& zone) const {
  const auto start = std::chrono::steady_clock::now();
  const CertifiedGain c = Certify(zone);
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
      return std::make_unique<OptimizerGainPolicy>(controller, horizon, bounds, options);
    case GainPolicyKind::kLearned:
    case GainPolicyKind::kLearnedRaw:
      break;  // Needs the network's weights, which this layer does not read.
  }
  return nullptr;
}

}  // namespace mergemu::coordinator
