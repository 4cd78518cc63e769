// The batch report's figures, drawn by gnuplot as a child process from data files and scripts
// written into DIR/plots/ (so a user can edit a script and run `gnuplot NAME.gp` there again):
// merge.{png,svg} (figure_merge.hpp), metrics.{png,svg} (figure_metrics.hpp) and mu.{png,svg}
// (figure_mu.hpp). The figures read merges.jsonl and trajectories.csv through the config
// layer's readers, and the runs' metrics as runs.csv holds them.
#pragma once

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "figure_metrics.hpp"
#include "gnuplot.hpp"
#include "mergemu/batch/statistics.hpp"
#include "mergemu/config/batch_json.hpp"
#include "report_outputs.hpp"

namespace mergemu::cli {

struct PlotsResult {
  std::vector<Figure> figures;
  bool drawn{false};  // Every figure drawn.
  std::string note;   // Why figures are absent (gnuplot missing or failed, no data).
  nlohmann::json meta = nlohmann::json::object();  // Plot seed, chosen merge, per policy.
};

[[nodiscard]] PlotsResult WritePlots(const BatchOutputs& batch, const batch::Comparison& comparison,
                                     const std::vector<config::RunsCsvRow>& rows,
                                     const std::filesystem::path& dir, std::ostream& err);

}  // namespace mergemu::cli
