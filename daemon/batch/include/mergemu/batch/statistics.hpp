// Statistics of a batch of seeded runs: per policy, the mean, median and spread of each metric;
// per policy against the baseline, the paired difference over the seeds both completed, with a
// seeded percentile-bootstrap confidence interval (Efron & Tibshirani 1993, ch. 13).
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/common/field_error.hpp"
#include "mergemu/common/name_value.hpp"

namespace mergemu::batch {

// Location and spread of one sample. Quantiles are Hyndman & Fan type 7 (model::Quantile).
// sd is the sample standard deviation sqrt(sum (x - mean)^2 / (n - 1)), NaN for n < 2; every
// field but count is NaN for an empty sample.
struct SampleStats {
  std::size_t count{0};
  double mean{0.0};
  double median{0.0};
  double sd{0.0};
  double q1{0.0};
  double q3{0.0};
  double iqr{0.0};  // q3 - q1.
  double min{0.0};
  double max{0.0};
};
[[nodiscard]] SampleStats Describe(const std::vector<double>& values);
[[nodiscard]] double StandardDeviation(const std::vector<double>& values);

// The bootstrap: `resamples` resamples of the n seed pairs, drawn with replacement from
// model::StreamFor(seed, stream) where `stream` names the (metric, policy) comparison, so every
// interval is a pure function of the data and the recorded seed. The interval is the percentile
// interval: the (1 - confidence)/2 and (1 + confidence)/2 quantiles of the resampled statistics.
struct BootstrapParams {
  std::size_t resamples{10000};
  double confidence{0.95};
  std::uint64_t seed{20260613};

  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(MERGEMU_NVP(resamples));
    a->Visit(MERGEMU_NVP(confidence));
    a->Visit(MERGEMU_NVP(seed));
  }
  [[nodiscard]] std::optional<common::FieldError> Validate() const;
};

enum class PairedStatus { kOk, kNoPairs };
[[nodiscard]] const char* ToString(PairedStatus status);

// d_s = treatment_s - baseline_s over the paired seeds s; mean_difference = mean_s d_s with
// its interval, and the relative change mean_difference / mean_s baseline_s with its interval
// (the ratio recomputed in each resample). The relative difference is NaN when the baseline
// mean is 0, its interval when the baseline mean of any resample is 0.
struct PairedDifference {
  PairedStatus status{PairedStatus::kNoPairs};
  std::string message;
  std::size_t pairs{0};
  double baseline_mean{0.0};
  double treatment_mean{0.0};
  double mean_difference{0.0};
  double ci_low{0.0};
  double ci_high{0.0};
  double relative_difference{0.0};
  double relative_ci_low{0.0};
  double relative_ci_high{0.0};
};

// Throws std::invalid_argument when the vectors differ in length (a caller's bug).
[[nodiscard]] PairedDifference PairedBootstrap(const std::vector<double>& baseline,
                                               const std::vector<double>& treatment,
                                               const BootstrapParams& params, std::uint64_t stream);

// One run's outcome as the comparison sees it: its numeric metrics when it completed.
struct RunResult {
  std::uint64_t seed{0};
  std::string policy;
  bool complete{false};
  std::map<std::string, double> metrics;
};

struct PolicyStats {
  std::string policy;
  SampleStats stats;
};
struct PolicyDifference {
  std::string policy;
  std::string baseline;  // The policy it is compared against.
  PairedDifference difference;
};
struct MetricComparison {
  std::string metric;
  std::vector<PolicyStats> per_policy;        // In the order of `policies`.
  std::vector<PolicyDifference> vs_baseline;  // Every policy but the baselines, in order.
};
struct Comparison {
  std::vector<std::string> policies;      // policies[0] is the baseline.
  std::vector<MetricComparison> metrics;  // Sorted by name; every metric any complete run has.
};

// Only complete runs with a finite value of a metric count towards it; a pair needs both the
// baseline's and the policy's run of the same seed. `baselines[p]` is the index of the policy p
// is compared against (p itself: p is a baseline, compared with none); empty: policies[0] for
// every policy (a penetration sweep compares within each penetration, batch::BaselineIndices).
[[nodiscard]] Comparison Compare(const std::vector<RunResult>& runs,
                                 const std::vector<std::string>& policies,
                                 const BootstrapParams& params,
                                 const std::vector<std::size_t>& baselines = {});

}  // namespace mergemu::batch
