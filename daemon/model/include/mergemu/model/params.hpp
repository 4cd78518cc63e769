// Parameter structs of the pure model, SI units in the names, defaults in one place.
//
// Defaults are the seed's Section 4 values (Tzortzoglou, Theodosis, Malikopoulos; after
// Karafyllis, Theodosis, Papageorgiou 2022): L = 5 m, lambda = 20 m, v* = 30 m/s,
// v_max = 35 m/s, eps = 0.2, acceleration bounds [-4, 3.5] m/s^2, mu in (0, 2].
#pragma once

#include <algorithm>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"

namespace mergemu::model {

// The fixed gain of Karafyllis et al. (2022), the seed's baseline.
inline constexpr double kBaselineMu = 0.5;

// The bidirectional cruise controller of seed eqs. (2)-(5), (11).
struct ControllerParams {
  double min_spacing_m{5.0};         // L: spacing below which vehicles overlap.
  double interaction_range_m{20.0};  // lambda: V(s) = 0 for s >= lambda.
  double desired_speed_mps{30.0};    // v*, in (0, v_max).
  double max_speed_mps{35.0};        // v_max.
  double smoothing_mps2{0.2};        // epsilon of f(x); x is an acceleration, so m/s^2.

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(min_spacing_m));
    a->Visit(MERGEMU_NVP(interaction_range_m));
    a->Visit(MERGEMU_NVP(desired_speed_mps));
    a->Visit(MERGEMU_NVP(max_speed_mps));
    a->Visit(MERGEMU_NVP(smoothing_mps2));
  }
  // Nothing when every value is usable; otherwise the first bad field.
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// How J = integral of sum_i F_i^2 dt is accumulated over the RK4 grid.
enum class CostRule {
  // J carried as an extra RK4 state, J' = sum_i F_i^2, from the stages' forces: fourth order,
  // so J matches the sparse-traffic closed form to ~1e-9 where the trapezoid rule errs by
  // (2 k dt)^2 / 12 (1.4e-4 relative at mu = 2, dt = 0.01 s).
  kRk4,
  // The reference numerics (docs/model.md, reading of the seed, item 6): trapezoid over the grid.
  kTrapezoid,
};

inline constexpr common::EnumName<CostRule> kCostRuleNames[] = {
    {CostRule::kRk4, "rk4"}, {CostRule::kTrapezoid, "trapezoid"}};
constexpr std::span<const common::EnumName<CostRule>> EnumNames(CostRule) { return kCostRuleNames; }
[[nodiscard]] const char* ToString(CostRule rule);

// How the closed loop is integrated over [0, horizon_s] (docs/model.md, Numerics).
enum class IntegratorKind {
  // The reference: classical RK4 at the fixed step time_step_s, J by cost_rule, the bounds
  // checked at every grid point.
  kRk4Fixed,
  // Dormand-Prince 5(4) with error control and its continuous extension (Hairer, Norsett,
  // Wanner, Solving ODEs I, II.5-6), J carried as an extra state, the bounds checked at the
  // steps and at the true peaks between them, and the closed form once every spacing stays
  // >= lambda for the rest of the horizon. cost_rule does not apply.
  kDopri5,
};

// Config spelling: "rk4_fixed", "dopri5".
inline constexpr common::EnumName<IntegratorKind> kIntegratorNames[] = {
    {IntegratorKind::kRk4Fixed, "rk4_fixed"}, {IntegratorKind::kDopri5, "dopri5"}};
constexpr std::span<const common::EnumName<IntegratorKind>> EnumNames(IntegratorKind) {
  return kIntegratorNames;
}
[[nodiscard]] const char* ToString(IntegratorKind kind);
// False (out untouched) for any other name.
[[nodiscard]] bool ParseIntegrator(std::string_view name, IntegratorKind& out);

