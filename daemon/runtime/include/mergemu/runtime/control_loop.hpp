// The co-simulation loop, the heart of the daemon. Each step:
//   1. Simulation::Step(), then read every vehicle (one round trip on libtraci);
//   2. place each vehicle on the main road or the ramp by its distance along that road from the
//      merge point (road.hpp), order the main road leader first;
//   3. a ramp vehicle that crossed the merge point joins the main road: the control zone's
//      vehicles get new gains from the GainPolicy (seed Remark 3);
//   4. a ramp vehicle entering the ramp's control zone is planned (coordinator::PlanMerge, its
//      main-road arrivals predicted by the model with each vehicle's own mu);
//   5. every main-road vehicle gets F_i of seed eq. (2) with its own mu, its leader and follower
//      (V' = 0 beyond lambda), every planned ramp vehicle its cubic's speed; a command is the
//      speed v + a dt under speed mode 32 and the ballistic update, checked before it is sent
//      (never NaN, never outside [0, v_max]).
// Vehicles that vanish or teleport are skipped and counted; a lost SUMO is a status.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/coordinator/cubic.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/runtime/colours.hpp"
#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

// Receives the loop's outputs as they are produced.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void OnStep(const std::vector<TrajectoryRow>& rows) = 0;
  virtual void OnMerge(const MergeRecord& record) = 0;
};

// The speed to send so that the ballistic update realises `accel_mps2`, brought into
// [0, v_max]; a non-finite acceleration is replaced by `fallback_mps2`.
struct CheckedCommand {
  double speed_mps{0.0};
  double accel_mps2{0.0};  // What the sent speed realises.
  bool clamped{false};
  bool fallback{false};
};
[[nodiscard]] CheckedCommand CheckCommand(double speed_mps, double accel_mps2, double step_length_s,
                                          double max_speed_mps, double fallback_mps2);

struct LoopOutcome {
  bool complete{false};  // Ran to the requested end (or SUMO ended normally).
  sumo::Status status;   // Why it stopped when not complete.
  std::string stop_reason;
};

class ControlLoop {
 public:
  // `simulation`, `policy` and `observer` must outlive the loop; observer may be null.
  ControlLoop(RuntimeParams params, sumo::Simulation& simulation,
              const coordinator::GainPolicy& policy, RunObserver* observer);

  // Describes both roads to the simulation and builds the road map; call once, first.
  [[nodiscard]] sumo::Status Initialise();

  // One step (Step, observe, plan, command). Not Ok when SUMO ended or was lost.
  [[nodiscard]] sumo::Status StepOnce();

  // Steps until the simulation clock reaches end_time_s, the simulation ends, it is lost, or
  // between_steps (called before every step, for signals, endpoints and progress) returns
  // false. Finishes the pending merge records.
  [[nodiscard]] LoopOutcome Run(double end_time_s, const std::function<bool()>& between_steps = {});

  // Colours every vehicle by its role, shaded by mu (runtime/colours.hpp), for sumo-gui: one
  // SetColor per vehicle whenever its colour changes. Off by default.
  void ColourByRole(bool on) { colour_by_role_ = on; }

  // Writes the merge records still waiting for their window (at the end of a run).
  void FlushMerges();

  [[nodiscard]] const RunMetrics& metrics() const { return metrics_; }
  // Every vehicle seen so far, in order of first sight.
  [[nodiscard]] std::vector<VehicleMetrics> vehicle_metrics() const;
  [[nodiscard]] double time_s() const { return time_s_; }
  // The current gains of the main-road vehicles (for status reports).
  [[nodiscard]] std::map<std::string, double> CurrentGains() const;

 private:
  struct Tracked {
    std::uint64_t ordinal{0};
    Road road{Road::kOther};
    double position_m{0.0};
    bool seen_before{false};
    double mu{kNone};
    std::optional<coordinator::CubicTrajectory> plan;
    double plan_time_s{kNone};
    double terminal_speed_mps{kNone};
    double drawn_terminal_speed_mps{kNone};
    double next_plan_time_s{0.0};
    bool speed_mode_sent{false};
    double speed_mode_time_s{0.0};
    double commanded_accel_mps2{kNone};  // Sent in the previous step.
    int pending_merge{-1};               // Index into pending_ while the merge window runs.
    std::optional<sumo::Color> painted;  // The colour last sent (ColourByRole).
    VehicleMetrics metrics;
  };

  struct Crossing {
    double time_s;
    std::string vehicle;
  };

  struct PendingMerge {
    MergeRecord record;
    double merge_time_s;
    bool done{false};
  };

  void Observe(const sumo::StepData& data, double dt);
  void OnCrossing(const std::string& id, double time_s, bool from_ramp, Tracked& t);
  void ReassignGains(const std::string& merged_id);
  void PlanRampVehicles(double now_s);
  void CommandVehicles(double now_s, double dt);
  void CountBoundViolation(double accel_mps2);
  void Paint(const std::string& id, Tracked& t, Role role);
  void FinishMerge(int index);
  void Forget(const std::string& id);

  RuntimeParams params_;
  sumo::Simulation& sim_;
  const coordinator::GainPolicy& policy_;
  RunObserver* observer_;
  std::optional<RoadMap> road_map_;
  std::map<std::string, Tracked> tracked_;
  std::vector<VehicleMetrics> finished_;
  std::vector<std::string> main_order_;  // Main road, leader first (this step).
  std::vector<std::string> ramp_order_;  // Ramp, most downstream first (this step).
  std::vector<Crossing> crossings_;      // Every crossing of the merge point, in time order.
  std::vector<PendingMerge> pending_;
  std::vector<TrajectoryRow> rows_;
  std::uint64_t next_ordinal_{0};
  bool main_changed_{false};  // A vehicle entered the main road this step.
  double time_s_{0.0};
  RunMetrics metrics_;
  double merged_peak_sum_{0.0};
  bool colour_by_role_{false};
};

}  // namespace mergemu::runtime
