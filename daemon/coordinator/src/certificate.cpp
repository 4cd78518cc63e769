#include "mergemu/coordinator/certificate.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "mergemu/model/start_gains.hpp"

namespace mergemu::coordinator {

const char* ToString(GainSource source) {
  const char* name = common::NameOf(source);
  return name != nullptr ? name : "unknown";
}

std::optional<common::FieldError> CertificateParams::Validate() const {
  if (!std::isfinite(baseline_mu) || baseline_mu <= 0.0) {
    return common::Invalid("baseline_mu", baseline_mu, "a finite value > 0");
  }
  if (!std::isfinite(refine_half_width) || refine_half_width <= 0.0) {
    return common::Invalid("refine_half_width", refine_half_width, "a finite value > 0");
  }
  if (refine_iterations < 0 || refine_iterations > 100) {
    return common::Invalid("refine_iterations", refine_iterations, "an integer in [0, 100]");
  }
  if (refine_bits < 4 || refine_bits > 53) {
    return common::Invalid("refine_bits", refine_bits, "an integer in [4, 53]");
  }
  if (!std::isfinite(doubt_spread) || doubt_spread < 0.0) {
    return common::Invalid("doubt_spread", doubt_spread, "a finite value >= 0");
  }
  return std::nullopt;
}

namespace {

// The search's own order (model/optimizer.cpp): feasible before infeasible, then J among
// feasible evaluations, the violation (then J) among infeasible ones.
bool Better(const model::CostEvaluation& a, const model::CostEvaluation& b) {
  if (a.feasible != b.feasible) return a.feasible;
  if (a.feasible) return a.cost < b.cost;
  if (a.violation_mps2 != b.violation_mps2) return a.violation_mps2 < b.violation_mps2;
  return a.cost < b.cost;
}

// A candidate is kept when it meets the bounds and costs no more than the baseline (or the
// baseline breaks them). An infeasible candidate is never kept before the full search has said
// that no mu meets the bounds.
bool Certifies(const model::CostEvaluation& candidate, const model::CostEvaluation& baseline) {
  return candidate.feasible && (!baseline.feasible || candidate.cost <= baseline.cost);
}

std::string InvalidModel(const CertificateModel& m) {
  for (const auto& error : {m.controller.Validate(), m.horizon.Validate(), m.bounds.Validate(),
                            m.options.Validate(), m.certificate.Validate()}) {
    if (error) return error->Message();
  }
  const double mu0 = m.certificate.baseline_mu;
  if (mu0 < m.options.mu_min || mu0 > m.options.mu_max) {
    return common::Invalid("baseline_mu", mu0,
                           "a gain in [mu_min, mu_max] = [" +
                               common::FormatNumber(m.options.mu_min) + ", " +
                               common::FormatNumber(m.options.mu_max) + "]")
        .Message();
  }
  return "";
}

void Take(CertifiedGain& out, GainSource source, const model::CostEvaluation& e) {
  out.source = source;
  out.mu = e.mu;
  out.at_mu = e;
  out.status = e.feasible ? CertificateStatus::kCertified : CertificateStatus::kLeastViolation;
}

// The local search around the proposal, with the certificate's few Brent steps.
model::MuSearchResult Refine(const CertificateModel& m, const model::PlatoonState& zone,
                             double start) {
  model::OptimizerOptions local = m.options;
  local.brent_max_iterations = m.certificate.refine_iterations;
  local.brent_bits = m.certificate.refine_bits;
  return model::OptimizeMuNear(m.controller, m.horizon, m.bounds, local, zone, start,
                               m.certificate.refine_half_width);
}

double ClosedForms(const CertificateModel& m, const model::PlatoonState& zone,
                   const model::GainInterval& start_gains, double mu) {
  return model::ClosedFormGain(m.controller, m.horizon.horizon_s, m.options.mu_min,
                               m.options.mu_max, start_gains, zone, mu);
}

// One decision's inputs; each step below returns true once it has decided `out`.
struct Decision {
  const CertificateModel& m;
  const model::PlatoonState& zone;
  double proposed_mu;
  model::GainInterval start_gains;
  // The proposal after the closed forms (model::ClosedFormGain): capped at the best decoupled
  // gain, then moved into the gains that meet the bounds at t = 0.
  double moved_mu;
  CertifiedGain& out;

  model::CostEvaluation EvaluateAt(double mu) const {
    if (mu == m.certificate.baseline_mu) return out.at_baseline;
    ++out.evaluations;
    return model::EvaluateCost(m.controller, m.horizon, m.bounds, zone, mu);
  }
  bool Keep(GainSource source, const model::CostEvaluation& e) const {
    if (!Certifies(e, out.at_baseline)) return false;
    Take(out, source, e);
    return true;
  }

