#include "mergemu/coordinator/params.hpp"

#include <cmath>
#include <sstream>

#include "mergemu/model/field_error.hpp"

namespace mergemu::coordinator {
namespace {

bool Fail(std::string* message, const std::string& field, double value,
          const std::string& expected) {
  return model::FailField(message, field, value, expected);
}

bool Finite(double v) { return std::isfinite(v); }

// Runs a section's IsValid and prefixes its message with the section's name.
template <typename T>
bool Section(const T& section, const char* name, std::string* message) {
  if (section.IsValid(message)) return true;
  if (message != nullptr) *message = std::string(name) + "." + *message;
  return false;
}

}  // namespace

bool PlannerParams::IsValid(std::string* message) const {
  if (!Finite(standstill_gap_m) || standstill_gap_m < 0.0) {
    return Fail(message, "standstill_gap_m", standstill_gap_m, "a finite value >= 0");
  }
  if (!Finite(time_headway_s) || time_headway_s < 0.0) {
    return Fail(message, "time_headway_s", time_headway_s, "a finite value >= 0");
  }
  if (!Finite(min_time_gap_s) || min_time_gap_s <= 0.0) {
    return Fail(message, "min_time_gap_s", min_time_gap_s, "a finite value > 0");
  }
  if (!Finite(min_speed_mps) || min_speed_mps < 0.0) {
    return Fail(message, "min_speed_mps", min_speed_mps, "a finite value >= 0");
  }
  if (!Finite(max_speed_mps) || max_speed_mps <= min_speed_mps) {
    return Fail(message, "max_speed_mps", max_speed_mps, "a finite value > min_speed_mps");
  }
  if (!Finite(min_accel_mps2) || min_accel_mps2 >= 0.0) {
    return Fail(message, "min_accel_mps2", min_accel_mps2, "a finite value < 0");
  }
  if (!Finite(max_accel_mps2) || max_accel_mps2 <= 0.0) {
    return Fail(message, "max_accel_mps2", max_accel_mps2, "a finite value > 0");
  }
  if (!Finite(ramp_zone_length_m) || ramp_zone_length_m < 0.0) {
    return Fail(message, "ramp_zone_length_m", ramp_zone_length_m, "a finite value >= 0");
  }
  if (!Finite(tolerance_s) || tolerance_s < 1e-9 || tolerance_s > 0.1) {
    return Fail(message, "tolerance_s", tolerance_s, "a value in [1e-9, 0.1]");
  }
  if (!Finite(scan_step_s) || scan_step_s < tolerance_s || scan_step_s > 1.0) {
    return Fail(message, "scan_step_s", scan_step_s, "a value in [tolerance_s, 1]");
  }
  return true;
}

bool ZoneParams::IsValid(std::string* message) const {
  if (!Finite(upstream_m) || upstream_m < 0.0) {
    return Fail(message, "upstream_m", upstream_m, "a finite value >= 0");
  }
  if (!Finite(downstream_m) || downstream_m < 0.0) {
    return Fail(message, "downstream_m", downstream_m, "a finite value >= 0");
  }
  if (max_vehicles < 1 || max_vehicles > 10000) {
    return Fail(message, "max_vehicles", max_vehicles, "an integer in [1, 10000]");
  }
  return true;
}

bool TerminalSpeedPolicy::IsValid(std::string* message) const {
  if (!Finite(uniform_min_mps) || uniform_min_mps <= 0.0) {
    return Fail(message, "uniform_min_mps", uniform_min_mps, "a finite value > 0");
  }
  if (!Finite(fixed_mps) || fixed_mps <= 0.0) {
    return Fail(message, "fixed_mps", fixed_mps, "a finite value > 0");
  }
  return true;
}

bool GainPolicyParams::IsValid(std::string* message) const {
  if (!Finite(fixed_mu) || fixed_mu <= 0.0) {
    return Fail(message, "fixed_mu", fixed_mu, "a finite value > 0");
  }
  if (kind == GainPolicyKind::kLearned && weights_file.empty()) {
    if (message != nullptr) *message = "weights = \"\": expected the network's weights file";
    return false;
  }
  return true;
}

bool CoordinatorParams::IsValid(std::string* message) const {
  if (!Section(planner, "planner", message) || !Section(zone, "zone", message) ||
      !Section(terminal_speed, "terminal_speed", message) || !Section(gain, "gain", message) ||
      !Section(prediction, "prediction", message) ||
      !Section(cooperation, "cooperation", message)) {
    return false;
  }
  // A policy that can only produce infeasible terminal speeds is a config error, not a run-time
  // surprise; "match the main road" is checked against v* where the controller is known.
  const double v_min = planner.min_speed_mps;
  const double v_max = planner.max_speed_mps;
  if (terminal_speed.mode == TerminalSpeedMode::kUniform &&
      (terminal_speed.uniform_min_mps <= v_min || terminal_speed.uniform_min_mps >= v_max)) {
    return Fail(message, "terminal_speed.uniform_min_mps", terminal_speed.uniform_min_mps,
                "a value in (planner.min_speed_mps, planner.max_speed_mps)");
  }
  if (terminal_speed.mode == TerminalSpeedMode::kFixed &&
      (terminal_speed.fixed_mps <= v_min || terminal_speed.fixed_mps > v_max)) {
    return Fail(message, "terminal_speed.fixed_mps", terminal_speed.fixed_mps,
                "a value in (planner.min_speed_mps, planner.max_speed_mps]");
  }
  return true;
}

const char* ToString(TerminalSpeedMode mode) {
  switch (mode) {
    case TerminalSpeedMode::kUniform:
      return "uniform";
    case TerminalSpeedMode::kFixed:
      return "fixed";
    case TerminalSpeedMode::kMatchMainRoad:
      return "match_main_road";
  }
  return "unknown";
}

const char* ToString(GainPolicyKind kind) {
  switch (kind) {
    case GainPolicyKind::kFixed:
      return "fixed";
    case GainPolicyKind::kLearned:
      return "learned";
    case GainPolicyKind::kOptimal:
      return "optimal";
  }
  return "unknown";
}

}  // namespace mergemu::coordinator
