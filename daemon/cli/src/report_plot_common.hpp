// What the batch report's figures share: gnuplot quoting and the preamble that draws PNG and SVG
// from one script, number cells, colours, the run of a seed and policy, merges.jsonl read back;
// and the figures themselves, one source each (report_plot_merge.cpp, report_plot_metrics.cpp,
// report_plot_mu.cpp, report_plot_demand.cpp,
// report_plot_penetration.cpp, report_plot_time_space.cpp), which report_plots.cpp has gnuplot
// draw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "mergemu/runtime/records.hpp"
#include "report_outputs.hpp"
#include "report_plots.hpp"

namespace mergemu::cli::plots {

inline constexpr int kPanelWidthPx = 560;
inline constexpr int kPanelHeightPx = 360;

// A gnuplot single-quoted string.
[[nodiscard]] std::string Quote(const std::string& text);
// A number of a data file: 10 significant digits, "?" (the scripts' missing value) when not
// finite.
[[nodiscard]] std::string Num(double v);
// The preamble of a script that draws NAME.png and NAME.svg from the same commands; kCloseLoop
// ends it.
[[nodiscard]] std::string OpenLoop(const std::string& name, int width, int height);
inline constexpr const char* kCloseLoop = "  set output\n}\n";
// "  set yrange [lo:hi]\n" widened around data that span next to nothing over [lo, hi]
// (batch::WidenedRange), else "  set autoscale y\n".
[[nodiscard]] std::string YRange(double lo, double hi);
// The finite values' [min, max] of a sample, kept as they come (NaN, NaN while empty).
struct Extent {
  double lo{std::numeric_limits<double>::quiet_NaN()};
  double hi{std::numeric_limits<double>::quiet_NaN()};
  void Add(double v);
};
// One block of a data file drawn against a level (demand, penetration): its name and its rows,
// each with the level it is drawn at.
struct LevelBlock {
  std::string name;
  std::vector<std::pair<double, std::string>> rows;
};
// Writes `header` (a comment line), then each block as "# name" and its rows sorted by level
// (gnuplot's "smooth unique", the mean per level, wants them so), blocks two lines apart, into
// `file` atomically. Writes nothing and returns false when the rows span fewer than two levels.
bool WriteLevelBlocks(const std::string& header, std::vector<LevelBlock> blocks,
                      const std::filesystem::path& file);
// The colour of the i-th policy (or vehicle) of a figure.
[[nodiscard]] std::string Colour(std::size_t i);

// merges.jsonl's records, read back through the mapping that writes them (config/run_json.hpp);
// none when the file is absent. Read with the data-file limits (config/bounded_file.hpp): a FIFO
// or a device in a run's folder is refused by name. A line that is not JSON is the torn last line
// of an interrupted run and is skipped; a record of another format is an error naming its line.
[[nodiscard]] std::vector<runtime::MergeRecord> ReadMergeRecords(const std::filesystem::path& file);
// The complete run of (seed, policy), or nullptr.
[[nodiscard]] const BatchRun* RunOf(const BatchOutputs& b, std::uint64_t seed, std::size_t policy);

// The figures (report_plots.hpp describes them). Each writes its data files and gnuplot script
// into `dir` and returns drawn = true once scripted (WritePlots then runs gnuplot), or drawn =
// false with the reason it has nothing to draw.
// (a) merge.gp: a merging vehicle and its neighbours in the plot seed; what was chosen goes into
//     *meta.
[[nodiscard]] Figure MergeFigure(const BatchOutputs& b, const std::filesystem::path& dir,
                                 nlohmann::json* meta);
// (b) metrics.gp: box plots of the main metrics per policy over the seeds.
[[nodiscard]] Figure MetricsFigure(const BatchOutputs& b, const std::vector<MainMetric>& metrics,
                                   const std::filesystem::path& dir);
// (c) mu.gp: the gains assigned at each merge of the plot seed.
[[nodiscard]] Figure MuFigure(const BatchOutputs& b, const std::filesystem::path& dir);
// (d) demand.gp: throughput and ramp delay against main-road demand (two levels or more).
[[nodiscard]] Figure DemandFigure(const BatchOutputs& b, const std::filesystem::path& dir);
// (e) penetration.gp: the main metrics against the penetration rate (two rates or more).
[[nodiscard]] Figure PenetrationFigure(const BatchOutputs& b, const std::filesystem::path& dir);
// (f) time_space-<policy>.gp: the time-space diagram of the plot seed's run under `policy`
//     (time_space.hpp, as mergemu plot draws it).
[[nodiscard]] Figure TimeSpaceFigure(const BatchOutputs& b, std::size_t policy,
                                     const std::filesystem::path& dir);

}  // namespace mergemu::cli::plots
