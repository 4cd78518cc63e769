#include "mergemu/config/batch_json.hpp"

#include <cmath>

namespace mergemu::config {
namespace {

using nlohmann::json;

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json ToJson(const batch::SampleStats& s) {
  return {{"count", s.count},     {"mean", Finite(s.mean)}, {"median", Finite(s.median)},
          {"sd", Finite(s.sd)},   {"q1", Finite(s.q1)},     {"q3", Finite(s.q3)},
          {"iqr", Finite(s.iqr)}, {"min", Finite(s.min)},   {"max", Finite(s.max)}};
}

json ToJson(const batch::PairedDifference& d) {
  json j = {{"status", batch::ToString(d.status)},
            {"pairs", d.pairs},
            {"baseline_mean", Finite(d.baseline_mean)},
            {"policy_mean", Finite(d.treatment_mean)},
            {"mean_difference", Finite(d.mean_difference)},
            {"ci_low", Finite(d.ci_low)},
            {"ci_high", Finite(d.ci_high)},
            {"relative_difference", Finite(d.relative_difference)},
            {"relative_ci_low", Finite(d.relative_ci_low)},
            {"relative_ci_high", Finite(d.relative_ci_high)}};
  if (!d.message.empty()) j["message"] = d.message;
  return j;
}

json ToJson(const batch::BootstrapParams& p) {
  return {{"method", "percentile, paired resampling of seeds"},
          {"resamples", p.resamples},
          {"confidence", p.confidence},
          {"seed", p.seed}};
}

json ToJson(const batch::Comparison& c) {
  json metrics = json::object();
  for (const batch::MetricComparison& m : c.metrics) {
    json per_policy = json::object();
    for (const batch::PolicyStats& p : m.per_policy) per_policy[p.policy] = ToJson(p.stats);
    json vs = json::object();
    for (const batch::PolicyDifference& p : m.vs_baseline) {
      vs[p.policy] = ToJson(p.difference);
      vs[p.policy]["baseline"] = p.baseline;
    }
    metrics[m.metric] = {{"per_policy", per_policy}, {"vs_baseline", vs}};
  }
  return {{"baseline", c.policies.empty() ? json(nullptr) : json(c.policies.front())},
          {"policies", c.policies},
          {"metrics", metrics}};
}

}  // namespace mergemu::config
