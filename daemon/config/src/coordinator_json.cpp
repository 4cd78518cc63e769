#include "mergemu/config/coordinator_json.hpp"

#include <cmath>
#include <limits>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using nlohmann::json;

namespace {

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
