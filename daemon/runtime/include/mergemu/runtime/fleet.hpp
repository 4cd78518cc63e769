// The observe phase of the loop (control_loop.hpp, step 2): every vehicle seen so far, kept
// between steps, and the step's view of both roads built from one reading of the simulation.
// For each vehicle read it
//   - draws at first sight whether the loop drives it (LoopParams::penetration);
//   - accounts its realised acceleration (its own, the run's and its merge record's figures)
//     and the error against the command of the step before;
//   - places it on the main road or the ramp by its distance from the merge point (road.hpp);
//   - detects its front crossing x = 0 between two readings, interpolated within the step, and
//     records it in the MergeLedger (from the ramp: a merge) and the served-demand figures;
//   - adds it to the view (leader first on each road, step_view.hpp).
// Vehicles that arrived or vanished are forgotten, their figures kept for the run's summary.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/runtime/merge_ledger.hpp"
#include "mergemu/runtime/params.hpp"
#include "mergemu/runtime/records.hpp"
#include "mergemu/runtime/road.hpp"
#include "mergemu/runtime/served_demand.hpp"
#include "mergemu/runtime/step_view.hpp"
#include "mergemu/sumo/simulation.hpp"

namespace mergemu::runtime {

class Fleet {
 public:
  // Every reference must outlive the fleet; `metrics`, `ledger` and `served` are written.
  Fleet(const RuntimeParams& params, const coordinator::ScheduleRules& rules, RunMetrics& metrics,
        MergeLedger& ledger, ServedDemand& served)
      : params_(params), rules_(rules), metrics_(metrics), ledger_(ledger), served_(served) {}

  void SetRoads(RoadMap map) { road_map_ = std::move(map); }

  // One reading: the view rebuilt, the ramp vehicles that merged in it in `merged`. True when a
  // vehicle entered the main road (the plans must be checked against it). `policy` names the
  // gain policy in the merge records.
  [[nodiscard]] bool Observe(const sumo::StepData& data, double dt, const char* policy,
                             StepView& view, std::vector<TrackedVehicle*>& merged);

  // Every vehicle seen so far, in order of first sight.
  [[nodiscard]] std::vector<VehicleMetrics> vehicle_metrics() const;

 private:
  struct Reading {
    const sumo::VehicleState& v;
    double dt;
    const char* policy;
    StepView& view;
    std::vector<TrackedVehicle*>& merged;
  };
  // True when the vehicle is new on the main road.
  bool Track(const Reading& r);
  void FirstSight(const std::string& id, TrackedVehicle& t, double now_s);
  void Account(TrackedVehicle& t, const Reading& r);
  void DetectCrossing(TrackedVehicle& t, const Place& place, const Reading& r);
  [[nodiscard]] double FreeFlowTime(const TrackedVehicle& t, double position_m, double speed_mps,
                                    double now_s) const;
  void Forget(const std::string& id, double now_s, bool arrived);

  const RuntimeParams& params_;
  const coordinator::ScheduleRules& rules_;
  RunMetrics& metrics_;
  MergeLedger& ledger_;
  ServedDemand& served_;
  std::optional<RoadMap> road_map_;
  std::map<std::string, TrackedVehicle> tracked_;
  std::vector<VehicleMetrics> finished_;
  std::uint64_t next_ordinal_{0};
};

}  // namespace mergemu::runtime
