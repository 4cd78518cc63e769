// The co-simulation loop. Each step is a list of named phases (step_clock.hpp times each):
//   1. simulate: Simulation::Step(), then every vehicle is read (one round trip on libtraci);
//   2. observe: each vehicle placed on the main road or the ramp by its distance along that
//      road from the merge point (road.hpp), crossings of the merge point recorded in the
//      MergeLedger, and the step's view of both roads built once (step_view.hpp);
//   3. merges: a ramp vehicle that crossed the merge point joins the main road and the control
//      zone's vehicles get new gains from the GainPolicy (seed Remark 3); merge records whose
//      window passed are written;
//   4. plan: the ramp's control zone is scheduled (coordinator::ScheduleRamp: first in, first
//      out, each merge a coordinator::PlanMerge against the main road's arrivals predicted by
//      the model with each vehicle's own mu, or with cooperation the earliest merge the main
//      road can make room for, coordinator/cooperation.hpp) when a vehicle wants a plan or the
//      main road changed under existing plans;
//   5. control: every main-road vehicle gets F_i of seed eq. (2) with its own mu, its leader and
//      follower (V' = 0 beyond lambda) and, with cooperation, the planned ramp vehicles as
//      virtual vehicles in its interaction term; every planned ramp vehicle its cubic's speed,
//      every unplanned one in the zone the hold law (coordinator/hold.hpp);
//   6. actuate: each acceleration is sent as the speed v + a dt under speed mode 32 and the
//      ballistic update, checked first (never NaN, never outside [0, v_max]);
//   7. outputs: the step's trajectory rows to the observer.
// Vehicles that vanish or teleport are skipped and counted; a lost SUMO is a status.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/coordinator/forecast.hpp"
#include "mergemu/coordinator/gain_policy.hpp"
#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/runtime/colours.hpp"
#include "mergemu/runtime/command.hpp"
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
  [[nodiscard]] std::vector<VehicleMetrics> vehicle_metrics() const;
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
  void Paint();

  void Track(const sumo::VehicleState& v, double dt);
  void ReassignGains(TrackedVehicle& merged);
  [[nodiscard]] bool PredictMainArrivals(std::vector<double>& arrivals);
  [[nodiscard]] bool PredictCooperatively(std::vector<double>& arrivals);
  [[nodiscard]] bool Cooperating() const;
  // The main road's gains, leader first (the initial mu where none was assigned yet).
  [[nodiscard]] const Eigen::VectorXd& MainGains();
  [[nodiscard]] model::PlatoonState ModelRoad() const;
  void SeedControl();
  void CooperativeControl();
  void RampControl();
  [[nodiscard]] double FreeFlowTime(const TrackedVehicle& t, double position_m, double speed_mps);
  void Forget(const std::string& id);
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
  std::optional<RoadMap> road_map_;
  std::map<std::string, TrackedVehicle> tracked_;
  std::vector<VehicleMetrics> finished_;
  RunMetrics metrics_;
  MergeLedger ledger_;
  StepView view_;                        // This step's roads (rebuilt in the observe phase).
  std::vector<TrackedVehicle*> merged_;  // Crossed from the ramp this step.
  std::vector<Command> commands_;        // This step's, in the order they are sent.
  std::vector<double> arrivals_;         // The schedule's main-road crossings (reused buffer).
  ServedDemand served_;
  coordinator::MainRoadForecast forecast_;  // The last prediction, reused while the road follows.
  coordinator::CooperativePrediction cooperative_;  // This step's, when cooperating.
  model::PlatoonState cooperative_road_;            // The model's road the planner was given.
  Eigen::VectorXd gains_;                           // MainGains' buffer.
  std::vector<coordinator::VirtualState> virtual_states_;  // This step's (control).
  Eigen::VectorXd accel_;                                  // CooperativeControl's buffer.
  std::vector<TrajectoryRow> rows_;
  StepClock clock_;
  std::uint64_t next_ordinal_{0};
  bool colour_by_role_{false};
  bool main_changed_{false};  // A vehicle entered the main road since the last schedule.
  double time_s_{0.0};
};

}  // namespace mergemu::runtime
