#include "mergemu/config/model_json.hpp"

#include <cmath>
#include <sstream>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using nlohmann::json;

void FromJson(const json& j, const std::string& path, model::ControllerParams& out) {
  ObjectReader r(j, path);
  r.Read("min_spacing_m", out.min_spacing_m);
  r.Read("interaction_range_m", out.interaction_range_m);
  r.Read("desired_speed_mps", out.desired_speed_mps);
  r.Read("max_speed_mps", out.max_speed_mps);
  r.Read("smoothing_mps2", out.smoothing_mps2);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

void FromJson(const json& j, const std::string& path, model::HorizonOptions& out) {
  ObjectReader r(j, path);
  r.Read("horizon_s", out.horizon_s);
  r.Read("time_step_s", out.time_step_s);
  r.Read("max_step_halvings", out.max_step_halvings);
  std::string integrator = model::ToString(out.integrator);
  r.Read("integrator", integrator);
  if (!model::ParseIntegrator(integrator, out.integrator)) {
    throw ConfigError(r.PathOf("integrator"), "\"" + integrator + "\"",
                      "\"rk4_fixed\" (the reference) or \"dopri5\"");
  }
  std::string rule = out.cost_rule == model::CostRule::kRk4 ? "rk4" : "trapezoid";
  r.Read("cost_rule", rule);
  if (rule == "rk4") {
    out.cost_rule = model::CostRule::kRk4;
  } else if (rule == "trapezoid") {
    out.cost_rule = model::CostRule::kTrapezoid;
  } else {
    throw ConfigError(r.PathOf("cost_rule"), "\"" + rule + "\"", "\"rk4\" or \"trapezoid\"");
  }
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

void FromJson(const json& j, const std::string& path, model::AccelBounds& out) {
  ObjectReader r(j, path);
  r.Read("min_mps2", out.min_mps2);
  r.Read("max_mps2", out.max_mps2);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

void FromJson(const json& j, const std::string& path, model::OptimizerOptions& out) {
  ObjectReader r(j, path);
  r.Read("mu_min", out.mu_min);
  r.Read("mu_max", out.mu_max);
  r.Read("grid_points", out.grid_points);
  r.Read("brent_max_iterations", out.brent_max_iterations);
  r.Read("brent_bits", out.brent_bits);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

void FromJson(const json& j, const std::string& path, model::BoxDistribution& out) {
  ObjectReader r(j, path);
  r.Read("vehicles", out.vehicles);
  r.Read("spacing_min_m", out.spacing_min_m);
  r.Read("spacing_max_m", out.spacing_max_m);
  r.Read("speed_min_mps", out.speed_min_mps);
  r.Read("speed_max_mps", out.speed_max_mps);
  r.Finish();
  std::string message;
  ThrowIfInvalid(out.IsValid(&message), path, message);
}

json ToJson(const model::ControllerParams& p) {
  return {{"min_spacing_m", p.min_spacing_m},
          {"interaction_range_m", p.interaction_range_m},
          {"desired_speed_mps", p.desired_speed_mps},
          {"max_speed_mps", p.max_speed_mps},
          {"smoothing_mps2", p.smoothing_mps2}};
}

json ToJson(const model::HorizonOptions& h) {
  return {{"horizon_s", h.horizon_s},
          {"time_step_s", h.time_step_s},
          {"max_step_halvings", h.max_step_halvings},
          {"integrator", model::ToString(h.integrator)},
          {"cost_rule", h.cost_rule == model::CostRule::kRk4 ? "rk4" : "trapezoid"}};
}

json ToJson(const model::AccelBounds& b) {
  return {{"min_mps2", b.min_mps2}, {"max_mps2", b.max_mps2}};
}

json ToJson(const model::OptimizerOptions& o) {
  return {{"mu_min", o.mu_min},
          {"mu_max", o.mu_max},
          {"grid_points", o.grid_points},
          {"brent_max_iterations", o.brent_max_iterations},
          {"brent_bits", o.brent_bits}};
}

json ToJson(const model::BoxDistribution& b) {
  return {{"vehicles", b.vehicles},
          {"spacing_min_m", b.spacing_min_m},
          {"spacing_max_m", b.spacing_max_m},
          {"speed_min_mps", b.speed_min_mps},
          {"speed_max_mps", b.speed_max_mps}};
}

namespace {

Eigen::VectorXd ReadNumberArray(const json* v, const std::string& path) {
  if (v == nullptr) throw ConfigError(path, "(missing)", "an array of numbers");
  if (!v->is_array()) throw ConfigError(path, Show(*v), "an array of numbers");
  Eigen::VectorXd out(static_cast<Eigen::Index>(v->size()));
  for (std::size_t i = 0; i < v->size(); ++i) {
    const json& e = (*v)[i];
    const std::string element = path + "[" + std::to_string(i) + "]";
    if (!e.is_number()) throw ConfigError(element, Show(e), "a number");
    const double d = e.get<double>();
    if (!std::isfinite(d)) throw ConfigError(element, Show(e), "a finite number");
    out(static_cast<Eigen::Index>(i)) = d;
  }
  return out;
}

std::string Number(double v) {
  std::ostringstream out;
  out.precision(10);
  out << v;
  return out.str();
}

}  // namespace

void CheckMu(double mu, const std::string& field, const model::OptimizerOptions& mu_bounds) {
  if (!std::isfinite(mu) || mu < mu_bounds.mu_min || mu > mu_bounds.mu_max) {
    throw ConfigError(field, Number(mu),
                      "a gain in [mu_min, mu_max] = [" + Number(mu_bounds.mu_min) + ", " +
                          Number(mu_bounds.mu_max) + "]");
  }
}

InitialCondition ParseInitialCondition(const json& j, const model::ControllerParams& p,
                                       const model::OptimizerOptions& mu_bounds) {
  ObjectReader r(j, "");
  InitialCondition ic;
  ic.state.position_m = ReadNumberArray(r.Find("positions"), "positions");
  ic.state.speed_mps = ReadNumberArray(r.Find("speeds"), "speeds");
  if (const json* mu = r.Find("mu"); mu != nullptr) {
    if (mu->is_number()) {
      const double m = mu->get<double>();
      CheckMu(m, "mu", mu_bounds);
      ic.mu = Eigen::VectorXd::Constant(ic.state.position_m.size(), m);
    } else {
      ic.mu = ReadNumberArray(mu, "mu");
      if (ic.mu.size() != ic.state.position_m.size()) {
        throw ConfigError("mu", Show(*mu),
                          "a number or one gain per vehicle (" +
                              std::to_string(ic.state.position_m.size()) + ")");
      }
      for (Eigen::Index i = 0; i < ic.mu.size(); ++i) {
        CheckMu(ic.mu(i), "mu[" + std::to_string(i) + "]", mu_bounds);
      }
    }
  }
  r.Finish();
  const model::StateProblem problem = model::CheckState(p, ic.state);
  if (!problem.Ok()) {
    std::string field = problem.field;
    if (problem.index >= 0) field += "[" + std::to_string(problem.index) + "]";
    const bool count_problem = problem.index < 0;
    throw ConfigError(field,
                      count_problem ? Number(problem.value) + " elements" : Number(problem.value),
                      problem.expected);
  }
  return ic;
}

}  // namespace mergemu::config
