#include "mergemu/config/run_json.hpp"

#include <cmath>
#include <limits>
#include <ostream>

#include "mergemu/config/json_reader.hpp"
#include "mergemu/model/field_error.hpp"

namespace mergemu::config {

using nlohmann::json;

namespace {

// The strings under `key` (each non-empty), or `fallback` when the key is absent.
std::vector<std::string> ReadStrings(ObjectReader& r, const char* key,
                                     std::vector<std::string> fallback, const char* what) {
  const json* v = r.Find(key);
  if (v == nullptr) return fallback;
  if (!v->is_array())
    throw ConfigError(r.PathOf(key), Show(*v), std::string("an array of ") + what + "s");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& e = (*v)[i];
    if (!e.is_string() || e.get<std::string>().empty()) {
      throw ConfigError(r.PathOf(key) + "[" + std::to_string(i) + "]", Show(e),
                        std::string("a non-empty ") + what);
    }
    out.push_back(e.get<std::string>());
  }
  return out;
}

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

}  // namespace

bool RunOptions::IsValid(std::string* message) const {
  // FailField writes the value as given (-5, not std::to_string's -5.000000).
  if (!std::isfinite(duration_s) || duration_s <= 0.0 || duration_s > 1e7) {
    return model::FailField(message, "duration_s", duration_s, "a value in (0, 1e7] s");
  }
  if (seed > 2147483647ULL) {
    return model::FailField(message, "seed", seed, "an integer in [0, 2147483647] (SUMO's)");
  }
  if (out_dir.empty()) return model::FailField(message, "out_dir", "\"\"", "a directory");
  return true;
}

void FromJson(const json& j, const std::string& path, ScenarioConfig& out) {
  ObjectReader r(j, path);
  r.Read("name", out.name);
  r.Read("sumocfg", out.sumocfg);
  if (const json* road = r.Find("road")) {
    ObjectReader rr(*road, r.PathOf("road"));
    out.road.main_edges = ReadStrings(rr, "main_edges", out.road.main_edges, "edge id");
    out.road.ramp_edges = ReadStrings(rr, "ramp_edges", out.road.ramp_edges, "edge id");
    rr.Read("merge_edge", out.road.merge_edge);
    rr.Finish();
    std::string message;
    ThrowIfInvalid(out.road.IsValid(&message), rr.path(), message);
  }
  r.Finish();
  if (out.name.empty() && out.sumocfg.empty()) {
    throw ConfigError(r.PathOf("name"), "\"\"", "a scenario name or a sumocfg path");
  }
}

void FromJson(const json& j, const std::string& path, SumoConfig& out) {
  ObjectReader r(j, path);
  std::string backend = sumo::ToString(out.backend);
  r.Read("backend", backend);
  const auto parsed = sumo::ParseBackend(backend);
  if (!parsed)
    throw ConfigError(r.PathOf("backend"), "\"" + backend + "\"",
                      "\"libtraci\", \"libsumo\" or \"traci-batched\"");
  out.backend = *parsed;
  r.Read("attach", out.attach);
  r.Read("binary", out.launch.sumo_binary);
  r.Read("step_length_s", out.launch.step_length_s);
  r.Read("time_to_teleport_s", out.launch.time_to_teleport_s);
  r.Read("collision_action", out.launch.collision_action);
  r.Read("output_file", out.launch.sumo_output_file);
  r.Read("num_clients", out.launch.num_clients);
  r.Read("client_order", out.launch.client_order);
  r.Read("connect_timeout_s", out.launch.connect_timeout_s);
  out.launch.extra_args = ReadStrings(r, "extra_args", out.launch.extra_args, "argument");
  if (const json* a = r.Find("attach_to")) {
    ObjectReader ar(*a, r.PathOf("attach_to"));
    ar.Read("host", out.attach_options.host);
    ar.Read("port", out.attach_options.port);
    ar.Read("retries", out.attach_options.retries);
    ar.Read("retry_interval_s", out.attach_options.retry_interval_s);
    ar.Read("handshake_timeout_s", out.attach_options.handshake_timeout_s);
    ar.Finish();
    std::string message;
    ThrowIfInvalid(out.attach_options.IsValid(&message), ar.path(), message);
  }
  out.attach_options.client_order = out.launch.client_order;
  out.attach_options.num_clients = out.launch.num_clients;
  out.attach_options.backend = out.backend;
  r.Finish();
  // LaunchOptions::IsValid runs once the scenario is known and names the struct's field
  // (sumo_binary); the config's key is "binary".
  if (out.launch.sumo_binary.empty()) {
    throw ConfigError(r.PathOf("binary"), "\"\"", "a program name or path");
  }
  if (out.attach && out.backend == sumo::Backend::kLibsumo) {
    throw ConfigError(r.PathOf("attach"), "true",
                      "the libtraci or traci-batched backend (libsumo cannot attach)");
  }
}

