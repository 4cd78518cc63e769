#include "mergemu/runtime/merge_ledger.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "mergemu/runtime/control_loop.hpp"

namespace mergemu::runtime {

MergeLedger::MergeLedger(double window_s, double recent_s, RunMetrics& metrics,
                         RunObserver* observer)
    : window_s_(window_s), recent_s_(recent_s), metrics_(metrics), observer_(observer) {}

MergeLedger::Handle MergeLedger::OnCrossing(const std::string& vehicle, double time_s,
                                            bool from_ramp,
                                            const coordinator::RampPlanState& schedule,
                                            double speed_mps, const char* policy) {
  const std::optional<Crossing> previous =
      crossings_.empty() ? std::nullopt : std::optional<Crossing>(crossings_.back());
  for (Open& o : open_) {
    MergeRecord& r = o.record;
    if (r.gap_to_follower_s || r.vehicle == vehicle) continue;
    r.gap_to_follower_s = time_s - r.actual_merge_time_s;
    r.follower = vehicle;
    metrics_.min_merge_time_gap_s = std::min(metrics_.min_merge_time_gap_s, *r.gap_to_follower_s);
  }
  crossings_.push_back({time_s, vehicle});
  Prune(time_s);
  if (!from_ramp) return kNoRecord;

  ++metrics_.merges;
  Open o{next_handle_++, time_s, {}};
  MergeRecord& r = o.record;
  r.vehicle = vehicle;
  r.plan_time_s = schedule.plan_time_s;
  r.planned = schedule.plan.has_value();
  if (schedule.plan) r.planned_merge_time_s = schedule.plan->end_time_s();
  if (!schedule.plan) ++metrics_.unplanned_merges;
  r.planned_terminal_speed_mps = schedule.terminal_speed_mps;
  r.drawn_terminal_speed_mps = schedule.drawn_terminal_speed_mps;
  r.actual_merge_time_s = time_s;
  if (previous) {
    r.gap_to_leader_s = time_s - previous->time_s;
    r.leader = previous->vehicle;
    metrics_.min_merge_time_gap_s = std::min(metrics_.min_merge_time_gap_s, *r.gap_to_leader_s);
  }
  r.policy = policy;
  r.actual_merge_speed_mps = speed_mps;
  open_.push_back(std::move(o));
  return open_.back().handle;
}

MergeRecord* MergeLedger::Find(Handle handle) {
  if (handle == kNoRecord) return nullptr;
  for (Open& o : open_) {
    if (o.handle == handle) return &o.record;
  }
  return nullptr;
}

bool MergeLedger::TrackAcceleration(Handle handle, double accel_mps2) {
  MergeRecord* r = Find(handle);
  if (r == nullptr) return false;
  r->peak_abs_accel_after_mps2 = std::max(r->peak_abs_accel_after_mps2, std::abs(accel_mps2));
  r->max_accel_after_mps2 = std::max(r->max_accel_after_mps2, accel_mps2);
  r->min_accel_after_mps2 = std::min(r->min_accel_after_mps2, accel_mps2);
  return true;
}

void MergeLedger::Write(Open& o, double now_s) {
  o.record.window_s = std::min(window_s_, now_s - o.merge_time_s);
  metrics_.merged_peak_abs_accel_max_mps2 =
      std::max(metrics_.merged_peak_abs_accel_max_mps2, o.record.peak_abs_accel_after_mps2);
  merged_peak_sum_ += o.record.peak_abs_accel_after_mps2;
  if (!o.record.gain_decision.empty()) {
    GainDecisionStats& d = metrics_.gain_decisions[o.record.gain_decision];
    ++d.count;
    d.total_s += o.record.policy_latency_s;
    d.max_s = std::max(d.max_s, o.record.policy_latency_s);
  }
  ++written_;
  if (observer_) observer_->OnMerge(o.record);
}

void MergeLedger::Finish(Handle handle, double now_s) {
  const auto it =
      std::find_if(open_.begin(), open_.end(), [&](const Open& o) { return o.handle == handle; });
  if (it == open_.end()) return;
  Write(*it, now_s);
  open_.erase(it);
}

void MergeLedger::FinishExpired(double now_s) {
  auto expired = [&](const Open& o) { return now_s - o.merge_time_s >= window_s_; };
  if (std::none_of(open_.begin(), open_.end(), expired)) return;
  for (Open& o : open_) {
    if (expired(o)) Write(o, now_s);
  }
  std::erase_if(open_, expired);
}

void MergeLedger::Flush(double now_s) {
  for (Open& o : open_) Write(o, now_s);
  open_.clear();
  metrics_.merged_peak_abs_accel_mean_mps2 =
      written_ > 0 ? merged_peak_sum_ / static_cast<double>(written_) : 0.0;
}

void MergeLedger::Prune(double now_s) {
  // Every later question comes at or after now_s. The last crossing stays: the next ramp
  // crossing's leader gap is measured to it.
  const double since_s = now_s - recent_s_;
  while (crossings_.size() > 1 && crossings_.front().time_s <= since_s) crossings_.pop_front();
}

void MergeLedger::RecentCrossings(double now_s, std::vector<double>& times_s) {
  Prune(now_s);
  const double since_s = now_s - recent_s_;
  for (const Crossing& c : crossings_) {
    if (c.time_s > since_s) times_s.push_back(c.time_s);
  }
}

}  // namespace mergemu::runtime
