// The certificate of a proposed gain (docs/network.md, "The certificate"): before a proposed mu
// (the network's, seed Section 3.2) is used for a zone, the model checks it against the fixed
// baseline's mu_0 (Karafyllis et al. 2022: 0.5) on the cost of seed eq. (8),
//
//   J(mu) = integral_0^T sum_i F_i(t)^2 dt  subject to  a_min <= F_i(t) <= a_max,
//
// and the proposal is kept only when it meets the bounds and J(mu) <= J(mu_0) (or mu_0 breaks
// the bounds). In a zone that stays decoupled over the horizon (model::DecoupledOverHorizon) the
// optimum is mu_min in closed form, and mu_min is taken when it meets the bounds, whatever the
// proposal. The proposal is first moved by the closed forms (model::ClosedFormGain): above the
// best gain at which the zone stays decoupled it becomes that gain (J grows with mu over the
// decoupled gains, so none of them does better), and then it is moved to the nearest gain that
// meets the bounds at t = 0 (model::StartFeasibleGains: F_i(0) is affine in mu, so those gains
// form an interval; any other gain breaks the bounds at once). Otherwise a bracketed search around
// the proposal (model::OptimizeMuNear, a few Brent steps; skipped where no gain meets the bounds
// at t = 0) is tried, then the full search (model::OptimizeMu), and the baseline when the search
// finds nothing better. A proposal in doubt (an ensemble whose members' gains spread by more than
// doubt_spread, net/mu_ensemble.hpp) gets the bracketed search even when it certifies, and the
// better of the two is kept: the spread marks the zones where the network is often far off. So the
// answer is never worse than mu_0 in the search's own order (feasible before infeasible; J among
// feasible gains; the violation among infeasible ones), and it breaks the bounds only where the
// full search found no mu in [mu_min, mu_max] meeting them.
// Pure: plain structs and Eigen types.
#pragma once

#include <optional>
#include <span>
#include <string>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

// How a zone's gain was decided. kNetwork, kRefined, kOptimiser and kBaseline are the
// certificate's outcomes; kFixed is the fixed policy's gain; an uncertified network's gain is
// kNetwork and the optimal policy's kOptimiser.
enum class GainSource {
  kNone,       // No gain was decided (invalid input).
  kNetwork,    // The proposal itself.
  kRefined,    // The bracketed search around the proposal.
  kOptimiser,  // The full search of seed eq. (8).
  kBaseline,   // The baseline's mu_0.
  kFixed,      // A fixed gain, not certified.
  kClosedForm,  // mu_min in a zone that stays decoupled, where it is the optimum in closed form.
};

inline constexpr common::EnumName<GainSource> kGainSourceNames[] = {
    {GainSource::kNone, "none"},         {GainSource::kNetwork, "network"},
    {GainSource::kRefined, "refined"},   {GainSource::kOptimiser, "optimiser"},
    {GainSource::kBaseline, "baseline"}, {GainSource::kFixed, "fixed"},
    {GainSource::kClosedForm, "closed_form"}};
constexpr std::span<const common::EnumName<GainSource>> EnumNames(GainSource) {
  return kGainSourceNames;
}
[[nodiscard]] const char* ToString(GainSource source);

// Config "coordinator.gain.certificate".
struct CertificateParams {
  double baseline_mu{model::kBaselineMu};  // mu_0, in [mu_min, mu_max].
  // The bracket of the local search: [mu - half_width, mu + half_width] clipped to
  // [mu_min, mu_max].
  double refine_half_width{0.15};
  // Brent steps of the local search (each one closed-loop run), and its relative width
  // 2^(1 - bits).
  int refine_iterations{6};
  int refine_bits{10};
  // A proposal whose spread (max ln mu_k - min ln mu_k over an ensemble's members) exceeds
  // this is refined even when it certifies. 0 refines every proposal with a spread; a single
  // network's spread is 0, so it is never in doubt.
  double doubt_spread{0.2};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(baseline_mu));
    a->Visit(MERGEMU_NVP(refine_half_width));
    a->Visit(MERGEMU_NVP(refine_iterations));
    a->Visit(MERGEMU_NVP(refine_bits));
    a->Visit(MERGEMU_NVP(doubt_spread));
  }
  // The first bad field. baseline_mu is checked against [mu_min, mu_max] where the optimiser's
  // options are known (CertifyGain, and the run's setup).
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// The model the certificate evaluates with: the optimiser's own sections.
struct CertificateModel {
  model::ControllerParams controller;
  model::HorizonOptions horizon;
  model::AccelBounds bounds;
  model::OptimizerOptions options;
  CertificateParams certificate;
};

enum class CertificateStatus {
  kCertified,       // `mu` meets the acceleration bounds and is no worse than the baseline.
  kLeastViolation,  // No mu in [mu_min, mu_max] met the bounds in the full search; `mu` is the
                    // least violation of the candidates (seed Remark 2), or with the cut-loop
                    // rule the full search's minimiser of the cut loop's J.
  kInvalidInput,    // The zone or the parameters were unusable; see the message.
};

struct CertifiedGain {
  CertificateStatus status{CertificateStatus::kInvalidInput};
  std::string message;
  GainSource source{GainSource::kNone};
  double mu{0.0};
  double proposed_mu{0.0};  // The proposal as given (`mu` is moved by the closed forms,
                            // model::ClosedFormGain, before it is evaluated).
  // No gain of [mu_min, mu_max] meets the bounds at t = 0 (model::StartFeasibleGains): the
  // local search was skipped.
  bool start_infeasible{false};
  double spread{0.0};     // The proposal's spread, as given.
  bool in_doubt{false};   // spread > doubt_spread: the bracketed search ran whatever the proposal.
  model::CostEvaluation at_mu;
  model::CostEvaluation at_baseline;
  // The full search's answer under the cut-loop rule (model::MuSearchResult::cut_loop), when
  // it was taken: the cut loop at mu, within the bounds by construction.
  std::optional<model::CostEvaluation> cut_loop;
  int evaluations{0};  // Closed-loop runs spent, both first ones included.
};

// Certifies `proposed_mu` for `zone` (seed eq. (7)'s state space; one uniform gain). A proposal
// that is not finite or lies outside [mu_min, mu_max] is never kept as it is: the local search
// starts from it clamped (or from mu_0 when it is not a number). `spread` is the proposer's
// doubt (GainDecision::spread); a spread that is not a number counts as doubt.
[[nodiscard]] CertifiedGain CertifyGain(const CertificateModel& m, const model::PlatoonState& zone,
                                        double proposed_mu, double spread = 0.0);

}  // namespace mergemu::coordinator
