#include "mergemu/runtime/latency_histogram.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace mergemu::runtime {

std::size_t LatencyHistogram::BucketOf(double seconds) {
  const double us = seconds * 1e6;
  if (!(us >= 1.0)) return 0;  // Also NaN: a clock never gives one.
  const double k = std::floor(std::log2(us) * kPerOctave);
  if (k >= static_cast<double>(kSpan)) return kBuckets - 1;
  return static_cast<std::size_t>(k) + 1;
}

double LatencyHistogram::UpperEdgeS(std::size_t bucket) {
  if (bucket >= kBuckets - 1) return std::numeric_limits<double>::infinity();
  return 1e-6 * std::exp2(static_cast<double>(bucket) / kPerOctave);
}

void LatencyHistogram::Record(double seconds) {
  ++counts_[BucketOf(seconds)];
  ++count_;
  sum_s_ += seconds;
  max_s_ = std::max(max_s_, seconds);
}

double LatencyHistogram::Quantile(double q) const {
  if (count_ == 0) return 0.0;
  // The slack keeps q n from rounding up past a whole rank (0.99 * 100 = 99.000000000000014).
  const double exact = std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_) - 1e-9);
  const auto rank = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(exact));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBuckets; ++b) {
    seen += counts_[b];
    if (seen >= rank) return std::min(UpperEdgeS(b), max_s_);
  }
  return max_s_;
}

std::uint64_t LatencyHistogram::CountBelowEdge(double edge_s) const {
  std::uint64_t n = 0;
  for (std::size_t b = 0; b < kBuckets && UpperEdgeS(b) <= edge_s * (1.0 + 1e-12); ++b) {
    n += counts_[b];
  }
  return n;
}

void StepLatency::Add(double step_s, const char* longest_phase, double time_s) {
  if (histogram.count() == 0 || step_s > histogram.max_s()) {
    worst_time_s = time_s;
    worst_phase = longest_phase;
  }
  histogram.Record(step_s);
}

}  // namespace mergemu::runtime
