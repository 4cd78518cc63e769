#include "mergemu/runtime/trip_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "mergemu/runtime/records.hpp"

namespace mergemu::runtime {
namespace {

bool WithinBand(double desired_speed_mps, double speed_mps) {
  return std::abs(speed_mps - desired_speed_mps) <= kSettleBandMps;
}

// When the speed, linear from (t0, v0) outside the band to (t1, v1) within it, crossed the
// band's edge on v0's side.
double BandEntryTime(double desired_speed_mps, double t0, double v0, double t1, double v1) {
  const double edge = v0 > desired_speed_mps ? desired_speed_mps + kSettleBandMps
                                             : desired_speed_mps - kSettleBandMps;
  const double fraction = (v0 - edge) / (v0 - v1);  // In (0, 1]: v0 beyond the edge, v1 not.
  return t0 + fraction * (t1 - t0);
}

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace

void StartSettling(SettleTrack& track, double merge_time_s) {
  track = SettleTrack{};
  track.merge_time_s = merge_time_s;
}

void AddSettleReading(SettleTrack& track, double desired_speed_mps, double time_s,
                      double speed_mps) {
  if (std::isnan(track.merge_time_s) || !std::isfinite(speed_mps)) return;
  const bool first = std::isnan(track.last_time_s);
  if (!first && !(time_s > track.last_time_s)) return;
  if (!WithinBand(desired_speed_mps, speed_mps)) {
    track.entered_band_s = std::numeric_limits<double>::quiet_NaN();
  } else if (first) {
    // Within the band from the first reading after the merge on: settled at the merge.
    track.entered_band_s = track.merge_time_s;
  } else if (std::isnan(track.entered_band_s)) {
    track.entered_band_s = BandEntryTime(desired_speed_mps, track.last_time_s, track.last_speed_mps,
                                         time_s, speed_mps);
  }
  track.last_time_s = time_s;
  track.last_speed_mps = speed_mps;
}

SettleOutcome OutcomeOf(const SettleTrack& track, bool left) {
  if (std::isnan(track.merge_time_s)) return SettleOutcome::kNotMerged;
  if (!std::isnan(track.entered_band_s)) return SettleOutcome::kSettled;
  return left ? SettleOutcome::kLeftUnsettled : SettleOutcome::kUnsettledAtEnd;
}

const char* ToString(SettleOutcome outcome) {
  switch (outcome) {
    case SettleOutcome::kNotMerged:
      return "not_merged";
    case SettleOutcome::kSettled:
      return "settled";
    case SettleOutcome::kLeftUnsettled:
      return "left_unsettled";
    case SettleOutcome::kUnsettledAtEnd:
      return "unsettled_at_end";
  }
  return "not_merged";
}

double SettleTime(const SettleTrack& track) {
  // Never below 0: the first reading's stretch starts at the merge itself.
  return track.entered_band_s - track.merge_time_s;
}

TripFigures SummariseTrips(std::span<const VehicleMetrics> vehicles) {
  TripFigures f;
  std::vector<double> settle_s;
  double time_loss_sum_s = 0.0;
  for (const VehicleMetrics& v : vehicles) {
    switch (OutcomeOf(v.settle, v.left)) {
      case SettleOutcome::kSettled:
        ++f.settled_merges;
        settle_s.push_back(SettleTime(v.settle));
        break;
      case SettleOutcome::kLeftUnsettled:
        ++f.unsettled_left;
        break;
      case SettleOutcome::kUnsettledAtEnd:
        ++f.unsettled_at_end;
        break;
      case SettleOutcome::kNotMerged:
        break;
    }
    if (v.arrived && std::isfinite(v.time_loss_s)) {
      ++f.time_loss_vehicles;
      time_loss_sum_s += v.time_loss_s;
    }
  }
  if (!settle_s.empty()) {
    f.settle_time_max_s = *std::max_element(settle_s.begin(), settle_s.end());
    f.settle_time_median_s = Median(std::move(settle_s));
  }
  if (f.time_loss_vehicles > 0) {
    f.time_loss_mean_s = time_loss_sum_s / static_cast<double>(f.time_loss_vehicles);
  }
  return f;
}

}  // namespace mergemu::runtime
