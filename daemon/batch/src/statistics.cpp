#include "mergemu/batch/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <stdexcept>
#include <utility>

#include "mergemu/common/fnv1a.hpp"
#include "mergemu/model/sampling.hpp"
#include "mergemu/model/statistics.hpp"

namespace mergemu::batch {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double StandardDeviation(const std::vector<double>& values) {
  if (values.size() < 2) return kNaN;
  const double mean = model::Mean(values);
  double sum_sq = 0.0;
  for (double v : values) sum_sq += (v - mean) * (v - mean);
  return std::sqrt(sum_sq / static_cast<double>(values.size() - 1));
}

SampleStats Describe(const std::vector<double>& values) {
  SampleStats s;
  s.count = values.size();
  if (values.empty()) {
    s.mean = s.median = s.sd = s.q1 = s.q3 = s.iqr = s.min = s.max = kNaN;
    return s;
  }
  const model::Quartiles q = model::QuartilesOf(values);
  s.mean = model::Mean(values);
  s.median = q.median;
  s.sd = StandardDeviation(values);
  s.q1 = q.q1;
  s.q3 = q.q3;
  s.iqr = q.q3 - q.q1;
  const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
  s.min = *lo;
  s.max = *hi;
  return s;
}

std::optional<common::FieldError> BootstrapParams::Validate() const {
  if (resamples < 1) return common::Invalid("resamples", resamples, "at least 1");
  if (!(confidence > 0.0 && confidence < 1.0)) {
    return common::Invalid("confidence", confidence, "a value in (0, 1)");
  }
  return std::nullopt;
}

const char* ToString(PairedStatus status) {
  switch (status) {
    case PairedStatus::kOk:
      return "ok";
    case PairedStatus::kNoPairs:
      return "no_pairs";
  }
  return "unknown";
}

PairedDifference PairedBootstrap(const std::vector<double>& baseline,
                                 const std::vector<double>& treatment,
                                 const BootstrapParams& params, std::uint64_t stream) {
  if (baseline.size() != treatment.size())
    throw std::invalid_argument("PairedBootstrap: " + std::to_string(baseline.size()) +
                                " baseline values against " + std::to_string(treatment.size()));
  PairedDifference d;
  d.pairs = baseline.size();
  if (d.pairs == 0) {
    d.status = PairedStatus::kNoPairs;
    d.message = "no seed completed under both policies";
    d.baseline_mean = d.treatment_mean = d.mean_difference = d.ci_low = d.ci_high = kNaN;
    d.relative_difference = d.relative_ci_low = d.relative_ci_high = kNaN;
    return d;
  }
  d.status = PairedStatus::kOk;
  d.baseline_mean = model::Mean(baseline);
  d.treatment_mean = model::Mean(treatment);
  d.mean_difference = d.treatment_mean - d.baseline_mean;
  d.relative_difference = d.baseline_mean != 0.0 ? d.mean_difference / d.baseline_mean : kNaN;

  // Resampling seeds (not values) keeps each seed's two runs together: that pairing is what
  // removes the seed-to-seed variation of the traffic from the comparison.
  const std::size_t n = d.pairs;
  std::vector<double> differences(params.resamples);
  std::vector<double> relatives(params.resamples);
  bool relative_defined = true;
  model::SplitMix64 rng = model::StreamFor(params.seed, stream);
  for (std::size_t b = 0; b < params.resamples; ++b) {
    double sum_base = 0.0;
    double sum_treat = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const auto i = static_cast<std::size_t>(rng.Next() % n);
      sum_base += baseline[i];
      sum_treat += treatment[i];
    }
    const double base_mean = sum_base / static_cast<double>(n);
    differences[b] = (sum_treat - sum_base) / static_cast<double>(n);
    if (base_mean == 0.0) relative_defined = false;
    relatives[b] = relative_defined ? differences[b] / base_mean : kNaN;
  }
  const double tail = (1.0 - params.confidence) / 2.0;
  d.ci_low = model::Quantile(differences, tail);
  d.ci_high = model::Quantile(differences, 1.0 - tail);
  if (relative_defined && std::isfinite(d.relative_difference)) {
    d.relative_ci_low = model::Quantile(relatives, tail);
    d.relative_ci_high = model::Quantile(std::move(relatives), 1.0 - tail);
  } else {
    d.relative_ci_low = d.relative_ci_high = kNaN;
  }
  return d;
}

namespace {

// value[policy][seed] of one metric: the complete runs with a finite value.
std::vector<std::map<std::uint64_t, double>> ValuesByPolicy(
    const std::vector<RunResult>& runs, const std::vector<std::string>& policies,
    const std::string& name) {
  std::vector<std::map<std::uint64_t, double>> by_policy(policies.size());
  for (const RunResult& r : runs) {
    if (!r.complete) continue;
    const auto p = std::find(policies.begin(), policies.end(), r.policy);
    const auto it = r.metrics.find(name);
    if (p == policies.end() || it == r.metrics.end() || !std::isfinite(it->second)) continue;
    by_policy[static_cast<std::size_t>(p - policies.begin())][r.seed] = it->second;
  }
  return by_policy;
}

// The seeds both have, as two aligned vectors.
std::pair<std::vector<double>, std::vector<double>> Paired(
    const std::map<std::uint64_t, double>& baseline,
    const std::map<std::uint64_t, double>& treatment) {
  std::pair<std::vector<double>, std::vector<double>> pairs;
  for (const auto& [seed, v] : treatment) {
    const auto b = baseline.find(seed);
    if (b == baseline.end()) continue;
    pairs.first.push_back(b->second);
    pairs.second.push_back(v);
  }
  return pairs;
}

}  // namespace

Comparison Compare(const std::vector<RunResult>& runs, const std::vector<std::string>& policies,
                   const BootstrapParams& params, const std::vector<std::size_t>& baselines) {
  Comparison c;
  c.policies = policies;
  std::set<std::string> names;
  for (const RunResult& r : runs) {
    if (!r.complete) continue;
    for (const auto& [name, value] : r.metrics) names.insert(name);
  }
  const auto baseline_of = [&](std::size_t p) { return baselines.empty() ? 0 : baselines.at(p); };
  for (const std::string& name : names) {
    MetricComparison m;
    m.metric = name;
    const std::vector<std::map<std::uint64_t, double>> by_policy =
        ValuesByPolicy(runs, policies, name);
    for (std::size_t p = 0; p < policies.size(); ++p) {
      std::vector<double> values;
      for (const auto& [seed, v] : by_policy[p]) values.push_back(v);
      m.per_policy.push_back({policies[p], Describe(values)});
    }
    for (std::size_t p = 0; p < policies.size(); ++p) {
      const std::size_t b = baseline_of(p);
      if (b == p) continue;
      const auto [base, treat] = Paired(by_policy[b], by_policy[p]);
      m.vs_baseline.push_back(
          {policies[p], policies[b],
           PairedBootstrap(base, treat, params, common::Fnv1a64(name + "|" + policies[p]))});
    }
    c.metrics.push_back(std::move(m));
  }
  return c;
}

}  // namespace mergemu::batch
