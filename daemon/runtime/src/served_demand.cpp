#include "mergemu/runtime/served_demand.hpp"

#include <algorithm>
#include <limits>

#include "mergemu/model/statistics.hpp"

namespace mergemu::runtime {

void ServedDemand::OnRampEntered(const std::string& id, double time_s, double free_flow_s) {
  if (waiting_.try_emplace(id, Ramp{time_s, free_flow_s}).second) ++ramp_entered_;
}

void ServedDemand::OnCrossing(const std::string& id, double time_s, bool from_ramp) {
  ++crossings_;
  if (!from_ramp) return;
  const auto it = waiting_.find(id);
  if (it == waiting_.end()) return;
  // A merge earlier than the free-flow time (a plan that ran faster) is no delay.
  ramp_delays_s_.push_back(std::max(0.0, time_s - it->second.entered_s - it->second.free_flow_s));
  waiting_.erase(it);
}

void ServedDemand::OnMainStep(const std::string& id, double position_m, double speed_mps,
                              double dt_s) {
  double& lost_s = main_[id];
  if (position_m > downstream_m_) return;
  // Lost time against driving at v*; a vehicle faster than v* makes some of it up.
  lost_s += (1.0 - speed_mps / v_star_mps_) * dt_s;
}

void ServedDemand::OnLeft(const std::string& id) {
  if (const auto it = main_.find(id); it != main_.end()) {
    main_delays_s_.push_back(it->second);
    main_.erase(it);
  }
  if (waiting_.erase(id) > 0) ++ramp_left_unserved_;
}

void ServedDemand::OnQueue(std::int64_t held_vehicles) {
  ++queue_steps_;
  queue_sum_ += held_vehicles;
  queue_max_ = std::max(queue_max_, held_vehicles);
}

ServedDemandFigures ServedDemand::Figures(double simulated_s) const {
  ServedDemandFigures f;
  f.ramp_departed = ramp_departed_;
  f.ramp_entered = ramp_entered_;
  f.ramp_merged = static_cast<std::int64_t>(ramp_delays_s_.size());
  f.ramp_unserved = ramp_left_unserved_ + static_cast<std::int64_t>(waiting_.size());
  const double none = std::numeric_limits<double>::quiet_NaN();
  f.ramp_delay_median_s = f.ramp_delay_p95_s = f.ramp_delay_max_s = none;
  if (!ramp_delays_s_.empty()) {
    f.ramp_delay_median_s = model::Quantile(ramp_delays_s_, 0.5);
    f.ramp_delay_p95_s = model::Quantile(ramp_delays_s_, 0.95);
    f.ramp_delay_max_s = *std::max_element(ramp_delays_s_.begin(), ramp_delays_s_.end());
  }
  if (queue_steps_ > 0) {
    f.ramp_queue_mean = static_cast<double>(queue_sum_) / static_cast<double>(queue_steps_);
  }
  f.ramp_queue_max = queue_max_;
  std::vector<double> main = main_delays_s_;
  for (const auto& [id, lost_s] : main_) main.push_back(lost_s);
  f.main_vehicles = static_cast<std::int64_t>(main.size());
  f.main_delay_mean_s = f.main_delay_p95_s = none;
  if (!main.empty()) {
    f.main_delay_mean_s = model::Mean(main);
    f.main_delay_p95_s = model::Quantile(main, 0.95);
  }
  f.crossings = crossings_;
  if (simulated_s > 0.0) f.throughput_vph = 3600.0 * static_cast<double>(crossings_) / simulated_s;
  return f;
}

}  // namespace mergemu::runtime
