#include "mergemu/config/coordinator_json.hpp"

#include <cmath>
#include <limits>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using nlohmann::json;

namespace {

void Validate(bool ok, const std::string& path, const std::string& message) {
  ThrowIfInvalid(ok, path, message);
}

template <typename T>
void ValidateSection(const T& section, const std::string& path) {
  std::string message;
  Validate(section.IsValid(&message), path, message);
}

// A string enum: `names` and `values` in the same order.
template <typename Enum, std::size_t N>
void ReadEnum(ObjectReader& r, const char* key, const char* const (&names)[N],
              const Enum (&values)[N], Enum& field) {
  const json* v = r.Find(key);
  if (v == nullptr) return;
  std::string expected = "one of";
  for (std::size_t i = 0; i < N; ++i) {
    expected += std::string(i == 0 ? " \"" : ", \"") + names[i] + "\"";
  }
  if (!v->is_string()) throw ConfigError(r.PathOf(key), Show(*v), expected);
  const std::string s = v->get<std::string>();
  for (std::size_t i = 0; i < N; ++i) {
    if (s == names[i]) {
      field = values[i];
      return;
    }
  }
  throw ConfigError(r.PathOf(key), Show(*v), expected);
}

constexpr const char* kTerminalNames[] = {"uniform", "fixed", "match_main_road"};
constexpr coordinator::TerminalSpeedMode kTerminalValues[] = {
    coordinator::TerminalSpeedMode::kUniform, coordinator::TerminalSpeedMode::kFixed,
    coordinator::TerminalSpeedMode::kMatchMainRoad};
constexpr const char* kGainNames[] = {"fixed", "learned", "optimal"};
constexpr coordinator::GainPolicyKind kGainValues[] = {coordinator::GainPolicyKind::kFixed,
                                                       coordinator::GainPolicyKind::kLearned,
                                                       coordinator::GainPolicyKind::kOptimal};

double RequiredNumber(ObjectReader& r, const char* key) {
  const json* v = r.Find(key);
  if (v == nullptr) throw ConfigError(r.PathOf(key), "(missing)", "a number");
  double d = 0.0;
  r.Read(key, d);
  return d;
}

std::vector<double> NumberArray(const json& v, const std::string& path) {
  if (!v.is_array()) throw ConfigError(path, Show(v), "an array of numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string element = path + "[" + std::to_string(i) + "]";
    if (!v[i].is_number()) throw ConfigError(element, Show(v[i]), "a number");
    const double d = v[i].get<double>();
    if (!std::isfinite(d)) throw ConfigError(element, Show(v[i]), "a finite number");
    out.push_back(d);
  }
  return out;
}

json Nullable(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

void FromJson(const json& j, const std::string& path, coordinator::PlannerParams& out) {
  ObjectReader r(j, path);
  r.Read("standstill_gap_m", out.standstill_gap_m);
  r.Read("time_headway_s", out.time_headway_s);
  r.Read("min_time_gap_s", out.min_time_gap_s);
  r.Read("min_speed_mps", out.min_speed_mps);
  r.Read("max_speed_mps", out.max_speed_mps);
  r.Read("min_accel_mps2", out.min_accel_mps2);
  r.Read("max_accel_mps2", out.max_accel_mps2);
  r.Read("ramp_zone_length_m", out.ramp_zone_length_m);
  r.Read("tolerance_s", out.tolerance_s);
  r.Read("scan_step_s", out.scan_step_s);
  r.Finish();
  ValidateSection(out, path);
}

void FromJson(const json& j, const std::string& path, coordinator::ZoneParams& out) {
  ObjectReader r(j, path);
  r.Read("upstream_m", out.upstream_m);
  r.Read("downstream_m", out.downstream_m);
  r.Read("max_vehicles", out.max_vehicles);
  r.Finish();
  ValidateSection(out, path);
}

void FromJson(const json& j, const std::string& path, coordinator::TerminalSpeedPolicy& out) {
  ObjectReader r(j, path);
  ReadEnum(r, "policy", kTerminalNames, kTerminalValues, out.mode);
  r.Read("uniform_min_mps", out.uniform_min_mps);
  r.Read("fixed_mps", out.fixed_mps);
  long seed = static_cast<long>(out.seed);
  r.Read("seed", seed);
  if (seed < 0) throw ConfigError(r.PathOf("seed"), std::to_string(seed), "an integer >= 0");
  out.seed = static_cast<std::uint64_t>(seed);
  r.Finish();
  ValidateSection(out, path);
}

void FromJson(const json& j, const std::string& path, coordinator::GainPolicyParams& out) {
  ObjectReader r(j, path);
  ReadEnum(r, "policy", kGainNames, kGainValues, out.kind);
  r.Read("fixed_mu", out.fixed_mu);
  r.Read("weights", out.weights_file);
  r.Finish();
  // The struct's message names its field (weights_file); the config's key is "weights".
  if (out.kind == coordinator::GainPolicyKind::kLearned && out.weights_file.empty()) {
    throw ConfigError(r.PathOf("weights"), "\"\"", "the network's weights file (policy learned)");
  }
  ValidateSection(out, path);
}

void FromJson(const json& j, const std::string& path, coordinator::CooperationParams& out) {
  ObjectReader r(j, path);
  r.Read("enabled", out.enabled);
  r.Read("max_push_mps2", out.max_push_mps2);
  r.Read("width_m", out.width_m);
  r.Read("time_margin_s", out.time_margin_s);
  r.Read("ramp_in_s", out.ramp_in_s);
  r.Read("check_margin_s", out.check_margin_s);
  r.Read("candidate_step_s", out.candidate_step_s);
  r.Read("max_candidates", out.max_candidates);
  r.Read("time_step_s", out.time_step_s);
  r.Finish();
  ValidateSection(out, path);
}

void FromJson(const json& j, const std::string& path, coordinator::CoordinatorParams& out) {
  ObjectReader r(j, path);
  if (const json* v = r.Find("planner")) FromJson(*v, JoinPath(path, "planner"), out.planner);
  if (const json* v = r.Find("zone")) FromJson(*v, JoinPath(path, "zone"), out.zone);
  if (const json* v = r.Find("terminal_speed")) {
    FromJson(*v, JoinPath(path, "terminal_speed"), out.terminal_speed);
  }
  if (const json* v = r.Find("gain")) FromJson(*v, JoinPath(path, "gain"), out.gain);
  if (const json* v = r.Find("prediction")) {
    FromJson(*v, JoinPath(path, "prediction"), out.prediction);
  }
  if (const json* v = r.Find("cooperation")) {
    FromJson(*v, JoinPath(path, "cooperation"), out.cooperation);
  }
  r.Finish();
  ValidateSection(out, path);
}

json ToJson(const coordinator::PlannerParams& p) {
  return {{"standstill_gap_m", p.standstill_gap_m}, {"time_headway_s", p.time_headway_s},
          {"min_time_gap_s", p.min_time_gap_s},     {"min_speed_mps", p.min_speed_mps},
          {"max_speed_mps", p.max_speed_mps},       {"min_accel_mps2", p.min_accel_mps2},
          {"max_accel_mps2", p.max_accel_mps2},     {"ramp_zone_length_m", p.ramp_zone_length_m},
          {"tolerance_s", p.tolerance_s},           {"scan_step_s", p.scan_step_s}};
}

json ToJson(const coordinator::ZoneParams& z) {
  return {{"upstream_m", z.upstream_m},
          {"downstream_m", z.downstream_m},
          {"max_vehicles", z.max_vehicles}};
}

json ToJson(const coordinator::TerminalSpeedPolicy& t) {
  return {{"policy", coordinator::ToString(t.mode)},
          {"uniform_min_mps", t.uniform_min_mps},
          {"fixed_mps", t.fixed_mps},
          {"seed", t.seed}};
}

json ToJson(const coordinator::GainPolicyParams& g) {
  return {{"policy", coordinator::ToString(g.kind)},
          {"fixed_mu", g.fixed_mu},
          {"weights", g.weights_file}};
}

json ToJson(const coordinator::CooperationParams& c) {
  return {{"enabled", c.enabled},
          {"max_push_mps2", c.max_push_mps2},
          {"width_m", c.width_m},
          {"time_margin_s", c.time_margin_s},
          {"ramp_in_s", c.ramp_in_s},
          {"check_margin_s", c.check_margin_s},
          {"candidate_step_s", c.candidate_step_s},
          {"max_candidates", c.max_candidates},
          {"time_step_s", c.time_step_s}};
}

json ToJson(const coordinator::CoordinatorParams& c) {
  return {{"planner", ToJson(c.planner)}, {"cooperation", ToJson(c.cooperation)},
          {"zone", ToJson(c.zone)},       {"terminal_speed", ToJson(c.terminal_speed)},
          {"gain", ToJson(c.gain)},       {"prediction", ToJson(c.prediction)}};
}

PlanMergeInput ParsePlanMergeInput(const json& j, const model::ControllerParams& controller,
                                   const model::OptimizerOptions& mu_bounds) {
  ObjectReader r(j, "");
  PlanMergeInput in;
  coordinator::MergeRequest& q = in.request;
  q.time_s = RequiredNumber(r, "time");
  q.position_m = RequiredNumber(r, "position");
  q.speed_mps = RequiredNumber(r, "speed");
  if (q.speed_mps < 0.0) throw ConfigError("speed", Show(j["speed"]), "a speed >= 0");
  if (r.Find("terminal_speed") != nullptr) {
    double v = 0.0;
    r.Read("terminal_speed", v);
    if (v <= 0.0) throw ConfigError("terminal_speed", Show(j["terminal_speed"]), "a speed > 0");
    in.terminal_speed_mps = v;
    q.terminal_speed_mps = v;
  }
  if (r.Find("vehicle") != nullptr) {
    long id = 0;
    r.Read("vehicle", id);
    if (id < 0) throw ConfigError("vehicle", std::to_string(id), "an integer >= 0");
    in.vehicle = static_cast<std::uint64_t>(id);
  }
  if (const json* v = r.Find("main_arrivals")) {
    q.main_arrival_times_s = NumberArray(*v, "main_arrivals");
  }
  if (const json* v = r.Find("ramp_plans")) {
    if (!v->is_array()) throw ConfigError("ramp_plans", Show(*v), "an array of plans");
    for (std::size_t i = 0; i < v->size(); ++i) {
      const std::string path = "ramp_plans[" + std::to_string(i) + "]";
      ObjectReader pr((*v)[i], path);
      const double tf = RequiredNumber(pr, "t_f");
      const json* c = pr.Find("coefficients");
      if (c == nullptr) throw ConfigError(path + ".coefficients", "(missing)", "[a, b, c, d]");
      const std::vector<double> abcd = NumberArray(*c, path + ".coefficients");
      if (abcd.size() != 4) throw ConfigError(path + ".coefficients", Show(*c), "[a, b, c, d]");
      pr.Finish();
      // Re-expanded about this request's time: the plan is only evaluated from now on.
      q.ramp_plans.push_back(coordinator::CubicTrajectory::FromSeedCoefficients(
          Eigen::Vector4d(abcd[0], abcd[1], abcd[2], abcd[3]), q.time_s, tf));
    }
  }
  if (const json* v = r.Find("main_road")) {
    try {
      in.main_road = ParseInitialCondition(*v, controller, mu_bounds);
    } catch (const ConfigError& e) {
      throw ConfigError(JoinPath("main_road", e.path()), e.value(), e.expected());
    }
  }
  r.Finish();
  return in;
}

json ToJson(const coordinator::MergePlan& plan) {
  json out;
  out["status"] = coordinator::ToString(plan.status);
  out["reason"] = coordinator::ToString(plan.reason);
  out["message"] = plan.message;
  out["evaluations"] = plan.evaluations;
  if (!plan.Planned()) {
    for (const char* key : {"t_f", "coefficients", "max_accel", "min_accel", "min_speed",
                            "max_speed", "terminal_speed", "min_gap_margin", "min_time_gap"}) {
      out[key] = nullptr;
    }
    return out;
  }
  const coordinator::CubicTrajectory& c = plan.trajectory;
  const Eigen::Vector4d k = c.SeedCoefficients();
  const coordinator::MergeTimeCheck& m = plan.check;
  out["t_f"] = c.end_time_s();
  out["coefficients"] = {k(0), k(1), k(2), k(3)};
  out["max_accel"] = std::max(m.start_accel_mps2, m.end_accel_mps2);
  out["min_accel"] = std::min(m.start_accel_mps2, m.end_accel_mps2);
  out["min_speed"] = m.min_speed_mps;
  out["max_speed"] = m.max_speed_mps;
  out["terminal_speed"] = c.Speed(c.end_time_s());
  out["min_gap_margin"] = Nullable(m.min_gap_margin_m);
  out["min_time_gap"] = Nullable(m.min_time_gap_s);
  return out;
}

}  // namespace mergemu::config
