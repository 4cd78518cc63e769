// The co-simulation loop: the wiring of one step as a list of named phases, each timed by one
// scope (step_clock.hpp); the laws and the schedule live in coordinator/ and model/, pure.
//   1. simulate: Simulation::Step(), then every vehicle is read (one round trip on libtraci);
//   2. observe: the Fleet (fleet.hpp) places each vehicle on the main road or the ramp by its
//      distance along that road from the merge point (road.hpp), records crossings of the merge
//      point in the MergeLedger and builds the step's view of both roads once (step_view.hpp);
//   3. merges: a ramp vehicle that crossed the merge point joins the main road and the control
//      zone's vehicles get new gains from the GainPolicy (seed Remark 3); merge records whose
//      window passed are written; the main road's gains for the rest of the step are taken;
//   4. plan: when a vehicle wants a plan or the main road changed under existing plans, the
//      main road's crossings are predicted (main_prediction.hpp) and the ramp's control zone is
//      scheduled (coordinator::ScheduleRamp: first in, first out, each merge a
//      coordinator::PlanMerge in the predicted gaps or, with cooperation, the earliest merge the
//      main road can make room for, coordinator/cooperation.hpp);
//   5. control: coordinator/road_control.hpp: every main-road vehicle F_i of seed eq. (2) with
//      its own mu (and the planned ramp vehicles as virtual vehicles when cooperating), every
//      planned ramp vehicle its cubic's speed, every unplanned one in the zone the hold law;
//   6. actuate: each acceleration, after the command delay and the actuation lag when they are
//      set (mixed_traffic.hpp), is sent as the speed v + a dt under speed mode 32 and the
//      ballistic update, checked first (never NaN, never outside [0, v_max]) (command.hpp);
//      for sumo-gui each vehicle's colour by its role (paint.hpp);
//   7. outputs: the step's trajectory rows to the observer.
// Vehicles that vanish or teleport are skipped and counted; a lost SUMO is a status.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/coordinator/mixed_traffic.hpp"
#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/coordinator/zone.hpp"
#include "mergemu/runtime/command.hpp"
#include "mergemu/runtime/fleet.hpp"
#include "mergemu/runtime/main_prediction.hpp"
#include "mergemu/runtime/merge_ledger.hpp"
#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/runtime/served_demand.hpp"
#include "mergemu/runtime/step_clock.hpp"
#include "mergemu/runtime/step_view.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

// Receives the loop's outputs as they are produced.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void OnStep(const std::vector<TrajectoryRow>& rows) = 0;
  virtual void OnMerge(const MergeRecord& record) = 0;
};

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

  // One step, phase by phase. Not Ok when SUMO ended or was lost.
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
  [[nodiscard]] std::vector<VehicleMetrics> vehicle_metrics() const {
    return fleet_.vehicle_metrics();
  }
  [[nodiscard]] double time_s() const { return time_s_; }
  // The current gains of the main-road vehicles (for status reports).
  [[nodiscard]] std::map<std::string, double> CurrentGains() const;
  // Wall time by phase and the latency of every step.
  [[nodiscard]] const StepClock& clock() const { return clock_; }

 private:
  // The phases of a step, in order.
  void Observe(const sumo::StepData& data, double dt);
  void CompleteMerges();
  void PlanRamp();
  void Control();
  void Actuate();
  void Report();

  void ReassignGains(TrackedVehicle& merged);
  [[nodiscard]] coordinator::ZoneSelection GainZone() const;
  [[nodiscard]] std::vector<std::size_t> PlannedRampIndices() const;
  [[nodiscard]] std::vector<std::string> ZoneMemberIds(const std::vector<int>& indices) const;
  [[nodiscard]] int MergedIndexInZone(const std::vector<int>& indices,
                                      const TrackedVehicle& merged) const;
  void RefreshGains();
  [[nodiscard]] bool Cooperating() const;
  void MainRoadControl();
  void RampControl();
  void DelayCommands();
  [[nodiscard]] const RoadSlot* MainRoadVehicleAhead(double position_m) const;
  // Mixed traffic (loop.penetration < 1): the commands pass coordinator::MixedTrafficCommand.
  [[nodiscard]] bool Mixed() const;
  [[nodiscard]] double MixedMainRoadCommand(std::size_t i, double accel_mps2) const;
  [[nodiscard]] double MixedCommand(double accel_mps2, const RoadSlot& self,
                                    std::span<const coordinator::Obstacle> obstacles) const;
  [[nodiscard]] static coordinator::Obstacle ObstacleAhead(const RoadSlot& leader,
                                                           const RoadSlot& self);
  [[nodiscard]] const RoadSlot* SumoMergingAhead(const RoadSlot& self) const;
  void CopyTimes();
  template <class Body>
  void Timed(Phase phase, Body&& body) {
    const StepClock::Scope timer(clock_, phase);
    body();
  }

  RuntimeParams params_;
  coordinator::ScheduleRules rules_;
  sumo::Simulation& sim_;
  const coordinator::GainPolicy& policy_;
  RunObserver* observer_;
  RunMetrics metrics_;
  MergeLedger ledger_;
  StepView view_;                        // This step's roads (rebuilt in the observe phase).
  std::vector<TrackedVehicle*> merged_;  // Crossed from the ramp this step.
  std::vector<Command> commands_;        // This step's, in the order they are sent.
  std::vector<double> arrivals_;         // The schedule's main-road crossings (reused buffer).
  ServedDemand served_;
  Fleet fleet_;
  MainRoadPredictor predictor_;
  Eigen::VectorXd gains_;  // The main road's, leader first, from the merges phase on.
  std::vector<coordinator::VirtualState> virtual_states_;  // The control phase's buffers.
  Eigen::VectorXd accel_;
  std::vector<TrajectoryRow> rows_;
  StepClock clock_;
  bool colour_by_role_{false};
  bool main_changed_{false};  // A vehicle entered the main road since the last schedule.
  double next_recheck_s_{0.0};  // Cooperating: when the plans are checked again regardless.
  double time_s_{0.0};
};

}  // namespace mergemu::runtime
