#include "mergemu/coordinator/params.hpp"

#include <cmath>

namespace mergemu::coordinator {
namespace {

bool Finite(double v) { return std::isfinite(v); }

}  // namespace

std::optional<common::FieldError> PlannerParams::Validate() const {
  if (!Finite(standstill_gap_m) || standstill_gap_m < 0.0) {
    return common::Invalid("standstill_gap_m", standstill_gap_m, "a finite value >= 0");
  }
  if (!Finite(time_headway_s) || time_headway_s < 0.0) {
    return common::Invalid("time_headway_s", time_headway_s, "a finite value >= 0");
  }
  if (!Finite(min_time_gap_s) || min_time_gap_s <= 0.0) {
    return common::Invalid("min_time_gap_s", min_time_gap_s, "a finite value > 0");
  }
  if (!Finite(min_speed_mps) || min_speed_mps < 0.0) {
    return common::Invalid("min_speed_mps", min_speed_mps, "a finite value >= 0");
  }
  if (!Finite(max_speed_mps) || max_speed_mps <= min_speed_mps) {
    return common::Invalid("max_speed_mps", max_speed_mps, "a finite value > min_speed_mps");
  }
  if (!Finite(min_accel_mps2) || min_accel_mps2 >= 0.0) {
    return common::Invalid("min_accel_mps2", min_accel_mps2, "a finite value < 0");
  }
  if (!Finite(max_accel_mps2) || max_accel_mps2 <= 0.0) {
    return common::Invalid("max_accel_mps2", max_accel_mps2, "a finite value > 0");
  }
  if (!Finite(ramp_zone_length_m) || ramp_zone_length_m < 0.0) {
    return common::Invalid("ramp_zone_length_m", ramp_zone_length_m, "a finite value >= 0");
  }
  if (!Finite(tolerance_s) || tolerance_s < 1e-9 || tolerance_s > 0.1) {
    return common::Invalid("tolerance_s", tolerance_s, "a value in [1e-9, 0.1]");
  }
  if (!Finite(scan_step_s) || scan_step_s < tolerance_s || scan_step_s > 1.0) {
    return common::Invalid("scan_step_s", scan_step_s, "a value in [tolerance_s, 1]");
  }
  return std::nullopt;
}

std::optional<common::FieldError> ZoneParams::Validate() const {
  if (!Finite(upstream_m) || upstream_m < 0.0) {
    return common::Invalid("upstream_m", upstream_m, "a finite value >= 0");
  }
  if (!Finite(downstream_m) || downstream_m < 0.0) {
    return common::Invalid("downstream_m", downstream_m, "a finite value >= 0");
  }
  if (max_vehicles < 1 || max_vehicles > 10000) {
    return common::Invalid("max_vehicles", max_vehicles, "an integer in [1, 10000]");
  }
  return std::nullopt;
}

std::optional<common::FieldError> TerminalSpeedPolicy::Validate() const {
  if (!Finite(uniform_min_mps) || uniform_min_mps <= 0.0) {
    return common::Invalid("uniform_min_mps", uniform_min_mps, "a finite value > 0");
  }
  if (!Finite(fixed_mps) || fixed_mps <= 0.0) {
    return common::Invalid("fixed_mps", fixed_mps, "a finite value > 0");
  }
  return std::nullopt;
}

std::optional<common::FieldError> GainPolicyParams::Validate() const {
  if (!Finite(fixed_mu) || fixed_mu <= 0.0) {
    return common::Invalid("fixed_mu", fixed_mu, "a finite value > 0");
  }
  if ((policy == GainPolicyKind::kLearned || policy == GainPolicyKind::kLearnedRaw) &&
      weights.empty()) {
    return common::Invalid("weights", weights, "the network's weights file (policy learned)");
  }
  if (!Finite(comfort_mps2) || comfort_mps2 < 0.0) {
    return common::Invalid("comfort_mps2", comfort_mps2, "a finite value >= 0 (0: none)");
  }
  return common::Within("certificate", certificate.Validate());
}

std::optional<common::FieldError> CoordinatorParams::Validate() const {
  for (const auto& error :
       {common::Within("planner", planner.Validate()), common::Within("zone", zone.Validate()),
        common::Within("terminal_speed", terminal_speed.Validate()),
        common::Within("gain", gain.Validate()),
        common::Within("prediction", prediction.Validate()),
        common::Within("cooperation", cooperation.Validate())}) {
    if (error) return error;
  }
  // A policy that can only produce infeasible terminal speeds is a config error, not a run-time
  // surprise; "match the main road" is checked against v* where the controller is known.
  const double v_min = planner.min_speed_mps;
  const double v_max = planner.max_speed_mps;
  if (terminal_speed.policy == TerminalSpeedMode::kUniform &&
      (terminal_speed.uniform_min_mps <= v_min || terminal_speed.uniform_min_mps >= v_max)) {
    return common::Invalid("terminal_speed.uniform_min_mps", terminal_speed.uniform_min_mps,
                           "a value in (planner.min_speed_mps, planner.max_speed_mps)");
  }
  if (terminal_speed.policy == TerminalSpeedMode::kFixed &&
      (terminal_speed.fixed_mps <= v_min || terminal_speed.fixed_mps > v_max)) {
    return common::Invalid("terminal_speed.fixed_mps", terminal_speed.fixed_mps,
                           "a value in (planner.min_speed_mps, planner.max_speed_mps]");
  }
  return std::nullopt;
}

const char* ToString(TerminalSpeedMode mode) {
  const char* name = common::NameOf(mode);
  return name != nullptr ? name : "unknown";
}

const char* ToString(GainPolicyKind kind) {
  const char* name = common::NameOf(kind);
  return name != nullptr ? name : "unknown";
}

}  // namespace mergemu::coordinator
