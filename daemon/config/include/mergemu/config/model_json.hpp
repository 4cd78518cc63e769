// JSON mappings of the model's structs: the parameters through their field lists
// (json_archive.hpp: FromJson reads strictly and validates, ToJson writes every field), input
// lines (initial conditions) and results (written).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "mergemu/config/json_archive.hpp"
#include "mergemu/model/closed_loop.hpp"
#include "mergemu/model/optimizer.hpp"
#include "mergemu/model/params.hpp"
#include "mergemu/model/sampling.hpp"

namespace mergemu::config {

// An initial condition {"positions": [m...], "speeds": [m/s...]} (leader first, absolute or
// relative positions), optionally with "mu": a number or one number per vehicle. The state is
// checked against Omega (spacings > L, speeds in [0, v_max]).
struct InitialCondition {
  model::PlatoonState state;
  Eigen::VectorXd mu;  // Empty when the line has no "mu".
};
[[nodiscard]] InitialCondition ParseInitialCondition(const nlohmann::json& j,
                                                     const model::ControllerParams& p,
                                                     const model::OptimizerOptions& mu_bounds);

// Checks one gain against [mu_min, mu_max]; `field` names it in the error.
void CheckMu(double mu, const std::string& field, const model::OptimizerOptions& mu_bounds);

}  // namespace mergemu::config
