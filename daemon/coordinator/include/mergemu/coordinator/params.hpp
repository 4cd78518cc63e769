// Parameter structs of the on-ramp coordinator (seed Section 5), SI units in the names, defaults
// in one place. The acceleration bounds and v_max are the seed's (-4 and 3.5 m/s^2, 35 m/s); the
// seed gives no values for s_bar, rho, t_min, v_min or the zone lengths, so those defaults are
// this project's assumptions (docs/coordinator.md says why).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"
#include "mergemu/coordinator/certificate.hpp"
#include "mergemu/coordinator/cooperation_params.hpp"
#include "mergemu/model/params.hpp"

namespace mergemu::coordinator {

// The merge-time problem of seed eq. (optimization problem2).
struct PlannerParams {
  double standstill_gap_m{10.0};  // s_bar of the rear-end constraint x_k - x_i >= s_bar + rho v_i.
  double time_headway_s{1.0};     // rho.
  double min_time_gap_s{2.0};     // t_min of the lateral constraint |t_i^f - t_j^f| >= t_min.
  double min_speed_mps{0.0};      // v_min, strict: v > v_min.
  double max_speed_mps{35.0};     // v_max, v <= v_max.
  double min_accel_mps2{-4.0};    // Lower acceleration bound.
  double max_accel_mps2{3.5};     // Upper acceleration bound.
  // The ramp's control zone: a vehicle is planned when its position is in
  // [-ramp_zone_length_m, 0). Zero is allowed and makes every request infeasible.
  double ramp_zone_length_m{250.0};
  // The merge time is exact to this (s): t_f - tolerance_s is infeasible.
  double tolerance_s{1e-6};
  // Step of the scan for the rear-end constraint inside a window the other constraints allow.
  double scan_step_s{0.01};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(standstill_gap_m));
    a->Visit(MERGEMU_NVP(time_headway_s));
    a->Visit(MERGEMU_NVP(min_time_gap_s));
    a->Visit(MERGEMU_NVP(min_speed_mps));
    a->Visit(MERGEMU_NVP(max_speed_mps));
    a->Visit(MERGEMU_NVP(min_accel_mps2));
    a->Visit(MERGEMU_NVP(max_accel_mps2));
    a->Visit(MERGEMU_NVP(ramp_zone_length_m));
    a->Visit(MERGEMU_NVP(tolerance_s));
    a->Visit(MERGEMU_NVP(scan_step_s));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// The main-road control zone whose vehicles get a new gain when a merge completes (seed Remark 3).
struct ZoneParams {
  double upstream_m{300.0};    // Zone starts this far before the merge point.
  double downstream_m{300.0};  // ... and ends this far past it.
  int max_vehicles{7};         // The nearest this many to the merge point (n = 7 of the network).
  // With cooperation on, the planned ramp vehicles not yet merged are in the zone the gain
  // policies see, each where it is, as the vehicle it will be (zone.hpp, SelectZoneWithPlanned);
  // they get no gain there (theirs is assigned at their own merge).
  bool planned_ramp_vehicles{true};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(upstream_m));
    a->Visit(MERGEMU_NVP(downstream_m));
    a->Visit(MERGEMU_NVP(max_vehicles));
    a->Visit(MERGEMU_NVP(planned_ramp_vehicles));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// How v(t_f) is chosen for each ramp vehicle.
enum class TerminalSpeedMode {
  kUniform,        // Seed Section 5: uniform on [uniform_min_mps, v_max), seeded per vehicle.
  kFixed,          // fixed_mps for every vehicle.
  kMatchMainRoad,  // The main-road controller's v*.
};

inline constexpr common::EnumName<TerminalSpeedMode> kTerminalSpeedModeNames[] = {
    {TerminalSpeedMode::kUniform, "uniform"},
    {TerminalSpeedMode::kFixed, "fixed"},
    {TerminalSpeedMode::kMatchMainRoad, "match_main_road"}};
constexpr std::span<const common::EnumName<TerminalSpeedMode>> EnumNames(TerminalSpeedMode) {
  return kTerminalSpeedModeNames;
}

struct TerminalSpeedPolicy {
  TerminalSpeedMode policy{TerminalSpeedMode::kUniform};
  double uniform_min_mps{23.0};
  double fixed_mps{30.0};
  std::uint64_t seed{1};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(policy));
    a->Visit(MERGEMU_NVP(uniform_min_mps));
    a->Visit(MERGEMU_NVP(fixed_mps));
    a->Visit(MERGEMU_NVP(seed));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

enum class GainPolicyKind {
  kFixed,       // fixed_mu for every vehicle in the zone (Karafyllis et al. 2022: 0.5).
  kLearned,     // The mu network of seed Section 3.2 (weights), built by the caller, with the
                // certificate at every merge (certificate.hpp).
  kOptimal,     // model::OptimizeMu on the zone's state (seed eq. 8), online.
  kLearnedRaw,  // The network's mu as it is, uncertified.
};

inline constexpr common::EnumName<GainPolicyKind> kGainPolicyKindNames[] = {
    {GainPolicyKind::kFixed, "fixed"},
    {GainPolicyKind::kLearned, "learned"},
    {GainPolicyKind::kOptimal, "optimal"},
    {GainPolicyKind::kLearnedRaw, "learned-raw"}};
constexpr std::span<const common::EnumName<GainPolicyKind>> EnumNames(GainPolicyKind) {
  return kGainPolicyKindNames;
}

// The one place a run's gain policy is chosen (config "coordinator.gain"; `mergemu run
// --policy`, `--mu` and `--weights` override it).
struct GainPolicyParams {
  GainPolicyKind policy{GainPolicyKind::kLearned};
  double fixed_mu{model::kBaselineMu};
  // The network's weights file; a relative path is taken from the config file's directory
  // first, then the working directory.
  std::string weights{"net/weights/mu_net.json"};
  // The learned policy's check of the network's mu at every merge.
  CertificateParams certificate;
  // The merged vehicle's comfort bound (m/s^2; 0: none): the learned and optimal policies seek
  // the gain that also keeps the merged vehicle within [-comfort_mps2, comfort_mps2] over the
  // horizon, and fall back to seed eq. (8) alone where no gain does (gain_policy.hpp,
  // ComfortBounds). Not the seed's problem; off by default.
  double comfort_mps2{0.0};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(policy));
    a->Visit(MERGEMU_NVP(fixed_mu));
    a->Visit(MERGEMU_NVP(weights));
    a->Visit(MERGEMU_NVP(certificate));
    a->Visit(MERGEMU_NVP(comfort_mps2));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

// 60 s ahead on a 0.02 s grid: long enough for a vehicle at the upstream end of the zone to
// reach the merge point even at low speed, coarse enough to take about a millisecond.
[[nodiscard]] inline model::HorizonOptions PredictionDefaults() {
  model::HorizonOptions h;
  h.horizon_s = 60.0;
  // The recorded grid: the arrivals come from a cubic Hermite crossing between its samples, and
  // the loop checks the road against it at every 0.1 s step (forecast.hpp).
  h.time_step_s = 0.1;
  return h;
}

// Everything the coordinator reads from the config's "coordinator" section.
struct CoordinatorParams {
  PlannerParams planner;
  ZoneParams zone;
  TerminalSpeedPolicy terminal_speed;
  GainPolicyParams gain;
  // Forward integration of the main road for its predicted arrivals at the merge point.
  model::HorizonOptions prediction{PredictionDefaults()};
  // The main road making room for planned ramp vehicles (cooperation.hpp).
  CooperationParams cooperation;

  // Each section's Validate, then the checks across them (the terminal speeds inside the
  // planner's speed bounds). Fields are named under their section ("planner.min_time_gap_s").
  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(planner));
    a->Visit(MERGEMU_NVP(zone));
    a->Visit(MERGEMU_NVP(terminal_speed));
    a->Visit(MERGEMU_NVP(gain));
    a->Visit(MERGEMU_NVP(prediction));
    a->Visit(MERGEMU_NVP(cooperation));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

[[nodiscard]] const char* ToString(TerminalSpeedMode mode);
[[nodiscard]] const char* ToString(GainPolicyKind kind);

}  // namespace mergemu::coordinator
