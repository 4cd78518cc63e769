// The batch report's gain figure: the gains mu assigned at each merge of the plot seed
// (merges.jsonl assigned_mu), every assigned value and the mean per merge, each policy in its
// own colour, on a log axis spanning at least a factor of 4 (a fixed gain is a flat line, not a
// magnified wiggle).
#pragma once

#include <filesystem>

#include "gnuplot.hpp"
#include "report_outputs.hpp"

namespace mergemu::cli {

// The log-axis range over gains in [lo, hi]: at least a factor `min_ratio` wide, centred
// geometrically, padded by 15 % each side. Non-positive or non-finite: [0.05, 2].
[[nodiscard]] AxisRange LogRange(double lo, double hi, double min_ratio = 4.0);

[[nodiscard]] Figure MuFigure(const BatchOutputs& b, const std::filesystem::path& dir);

}  // namespace mergemu::cli