  // A zone that stays decoupled has its optimum at mu_min in closed form: no search, and no
  // network, can do better.
  bool ClosedForm() const {
    return model::DecoupledOverHorizon(m.controller, m.horizon.horizon_s, m.options.mu_min,
                                       zone) &&
           Keep(GainSource::kClosedForm, EvaluateAt(m.options.mu_min));
  }
  // The proposal after the closed forms: no decoupled gain above the best one does better, and
  // any gain outside the start's interval breaks the bounds at once (model/start_gains.hpp).
  // One that is not a gain is never evaluated as it is. In doubt, the local search's answer is
  // kept where it ranks above the proposal's.
  bool Proposal() const {
    if (!InRange()) return false;
    const model::CostEvaluation at_proposal = EvaluateAt(moved_mu);
    if (out.in_doubt && !out.start_infeasible) {
      const std::optional<model::CostEvaluation> local = SearchLocally();
      if (local && Certifies(*local, out.at_baseline) &&
          (!Certifies(at_proposal, out.at_baseline) || Better(*local, at_proposal))) {
        Take(out, GainSource::kRefined, *local);
        return true;
      }
    }
    return Keep(GainSource::kNetwork, at_proposal);
  }
  // Skipped where no gain meets the bounds at t = 0 (it keeps feasible gains only), and where
  // the proposal's doubt has already run it.
  bool LocalSearch() const {
    if (out.start_infeasible || (out.in_doubt && InRange())) return false;
    const std::optional<model::CostEvaluation> local = SearchLocally();
    return local && Keep(GainSource::kRefined, *local);
  }
  bool InRange() const {
    return std::isfinite(proposed_mu) && proposed_mu >= m.options.mu_min &&
           proposed_mu <= m.options.mu_max;
  }
  double Clamped() const {
    return std::isnan(proposed_mu) ? m.certificate.baseline_mu
                                   : std::clamp(proposed_mu, m.options.mu_min, m.options.mu_max);
  }
  // The bracketed search from the proposal after the closed forms (clamped first, or mu_0
  // when it is not a number); empty when the search refuses the zone.
  std::optional<model::CostEvaluation> SearchLocally() const {
    const double start = InRange() ? moved_mu : ClosedForms(m, zone, start_gains, Clamped());
    const model::MuSearchResult local = Refine(m, zone, start);
    out.evaluations += local.evaluations;
    if (local.status == model::MuStatus::kInvalidInput) return std::nullopt;
    return local.best;
  }
  // The optimiser's answer when it ranks above the baseline, else the baseline. With the
  // cut-loop rule the full search's answer minimises the cut loop's J over the whole range,
  // the baseline included, so it is taken as it is.
  void FullSearch() const {
    const model::MuSearchResult full =
        model::OptimizeMu(m.controller, m.horizon, m.bounds, m.options, zone);
    out.evaluations += full.evaluations;
    if (full.status != model::MuStatus::kInvalidInput &&
        (full.cut_loop || Better(full.best, out.at_baseline))) {
      Take(out, GainSource::kOptimiser, full.best);
      out.cut_loop = full.cut_loop;
    } else {
      Take(out, GainSource::kBaseline, out.at_baseline);
    }
    if (out.status == CertificateStatus::kLeastViolation) {
      out.message = full.cut_loop && out.source == GainSource::kOptimiser
                        ? full.message
                        : "no mu in [mu_min, mu_max] keeps every acceleration within the "
                          "bounds; mu minimises the violation";
    }
  }
};

}  // namespace

CertifiedGain CertifyGain(const CertificateModel& m, const model::PlatoonState& zone,
                          double proposed_mu, double spread) {
  CertifiedGain out;
  out.proposed_mu = proposed_mu;
  out.spread = spread;
  out.in_doubt = !(spread <= m.certificate.doubt_spread);
  out.message = InvalidModel(m);
  if (!out.message.empty()) return out;
  if (const model::StateProblem problem = model::CheckState(m.controller, zone); !problem.Ok()) {
    out.message = problem.field + ": expected " + problem.expected;
    return out;
  }
  out.at_baseline =
      model::EvaluateCost(m.controller, m.horizon, m.bounds, zone, m.certificate.baseline_mu);
  out.evaluations = 1;
  const model::GainInterval start_gains = model::StartFeasibleGains(
      m.controller, m.bounds, m.options.mu_min, m.options.mu_max, zone);
  out.start_infeasible = start_gains.Empty();
  const Decision d{m, zone, proposed_mu, start_gains,
                   ClosedForms(m, zone, start_gains, proposed_mu), out};
  if (d.ClosedForm() || d.Proposal() || d.LocalSearch()) return out;
  d.FullSearch();
  return out;
}

}  // namespace mergemu::coordinator
