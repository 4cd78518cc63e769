#include "mergemu/config/run_json.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <ostream>

#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using nlohmann::json;

namespace {

// A finite double or null (NaN and infinities have no JSON form).
json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json Optional(const std::optional<double>& v) { return v ? Finite(*v) : json(nullptr); }

// Percentiles of the whole step (Simulation::Step() included) in microseconds, and when the
// slowest step ended (simulation time) and its longest phase.
json StepLatencyJson(const runtime::StepLatency& l) {
  const runtime::LatencyHistogram& h = l.histogram;
  return {{"p50", 1e6 * h.Quantile(0.5)},    {"p99", 1e6 * h.Quantile(0.99)},
          {"p999", 1e6 * h.Quantile(0.999)}, {"max", 1e6 * h.max_s()},
          {"worst_phase", l.worst_phase},    {"worst_time_s", l.worst_time_s}};
}

// The demand beside the served figures, so that batches and reports carry both: the rates, the
// vehicles due (the expected Poisson counts over the run) and the share of the ramp's served.
void AddDemandMetrics(const RunDemand& d, double start_s, double span_s,
                      const runtime::RunMetrics& m, json& out) {
  const double ramp_due = d.ramp.Due(start_s, span_s);
  out["main_flow_vps"] = Finite(d.main.rate_vps);
  out["ramp_flow_vps"] = Finite(d.ramp.rate_vps);
  out["main_due"] = Finite(d.main.Due(start_s, span_s));
  out["ramp_due"] = Finite(ramp_due);
  out["ramp_served_fraction"] =
      ramp_due > 0.0 ? json(static_cast<double>(m.served.ramp_merged) / ramp_due) : json(nullptr);
}

// Per decision kind (MergeRecord::gain_decision): how many, and their mean and worst wall time.
json GainDecisionsJson(const std::map<std::string, runtime::GainDecisionStats>& decisions) {
  json out = json::object();
  for (const auto& [kind, d] : decisions) {
    out[kind] = {{"count", d.count},
                 {"mean_us", d.count > 0 ? 1e6 * d.total_s / static_cast<double>(d.count) : 0.0},
                 {"max_us", 1e6 * d.max_s}};
  }
  return out;
}

}  // namespace

std::optional<common::FieldError> RunOptions::Validate() const {
  if (!std::isfinite(duration_s) || duration_s <= 0.0 || duration_s > 1e7) {
    return common::Invalid("duration_s", duration_s, "a value in (0, 1e7] s");
  }
  if (seed > 2147483647ULL) {
    return common::Invalid("seed", seed, "an integer in [0, 2147483647] (SUMO's)");
  }
  if (out_dir.empty()) return common::Invalid("out_dir", out_dir, "a directory");
  return std::nullopt;
}

std::optional<common::FieldError> ScenarioConfig::Validate() const {
  if (name.empty() && sumocfg.empty()) {
    return common::Invalid("name", name, "a scenario name or a sumocfg path");
  }
  return common::Within("road", road.Validate());
}

std::optional<common::FieldError> SumoConfig::Validate() const {
  if (launch.binary.empty())
    return common::Invalid("binary", launch.binary, "a program name or path");
  for (std::size_t i = 0; i < launch.extra_args.size(); ++i) {
    if (launch.extra_args[i].empty()) {
      return common::Invalid("extra_args[" + std::to_string(i) + "]", launch.extra_args[i],
                             "a non-empty argument");
    }
  }
  if (attach && backend == sumo::Backend::kLibsumo) {
    return common::Invalid("attach", attach,
                           "the libtraci or traci-batched backend (libsumo cannot attach)");
  }
  if (!attach) return std::nullopt;
  // attach_to's own fields were checked as it was read; backend, client_order and num_clients
  // are this section's keys.
  const std::optional<common::FieldError> error = ResolvedAttachOptions().Validate();
  if (error && error->field != "backend" && error->field != "client_order" &&
      error->field != "num_clients") {
    return error->Under("attach_to");
  }
  return error;
}

sumo::AttachOptions SumoConfig::ResolvedAttachOptions() const {
  sumo::AttachOptions options = attach_to;
  options.backend = backend;
  options.client_order = launch.client_order;
  options.num_clients = launch.num_clients;
  return options;
}

