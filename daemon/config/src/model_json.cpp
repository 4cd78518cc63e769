#include "mergemu/config/model_json.hpp"

#include <cmath>
#include "mergemu/common/number.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using nlohmann::json;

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

}  // namespace

void CheckMu(double mu, const std::string& field, const model::OptimizerOptions& mu_bounds) {
  if (!std::isfinite(mu) || mu < mu_bounds.mu_min || mu > mu_bounds.mu_max) {
    throw ConfigError(field, common::FormatNumber(mu),
                      "a gain in [mu_min, mu_max] = [" + common::FormatNumber(mu_bounds.mu_min) +
                          ", " + common::FormatNumber(mu_bounds.mu_max) + "]");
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
                      count_problem ? common::FormatNumber(problem.value) + " elements"
                                    : common::FormatNumber(problem.value),
                      problem.expected);
  }
  return ic;
}

}  // namespace mergemu::config