// Integration of the closed loop over [0, horizon_s].
struct HorizonOptions {
  double horizon_s{20.0};    // t_e - t_s of seed eq. (8), with t_s = 0.
  double time_step_s{0.01};  // RK4 step; dopri5's first step and recorded-trajectory spacing.
  IntegratorKind integrator{IntegratorKind::kDopri5};
  CostRule cost_rule{CostRule::kRk4};
  // A step whose RK4 stages would leave the state space (seed eq. (7)) is split in two,
  // at most this many times in a row, before the run is reported as having left it (dopri5:
  // a step shorter than time_step_s / 2^max_step_halvings).
  int max_step_halvings{20};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(horizon_s));
    a->Visit(MERGEMU_NVP(time_step_s));
    a->Visit(MERGEMU_NVP(integrator));
    a->Visit(MERGEMU_NVP(cost_rule));
    a->Visit(MERGEMU_NVP(max_step_halvings));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// Constraint of seed eq. (8) on every F_i(t) in the horizon: min_mps2 <= F_i(t) <= max_mps2.
// One vehicle of a zone may be held to a tighter comfort bound besides,
// max(min_mps2, -comfort_mps2) <= F_c(t) <= min(max_mps2, comfort_mps2) for c = comfort_vehicle
// (the merged vehicle; coordinator.gain.comfort_mps2). The two comfort fields are set per zone
// by the gain policy, not read from the config section: Serialize lists only the bounds.
struct AccelBounds {
  double min_mps2{-4.0};
  double max_mps2{3.5};
  int comfort_vehicle{-1};  // Index into the zone, leader first; -1: no comfort bound.
  double comfort_mps2{std::numeric_limits<double>::infinity()};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(min_mps2));
    a->Visit(MERGEMU_NVP(max_mps2));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
  [[nodiscard]] bool HasComfort() const { return comfort_vehicle >= 0; }
  // Vehicle i's own bounds (m/s^2).
  [[nodiscard]] double MinFor(long i) const {
    return i == comfort_vehicle ? std::max(min_mps2, -comfort_mps2) : min_mps2;
  }
  [[nodiscard]] double MaxFor(long i) const {
    return i == comfort_vehicle ? std::min(max_mps2, comfort_mps2) : max_mps2;
  }
};

// What the search returns where no mu in [mu_min, mu_max] meets the acceleration bounds.
enum class InfeasibleRule {
  // Seed Remark 2: the mu of least violation max(0, max F - a_max) + max(0, a_min - min F).
  kLeastViolation,
  // The mu that minimises J of the loop that cuts every command to the bounds (closed_loop.hpp,
  // command_cut), over the gains whose cut loop stays in the state space: the loop the daemon
  // runs with cooperation on (docs/model.md, "The loop's cuts").
  kCutLoop,
};
// Config spelling: "least_violation", "cut_loop".
inline constexpr common::EnumName<InfeasibleRule> kInfeasibleRuleNames[] = {
    {InfeasibleRule::kLeastViolation, "least_violation"}, {InfeasibleRule::kCutLoop, "cut_loop"}};
constexpr std::span<const common::EnumName<InfeasibleRule>> EnumNames(InfeasibleRule) {
  return kInfeasibleRuleNames;
}
[[nodiscard]] const char* ToString(InfeasibleRule rule);

// The 1-D search of seed eq. (8): a grid over [mu_min, mu_max], then Brent.
struct OptimizerOptions {
  double mu_min{0.05};  // The seed's open bound 0 < mu needs a positive floor in practice.
  double mu_max{2.0};
  int grid_points{40};
  int brent_max_iterations{40};
  // Brent stops at a relative width of about 2^(1 - bits): 14 puts mu within about 1e-4 of the
  // minimiser, where J is flat to far below the 1e-3 its callers resolve (docs/model.md).
  int brent_bits{14};
  InfeasibleRule infeasible_rule{InfeasibleRule::kLeastViolation};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(mu_min));
    a->Visit(MERGEMU_NVP(mu_max));
    a->Visit(MERGEMU_NVP(grid_points));
    a->Visit(MERGEMU_NVP(brent_max_iterations));
    a->Visit(MERGEMU_NVP(brent_bits));
    a->Visit(MERGEMU_NVP(infeasible_rule));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

}  // namespace mergemu::model
