// The batch report's figures, drawn by gnuplot as a child process from data files and scripts
// written into DIR/plots/ (so a user can edit a script and run `gnuplot NAME.gp` there again):
// * merge.{png,svg}: for the plot seed, acceleration and speed over time of one merging vehicle,
//   its leader and its follower at the merge, each policy side by side (seed Figs. 7-8, 10-11).
//   The merge is the one with the largest peak |a| of the merged vehicle after its merge under
//   the baseline; the other policies show the same vehicle id (same seed, same demand) with
//   their own leader and follower. Acceleration is the realised one, (v_k - v_{k-1}) / dt from
//   trajectories.csv, from 10 s before the merge to 30 s after it.
// * metrics.{png,svg}: box plots of the main metrics per policy over the seeds, each seed a point.
// * mu.{png,svg}: the gains assigned at each merge of the plot seed (merges.jsonl assigned_mu),
//   every assigned value and the mean per merge, each policy in its own colour.
// * time_space-<policy>.{png,svg}: for the plot seed, each policy's time-space diagram of the
//   main road, as `mergemu plot` draws a run (time_space.hpp).
// * demand.{png,svg}: throughput through the merge, ramp delay (median, p95) and the share of
//   the ramp served per run against the main road's demand, with the mean per demand level and
//   policy; drawn only when the runs span two demand levels or more (batches at several
//   --main-flow levels, distinct seeds, merged by `mergemu report`).
// * penetration.{png,svg}: the main metrics per run against the share of vehicles controlled,
//   with the mean per penetration and policy; drawn only when the runs span two penetration
//   rates or more (`mergemu batch --penetrations`).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/batch/statistics.hpp"
#include "report_outputs.hpp"

namespace mergemu::cli {

struct Figure {
  std::string name;  // plots/<name>.png and plots/<name>.svg.
  std::string title;
  std::string caption;
  bool drawn{false};  // Both files exist and are not empty.
  std::string absent_reason;
};

struct PlotsResult {
  std::vector<Figure> figures;
  bool drawn{false};  // Every figure drawn.
  std::string note;   // Why figures are absent (gnuplot missing or failed, no data).
  nlohmann::json meta = nlohmann::json::object();  // Plot seed, chosen merge, per policy.
};

// The report's main metrics as present in the comparison: (metric name, what it measures as a
// noun phrase, unit, panel title). Summaries name some with and some without a unit suffix; both
// are looked for.
struct MainMetric {
  std::string name;
  std::string subject;
  std::string unit;
  std::string title;  // A figure panel's: words and the unit, no metric key.
};
[[nodiscard]] std::vector<MainMetric> MainMetrics(const batch::Comparison& comparison);

[[nodiscard]] PlotsResult WritePlots(const BatchOutputs& batch, const batch::Comparison& comparison,
                                     const std::filesystem::path& dir, std::ostream& err);

}  // namespace mergemu::cli