json ToJson(const runtime::MergeRecord& r) {
  return {{"format_version", kMergesFormatVersion},
          {"vehicle", r.vehicle},
          {"planned", r.planned},
          {"plan_time_s", Finite(r.plan_time_s)},
          {"planned_merge_time_s", Finite(r.planned_merge_time_s)},
          {"actual_merge_time_s", Finite(r.actual_merge_time_s)},
          {"planned_terminal_speed_mps", Finite(r.planned_terminal_speed_mps)},
          {"drawn_terminal_speed_mps", Finite(r.drawn_terminal_speed_mps)},
          {"actual_merge_speed_mps", Finite(r.actual_merge_speed_mps)},
          {"gap_to_leader_s", Optional(r.gap_to_leader_s)},
          {"leader", r.leader},
          {"gap_to_follower_s", Optional(r.gap_to_follower_s)},
          {"follower", r.follower},
          {"policy", r.policy},
          {"gain_status", r.gain_status},
          {"gain_message", r.gain_message},
          {"gain_decision", r.gain_decision},
          {"gain_spread", Finite(r.gain_spread)},
          {"gain_comfort", r.gain_comfort},
          {"assigned_vehicles", r.assigned_vehicles},
          {"assigned_mu", r.assigned_mu},
          {"policy_latency_s", r.policy_latency_s},
          {"peak_abs_accel_after_mps2", r.peak_abs_accel_after_mps2},
          {"max_accel_after_mps2", Finite(r.max_accel_after_mps2)},
          {"min_accel_after_mps2", Finite(r.min_accel_after_mps2)},
          {"window_s", r.window_s}};
}