void FromJson(const json& j, const std::string& path, RunOptions& out) {
  ObjectReader r(j, path);
  r.Read("duration_s", out.duration_s);
  long seed = static_cast<long>(out.seed);
  r.Read("seed", seed);
  if (seed < 0) throw ConfigError(r.PathOf("seed"), std::to_string(seed), "an integer >= 0");
  out.seed = static_cast<std::uint64_t>(seed);
  r.Read("out_dir", out.out_dir);
  r.Read("write_trajectories", out.write_trajectories);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

void FromJson(const json& j, const std::string& path, runtime::LoopParams& out) {
  ObjectReader r(j, path);
  r.Read("initial_mu", out.initial_mu);
  r.Read("replan_interval_s", out.replan_interval_s);
  r.Read("merged_window_s", out.merged_window_s);
  r.Read("terminal_speed_step_mps", out.terminal_speed_step_mps);
  r.Read("hold_distance_m", out.hold_distance_m);
  r.Read("hold_margin_m", out.hold_margin_m);
  r.Read("fallback_decel_mps2", out.fallback_decel_mps2);
  r.Read("penetration", out.penetration);
  r.Read("actuation_lag_s", out.actuation_lag_s);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

json ToJson(const ScenarioConfig& s) {
  return {{"name", s.name},
          {"sumocfg", s.sumocfg},
          {"road",
           {{"main_edges", s.road.main_edges},
            {"ramp_edges", s.road.ramp_edges},
            {"merge_edge", s.road.merge_edge}}}};
}

json ToJson(const SumoConfig& s) {
  return {{"backend", sumo::ToString(s.backend)},
          {"attach", s.attach},
          {"binary", s.launch.sumo_binary},
          {"step_length_s", s.launch.step_length_s},
          {"time_to_teleport_s", s.launch.time_to_teleport_s},
          {"collision_action", s.launch.collision_action},
          {"output_file", s.launch.sumo_output_file},
          {"num_clients", s.launch.num_clients},
          {"client_order", s.launch.client_order},
          {"connect_timeout_s", s.launch.connect_timeout_s},
          {"extra_args", json(s.launch.extra_args)},
          {"attach_to",
           {{"host", s.attach_options.host},
            {"port", s.attach_options.port},
            {"retries", s.attach_options.retries},
            {"retry_interval_s", s.attach_options.retry_interval_s},
            {"handshake_timeout_s", s.attach_options.handshake_timeout_s}}}};
}

json ToJson(const RunOptions& r) {
  return {{"duration_s", r.duration_s},
          {"seed", r.seed},
          {"out_dir", r.out_dir},
          {"write_trajectories", r.write_trajectories}};
}

json ToJson(const runtime::LoopParams& l) {
  return {{"initial_mu", l.initial_mu},
          {"replan_interval_s", l.replan_interval_s},
          {"merged_window_s", l.merged_window_s},
          {"terminal_speed_step_mps", l.terminal_speed_step_mps},
          {"hold_distance_m", l.hold_distance_m},
          {"hold_margin_m", l.hold_margin_m},
          {"fallback_decel_mps2", l.fallback_decel_mps2},
          {"penetration", l.penetration},
          {"actuation_lag_s", l.actuation_lag_s}};
}

void WriteTrajectoryRow(std::ostream& csv, const runtime::TrajectoryRow& row) {
  csv << row.time_s << ',' << row.vehicle << ',' << runtime::ToString(row.road) << ','
      << row.position_m << ',' << row.speed_mps << ',';
  if (std::isfinite(row.accel_cmd_mps2)) csv << row.accel_cmd_mps2;
  csv << ',';
  if (std::isfinite(row.mu)) csv << row.mu;
  csv << ',' << row.edge << ',' << row.lane << ',' << row.lane_position_m << ',' << row.x_m << ','
      << row.y_m << '\n';
}

json ToJson(const runtime::MergeRecord& r) {
  return {{"vehicle", r.vehicle},
          {"planned", r.planned},
          {"plan_time", Finite(r.plan_time_s)},
          {"planned_t_f", Finite(r.planned_merge_time_s)},
          {"actual_t_f", Finite(r.actual_merge_time_s)},
          {"planned_terminal_speed", Finite(r.planned_terminal_speed_mps)},
          {"drawn_terminal_speed", Finite(r.drawn_terminal_speed_mps)},
          {"actual_merge_speed", Finite(r.actual_merge_speed_mps)},
          {"gap_to_leader_s", Optional(r.gap_to_leader_s)},
          {"leader", r.leader},
          {"gap_to_follower_s", Optional(r.gap_to_follower_s)},
          {"follower", r.follower},
          {"policy", r.policy},
          {"gain_status", r.gain_status},
          {"gain_message", r.gain_message},
          {"assigned_vehicles", r.assigned_vehicles},
          {"assigned_mu", r.assigned_mu},
          {"policy_latency_us", r.policy_latency_s * 1e6},
          {"peak_abs_accel_after", r.peak_abs_accel_after_mps2},
          {"max_accel_after", Finite(r.max_accel_after_mps2)},
          {"min_accel_after", Finite(r.min_accel_after_mps2)},
          {"window_s", r.window_s}};
}

json ToJson(const runtime::RunMetrics& m) {
  const double steps = static_cast<double>(std::max<std::int64_t>(1, m.steps));
  return {{"steps", m.steps},
          {"simulated_s", m.simulated_s},
          {"vehicles_seen", m.vehicles_seen},
          {"controlled_vehicles", m.controlled_vehicles},
          {"uncontrolled_vehicles", m.uncontrolled_vehicles},
          {"vehicles_arrived", m.vehicles_arrived},
          {"merges", m.merges},
          {"plans", m.plans},
          {"infeasible_plans", m.infeasible_plans},
          {"infeasible_reasons", m.infeasible_reasons},
          {"unplanned_merges", m.unplanned_merges},
          {"replans", m.replans},
          {"terminal_speed_fallbacks", m.terminal_speed_fallbacks},
          {"held_vehicle_steps", m.held_vehicle_steps},
          {"predictions", m.predictions},
          {"predictions_reused", m.predictions_reused},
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
  return {{"id", v.id},
          {"first_road", runtime::ToString(v.first_road)},
          {"merged", v.merged},
          {"entered", v.entered_s},
          {"last_seen", v.last_seen_s},
          {"peak_abs_accel", v.peak_abs_accel_mps2},
          {"integral_sq_accel", v.integral_sq_accel}};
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
  summary["complete"] = s.complete;
  summary["stop_reason"] = s.stop_reason;
  summary["reached_time_s"] = s.reached_time_s;
  summary["meta"] = ToJson(s.meta);
  summary["metrics"] = ToJson(s.metrics);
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

}  // namespace mergemu::config
