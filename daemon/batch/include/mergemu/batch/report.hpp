// What a batch report decides from the statistics and the runs, apart from any file format: which
// metrics are measurements of the machine rather than of the traffic, how two copies of a run
// (from two shard directories) are reconciled, which merge the trajectory plots show, and the
// sentence that states a paired difference with its interval.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "mergemu/batch/statistics.hpp"

namespace mergemu::batch {

// True for a metric that times the machine (wall_s, *_wall_s, *_us_per_step, steps_per_second):
// it differs between two runs of the same seeded simulation, so it is neither compared between
// copies of a run nor shown in the report's tables.
[[nodiscard]] bool IsWallClockMetric(const std::string& name);

// Of several copies of runs (the runs of every shard directory given, `runs[k]` read from
// `sources[k]`), one per (seed, policy): a complete copy over an incomplete one, else the first.
// Two complete copies must agree on every metric that is not wall-clock; otherwise nullopt with
// `message` naming the seed, policy, metric, both values and both sources. Returns indices into
// `runs`, ordered by seed, then by the order of `policies`.
[[nodiscard]] std::optional<std::vector<std::size_t>> Deduplicate(
    const std::vector<RunResult>& runs, const std::vector<std::string>& sources,
    const std::vector<std::string>& policies, std::string* message);

// The merge the trajectory plots show: the one with the largest finite peak |a| of the merged
// vehicle after its merge (under the baseline), the earliest of equal ones; nullopt when none
// has a finite value.
[[nodiscard]] std::optional<std::size_t> LargestPeakMerge(
    const std::vector<double>& peak_abs_accel_after_mps2);

// "learned lowers the merging vehicles' mean peak |a| by 73.2 % (95 % CI [70.1 %, 76.0 %], 10
// paired seeds)": `subject` names the metric; the verb follows the sign of the relative
// difference; an interval that includes 0 is said to; a difference of 0 in every seed is "leaves
// ... unchanged"; a missing comparison is said to be one.
[[nodiscard]] std::string ChangeSentence(const std::string& policy, const std::string& subject,
                                         const PairedDifference& d, double confidence);

// A percentile-bootstrap interval over fewer paired seeds than this is too narrow to be read as
// a 95 % interval (the resamples can only recombine the few seeds there are): the report warns.
inline constexpr std::size_t kMinPairedSeeds = 10;

// The report's warning when some stated interval rests on fewer than kMinPairedSeeds paired
// seeds ("Warning: 12 of the 12 intervals above rest on fewer than 10 paired seeds (the fewest:
// 2) ..."); empty when none does. Only comparisons with an interval count.
[[nodiscard]] std::string FewSeedsWarning(const std::vector<PairedDifference>& differences);

// A plot axis over data in [lo, hi] that does not magnify noise: when hi - lo is below
// max(kMinRelativeSpan * max(|lo|, |hi|), kMinAbsoluteSpan), the range of that span centred on
// the data (2 s +- 5e-5 is drawn over [1.9, 2.1], not [1.99995, 2.00005]); nullopt, for
// gnuplot's own autoscale, when the data span enough or are not finite.
inline constexpr double kMinRelativeSpan = 0.1;
inline constexpr double kMinAbsoluteSpan = 0.1;
struct AxisRange {
  double lo{0.0};
  double hi{0.0};
};
[[nodiscard]] std::optional<AxisRange> WidenedRange(double lo, double hi);

}  // namespace mergemu::batch
