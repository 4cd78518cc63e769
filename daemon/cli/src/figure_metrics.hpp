// The batch report's metrics figure: box plots of the main metrics per policy over the seeds,
// each seed a point, each panel titled in words with its unit and its axis at least a
// minimum span wide (so that seeds agreeing to four digits are drawn as agreeing).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "gnuplot.hpp"
#include "mergemu/batch/statistics.hpp"
#include "mergemu/config/batch_json.hpp"
#include "report_outputs.hpp"

namespace mergemu::cli {

// A main metric of the report: its key in summary.json and comparison.json, what it measures as
// a noun phrase (for sentences), a title in words, its unit, and the smallest axis span that
// still means something for it.
struct MainMetric {
  std::string name;
  std::string subject;
  std::string title;
  std::string unit;
  double min_span{0.0};
};

// The main metrics present in the comparison, in the report's order.
[[nodiscard]] std::vector<MainMetric> MainMetrics(const batch::Comparison& comparison);

// The axis of one metric's panel over its values (NaN skipped).
[[nodiscard]] AxisRange MetricRange(const MainMetric& m, const std::vector<double>& values);

[[nodiscard]] Figure MetricsFigure(const BatchOutputs& b,
                                   const std::vector<config::RunsCsvRow>& rows,
                                   const std::vector<MainMetric>& metrics,
                                   const std::filesystem::path& dir);

}  // namespace mergemu::cli
