// The latency of the loop's steps: a fixed-memory histogram of durations for percentiles over a run
// of any length: O(1) per sample, 16 log-spaced buckets per octave (each 2^(1/16) - 1 = 4.4 % wide)
// from 1 us to 2^kOctaves us (about 33 s), one bucket below and one above. A percentile q is the
// upper edge of the bucket holding the sample of rank max(1, ceil(q n)) in increasing order, capped
// at the largest sample (exact for the maximum, at most 4.4 % above the true value otherwise).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace mergemu::runtime {

class LatencyHistogram {
 public:
  static constexpr int kPerOctave = 16;
  static constexpr int kOctaves = 25;
  // Bucket 0: below 1 us; bucket i in 1..kSpan: [2^((i-1)/16), 2^(i/16)) us; the last: above.
  static constexpr std::size_t kSpan = static_cast<std::size_t>(kPerOctave * kOctaves);
  static constexpr std::size_t kBuckets = kSpan + 2;

  void Record(double seconds);

  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] double sum_s() const { return sum_s_; }
  [[nodiscard]] double max_s() const { return max_s_; }
  // q in [0, 1]; 0 without samples.
  [[nodiscard]] double Quantile(double q) const;

  // The bucket a duration falls in, and a bucket's upper edge in seconds (+inf for the last).
  [[nodiscard]] static std::size_t BucketOf(double seconds);
  [[nodiscard]] static double UpperEdgeS(std::size_t bucket);
  [[nodiscard]] std::uint64_t bucket_count(std::size_t bucket) const { return counts_[bucket]; }
  // The samples in the buckets whose upper edge is at most `edge_s`: the samples below edge_s
  // when it is a bucket edge (the Prometheus export uses the octave edges 2^k us).
  [[nodiscard]] std::uint64_t CountBelowEdge(double edge_s) const;

 private:
  std::array<std::uint64_t, kBuckets> counts_{};
  std::uint64_t count_{0};
  double sum_s_{0.0};
  double max_s_{0.0};
};

// Every step's latency, and when the slowest step was and which of its phases took longest.
struct StepLatency {
  LatencyHistogram histogram;
  double worst_time_s{0.0};         // Simulation time at the end of the slowest step.
  const char* worst_phase{"none"};  // A static name (step_clock.hpp's ToString(Phase)).

  void Add(double step_s, const char* longest_phase, double time_s);
};

}  // namespace mergemu::runtime