namespace {

// A number of a merges.jsonl record; null is "none" (NaN) where the writer writes none.
double NumberOrNone(ObjectReader& r, const char* key) {
  const json* v = r.Find(key);
  if (v == nullptr) throw ConfigError(r.PathOf(key), "(missing)", "a number or null");
  if (v->is_null()) return runtime::kNone;
  if (!v->is_number()) throw ConfigError(r.PathOf(key), Show(*v), "a number or null");
  return v->get<double>();
}

std::optional<double> OptionalNumber(ObjectReader& r, const char* key) {
  const double v = NumberOrNone(r, key);
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

}  // namespace

runtime::MergeRecord MergeRecordFromJson(const json& j, const std::string& path) {
  ObjectReader r(j, path);
  const json* version = r.Find("format_version");
  if (version == nullptr || *version != kMergesFormatVersion) {
    throw ConfigError(
        r.PathOf("format_version"), version ? Show(*version) : "(missing)",
        std::to_string(kMergesFormatVersion) + " (merges.jsonl as this build writes it)");
  }
  runtime::MergeRecord m;
  r.Read("vehicle", m.vehicle);
  r.Read("planned", m.planned);
  m.plan_time_s = NumberOrNone(r, "plan_time_s");
  m.planned_merge_time_s = NumberOrNone(r, "planned_merge_time_s");
  m.actual_merge_time_s = NumberOrNone(r, "actual_merge_time_s");
  m.planned_terminal_speed_mps = NumberOrNone(r, "planned_terminal_speed_mps");
  m.drawn_terminal_speed_mps = NumberOrNone(r, "drawn_terminal_speed_mps");
  m.actual_merge_speed_mps = NumberOrNone(r, "actual_merge_speed_mps");
  m.gap_to_leader_s = OptionalNumber(r, "gap_to_leader_s");
  r.Read("leader", m.leader);
  m.gap_to_follower_s = OptionalNumber(r, "gap_to_follower_s");
  r.Read("follower", m.follower);
  r.Read("policy", m.policy);
  r.Read("gain_status", m.gain_status);
  r.Read("gain_message", m.gain_message);
  r.Read("gain_decision", m.gain_decision);
  // Absent from the records of builds before ensembles: unknown, not 0.
  m.gain_spread =
      r.Find("gain_spread") != nullptr ? NumberOrNone(r, "gain_spread") : runtime::kNone;
  r.Read("gain_comfort", m.gain_comfort);  // Absent from earlier builds' records: empty.
  r.Read("assigned_vehicles", m.assigned_vehicles);
  if (const json* mu = r.Find("assigned_mu")) {
    if (!mu->is_array()) throw ConfigError(r.PathOf("assigned_mu"), Show(*mu), "an array");
    for (const json& v : *mu) {
      if (!v.is_number()) throw ConfigError(r.PathOf("assigned_mu"), Show(v), "numbers");
      m.assigned_mu.push_back(v.get<double>());
    }
  }
  m.policy_latency_s = NumberOrNone(r, "policy_latency_s");
  m.peak_abs_accel_after_mps2 = NumberOrNone(r, "peak_abs_accel_after_mps2");
  m.max_accel_after_mps2 = NumberOrNone(r, "max_accel_after_mps2");
  m.min_accel_after_mps2 = NumberOrNone(r, "min_accel_after_mps2");
  m.window_s = NumberOrNone(r, "window_s");
  r.Finish();
  return m;
}

json ToJson(const runtime::RunMetrics& m) {
  const double steps = static_cast<double>(std::max<std::int64_t>(1, m.steps));
  return {{"steps", m.steps},
          {"simulated_s", m.simulated_s},
          {"vehicles_seen", m.vehicles_seen},
          {"penetration", m.penetration},
          {"controlled_vehicles", m.controlled_vehicles},
          {"uncontrolled_vehicles", m.uncontrolled_vehicles},
          {"vehicles_arrived", m.vehicles_arrived},
          {"merges", m.merges},
          {"plans", m.plans},
          {"infeasible_plans", m.infeasible_plans},
          {"infeasible_reasons", m.infeasible_reasons},
          {"gain_decisions", GainDecisionsJson(m.gain_decisions)},
          {"unplanned_merges", m.unplanned_merges},
          {"replans", m.replans},
          {"terminal_speed_fallbacks", m.terminal_speed_fallbacks},
          {"cooperative_plans", m.cooperative_plans},
          {"cooperation_predictions", m.cooperation_predictions},
          {"held_vehicle_steps", m.held_vehicle_steps},
          {"predictions", m.predictions},
          {"predictions_reused", m.predictions_reused},
          // Served demand (docs/daemon.md, "Served demand"); the delays are null without one.
          {"ramp_departed", m.served.ramp_departed},
          {"ramp_entered", m.served.ramp_entered},
          {"ramp_merged", m.served.ramp_merged},
          {"ramp_unserved", m.served.ramp_unserved},
          {"ramp_delay_median_s", Finite(m.served.ramp_delay_median_s)},
          {"ramp_delay_p95_s", Finite(m.served.ramp_delay_p95_s)},
          {"ramp_delay_max_s", Finite(m.served.ramp_delay_max_s)},
          {"ramp_queue_mean", m.served.ramp_queue_mean},
          {"ramp_queue_max", m.served.ramp_queue_max},
          {"main_delay_mean_s", Finite(m.served.main_delay_mean_s)},
          {"main_delay_p95_s", Finite(m.served.main_delay_p95_s)},
          {"merge_crossings", m.served.crossings},
          {"throughput_vph", m.served.throughput_vph},
          // Trips (docs/daemon.md, "Trips"): settling at v* after a merge, SUMO's time loss.
          {"settled_merges", m.trips.settled_merges},
          {"unsettled_left", m.trips.unsettled_left},
          {"unsettled_at_end", m.trips.unsettled_at_end},
          {"settle_time_median_s", Finite(m.trips.settle_time_median_s)},
          {"settle_time_max_s", Finite(m.trips.settle_time_max_s)},
          {"time_loss_vehicles", m.trips.time_loss_vehicles},
          {"time_loss_mean_s", Finite(m.trips.time_loss_mean_s)},
          {"collisions", m.collision_reports},
          {"teleports", m.teleports},
          {"vanished", m.vanished},
          {"vanished_commands", m.vanished_commands},
          {"clamped_commands", m.clamped_commands},
          {"fallback_commands", m.fallback_commands},
          {"accel_bound_violations", m.accel_bound_violations},
          {"accel_bound_worst", Finite(m.accel_bound_worst_mps2)},
          {"min_spacing_m", Finite(m.min_spacing_m)},
          {"min_merge_time_gap_s", Finite(m.min_merge_time_gap_s)},
          {"peak_abs_accel", m.peak_abs_accel_mps2},
          {"integral_sq_accel", m.integral_sq_accel},
          // Undefined, not zero, for a run without a merge: a 0 would pull a batch's means down.
          {"merged_peak_abs_accel_max",
           m.merges > 0 ? json(m.merged_peak_abs_accel_max_mps2) : json(nullptr)},
          {"merged_peak_abs_accel_mean",
           m.merges > 0 ? json(m.merged_peak_abs_accel_mean_mps2) : json(nullptr)},
          {"max_command_error", m.max_command_error_mps2},
          {"wall_s", m.wall_s},
          {"steps_per_second", m.wall_s > 0 ? static_cast<double>(m.steps) / m.wall_s : 0.0},
          {"simulation_us_per_step", 1e6 * m.simulation_wall_s / steps},
          {"controller_us_per_step", 1e6 * m.controller_wall_s / steps},
          {"controller_max_us_per_step", 1e6 * m.controller_max_step_s},
          {"planning_us_per_step", 1e6 * m.planning_wall_s / steps},
          {"gains_us_per_step", 1e6 * m.gains_wall_s / steps},
          {"output_us_per_step", 1e6 * m.output_wall_s / steps},
          {"command_us_per_step", 1e6 * m.command_wall_s / steps},
          {"step_latency_us", StepLatencyJson(m.step_latency)}};
}

json ToJson(const runtime::VehicleMetrics& v) {
  json out = {{"id", v.id},
              {"first_road", runtime::ToString(v.first_road)},
              {"merged", v.merged},
              {"arrived", v.arrived},
              {"entered", v.entered_s},
              {"last_seen", v.last_seen_s},
              {"peak_abs_accel", v.peak_abs_accel_mps2},
              {"integral_sq_accel", v.integral_sq_accel},
              {"time_loss_s", Finite(v.time_loss_s)}};
  if (v.merged) {
    out["merge_time_s"] = Finite(v.settle.merge_time_s);
    out["settle"] = runtime::ToString(runtime::OutcomeOf(v.settle, v.left));
    out["settle_time_s"] = Finite(runtime::SettleTime(v.settle));
  }
  return out;
}

json ToJson(const RunMeta& m) {
  const auto or_null = [](const std::optional<std::string>& v) { return v ? json(*v) : json(); };
  return {{"mergemu_git_revision", m.mergemu_git_revision},
          {"sumo_version", m.sumo_version},
          {"backend", sumo::ToString(m.backend)},
          {"attached", m.attached},
          {"scenario", m.scenario},
          {"sumocfg", m.sumocfg},
          {"config_hash", m.config_hash},
          {"weights", or_null(m.weights)},
          {"weights_hash", or_null(m.weights_hash)},
          {"policy", m.policy},
          {"policy_label", m.policy_label},
          {"seed", m.seed},
          {"step_length_s", m.step_length_s},
          {"duration_s", m.duration_s},
          {"config", m.config}};
}

json ToJson(const RunSummary& s) {
  json summary;
  summary["format_version"] = kSummaryFormatVersion;
  summary["complete"] = s.complete;
  summary["stop_reason"] = s.stop_reason;
  summary["reached_time_s"] = s.reached_time_s;
  summary["meta"] = ToJson(s.meta);
  summary["metrics"] = ToJson(s.metrics);
  summary["demand"] = nullptr;
  if (s.demand) {
    // The SUMO time simulated (up to where an incomplete run ended): time stamps are those of
    // the step's outputs, one step before SUMO's clock after it.
    const double span_s = s.metrics.simulated_s;
    const double start_s = s.reached_time_s + s.meta.step_length_s - span_s;
    summary["demand"] = ToJson(*s.demand, start_s, span_s);
    AddDemandMetrics(*s.demand, start_s, span_s, s.metrics, summary["metrics"]);
  }
  // Every POST /policy that changed the policy, so the merges' gains can be told apart.
  json switches = json::array();
  for (const runtime::PolicySwitch& w : s.policy_switches) {
    switches.push_back({{"time_s", w.time_s}, {"from", w.from}, {"to", w.to}});
  }
  summary["policy_switches"] = switches;
  if (const auto& e = s.endpoint) {
    summary["endpoint"] = {{"address", e->address},
                           {"accepted", e->accepted},
                           {"rejected", e->rejected},
                           {"requests", e->requests},
                           {"bad_requests", e->bad_requests},
                           {"timeouts", e->timeouts},
                           {"serving_wall_s", e->serving_wall_s}};
  }
  json vehicles = json::array();
  for (const runtime::VehicleMetrics& v : s.vehicles) vehicles.push_back(ToJson(v));
  summary["vehicles"] = vehicles;
  return summary;
}

std::optional<json> ReadRunSummary(const std::string& file) {
  std::error_code error;
  if (!std::filesystem::exists(file, error)) return std::nullopt;  // Not run yet.
  // A FIFO, a device or an oversized file is refused by name, never waited on.
  const std::string text = ReadBoundedFile("summary file", file, kRunDocumentLimitBytes);
  json summary = json::parse(text, nullptr, false);
  if (summary.is_discarded() || !summary.is_object()) return std::nullopt;
  const auto version = summary.find("format_version");
  if (version == summary.end() || *version != kSummaryFormatVersion) {
    throw ConfigError(
        file + " format_version", version == summary.end() ? "(missing)" : Show(*version),
        std::to_string(kSummaryFormatVersion) + " (summary.json as this build writes it)");
  }
  return summary;
}

}  // namespace mergemu::config
