#include "mergemu/runtime/served_demand.hpp"

#include <algorithm>
#include <limits>

#include "mergemu/model/statistics.hpp"

namespace mergemu::runtime {

void ServedDemand::OnRampEntered(const std::string& id, double time_s, double free_flow_s) {
  ramp_.try_emplace(id, Ramp{time_s, free_flow_s, -1.0});
}

void ServedDemand::OnCrossing(const std::string& id, double time_s, bool from_ramp) {
  ++crossings_;
  if (!from_ramp) return;
  if (const auto it = ramp_.find(id); it != ramp_.end() && it->second.merged_s < 0.0) {
    it->second.merged_s = time_s;
  }
}

void ServedDemand::OnMainStep(const std::string& id, double position_m, double speed_mps,
                              double dt_s) {
  if (position_m > downstream_m_) return;
  // Lost time against driving at v*; a vehicle faster than v* makes some of it up.
  main_delay_s_[id] += (1.0 - speed_mps / v_star_) * dt_s;
}

void ServedDemand::OnQueue(std::int64_t held_vehicles) {
  ++queue_steps_;
  queue_sum_ += held_vehicles;
  queue_max_ = std::max(queue_max_, held_vehicles);
}

ServedDemandFigures ServedDemand::Figures(double simulated_s) const {
  ServedDemandFigures f;
  std::vector<double> delays;
  for (const auto& [id, r] : ramp_) {
    ++f.ramp_entered;
    if (r.merged_s < 0.0) {
      ++f.ramp_unserved;
      continue;
    }
    ++f.ramp_merged;
    delays.push_back(std::max(0.0, r.merged_s - r.entered_s - r.free_flow_s));
  }
  // Undefined, not zero, without a merge (a 0 would pull a batch's figures down).
  const double none = std::numeric_limits<double>::quiet_NaN();
  f.ramp_delay_median_s = f.ramp_delay_p95_s = f.ramp_delay_max_s = none;
  f.main_delay_mean_s = f.main_delay_p95_s = none;
  if (!delays.empty()) {
    f.ramp_delay_median_s = model::Quantile(delays, 0.5);
    f.ramp_delay_p95_s = model::Quantile(delays, 0.95);
    f.ramp_delay_max_s = *std::max_element(delays.begin(), delays.end());
  }
  if (queue_steps_ > 0) {
    f.ramp_queue_mean = static_cast<double>(queue_sum_) / static_cast<double>(queue_steps_);
  }
  f.ramp_queue_max = queue_max_;
  std::vector<double> main;
  for (const auto& [id, d] : main_delay_s_) main.push_back(d);
  f.main_vehicles = static_cast<std::int64_t>(main.size());
  if (!main.empty()) {
    f.main_delay_mean_s = model::Mean(main);
    f.main_delay_p95_s = model::Quantile(main, 0.95);
  }
  f.crossings = crossings_;
  if (simulated_s > 0.0) f.throughput_vph = 3600.0 * static_cast<double>(crossings_) / simulated_s;
  return f;
}

}  // namespace mergemu::runtime
