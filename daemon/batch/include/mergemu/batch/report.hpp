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

}  // namespace mergemu::batch
