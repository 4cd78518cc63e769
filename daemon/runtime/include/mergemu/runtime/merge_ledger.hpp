// The merge records of a run as they form: every crossing of the merge point (interpolated
// within its step), a record opened for each ramp vehicle that crosses, filled in while its
// window runs (the follower's crossing gap, the gains assigned, its realised acceleration) and
// written to the observer when the window has passed, the vehicle left, or the run ended.
// Memory stays flat over a run: only the open records, the last crossing and the crossings
// within the recent window are kept.
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "mergemu/coordinator/ramp_scheduler.hpp"
#include "mergemu/runtime/records.hpp"

namespace mergemu::runtime {

class RunObserver;

class MergeLedger {
 public:
  using Handle = std::int64_t;  // A record while it is open; kNoRecord otherwise.
  static constexpr Handle kNoRecord = -1;

  // `window_s`: how long a merged vehicle is followed; `recent_s`: how far back crossings are
  // kept for RecentCrossings (t_min). `metrics` (merges, gaps, merged peaks) and `observer`
  // (may be null) must outlive the ledger.
  MergeLedger(double window_s, double recent_s, RunMetrics& metrics, RunObserver* observer);

  // The front of `vehicle` crossed the merge point at `time_s`: it is the follower of the open
  // records that have none yet. From the ramp, a record opens with its schedule and its first
  // speed read after the crossing; the handle is returned (kNoRecord for a main-road crossing).
  Handle OnCrossing(const std::string& vehicle, double time_s, bool from_ramp,
                    const coordinator::RampPlanState& schedule, double speed_mps,
                    const char* policy);

  // The open record, or null once it was written.
  [[nodiscard]] MergeRecord* Find(Handle handle);
  // Adds a realised acceleration of the merged vehicle; false when its record is closed.
  bool TrackAcceleration(Handle handle, double accel_mps2);

  // Writes the record (its window observed up to now_s); nothing when it is closed.
  void Finish(Handle handle, double now_s);
  // Writes the records whose window has passed by now_s, in crossing order.
  void FinishExpired(double now_s);
  // Writes every open record (at the end of a run) and sets the merged peaks' mean.
  void Flush(double now_s);

  // Appends the crossings later than now_s - recent_s to `times_s`, and forgets the older ones.
  void RecentCrossings(double now_s, std::vector<double>& times_s);

 private:
  struct Crossing {
    double time_s;
    std::string vehicle;
  };
  struct Open {
    Handle handle;
    double merge_time_s;
    MergeRecord record;
  };
  void Write(Open& open, double now_s);
  void Prune(double now_s);

  double window_s_;
  double recent_s_;
  RunMetrics& metrics_;
  RunObserver* observer_;
  std::deque<Crossing> crossings_;  // Order of detection; the last is the latest crossing.
  std::vector<Open> open_;          // Crossing order.
  Handle next_handle_{0};
  std::int64_t written_{0};
  double merged_peak_sum_{0.0};
};

}  // namespace mergemu::runtime
