// The batch report's merge figure (seed Figs. 7-8, 10-11): for the plot seed, one merging
// vehicle, its leader and its follower at the merge, each policy in its own column, over
// t - t_merge in [-10, 30] s: realised acceleration (v_k - v_{k-1}) / dt, speed, and the
// spacings leader - merging and merging - follower (positions along each road from the merge
// point, so before the merge this is the spacing the coordinator plans against). The merge is
// the one with the largest peak |a| of the merged vehicle after its merge under the first policy
// with a complete run (the baseline); the other policies show the same vehicle id (same seed,
// same demand) with their own leader and follower.
//
// SelectMergeFigure is the choice and the arithmetic, from records in memory (unit-tested);
// MergeFigureScript turns its result into the gnuplot script; MergeFigure reads the files.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "gnuplot.hpp"
#include "mergemu/runtime/records.hpp"
#include "report_outputs.hpp"

namespace mergemu::cli {

inline constexpr double kMergeBeforeS = 10.0;
inline constexpr double kMergeAfterS = 30.0;  // The window over which merges.jsonl rates a merge.

// One policy's run of the plot seed as the figure needs it.
struct MergeFigureRun {
  std::string policy;    // Its label.
  std::string dir_name;  // For the data file's name.
  bool complete{false};  // A complete run exists.
  bool has_trajectories{false};
  std::vector<runtime::MergeRecord> merges;
  std::vector<runtime::TrajectoryRow> rows;  // At least those of the vehicles shown.
};

struct MergeTrace {
  std::string role;  // merging, leader, follower.
  std::string vehicle;
  std::vector<double> t_rel_s, accel_mps2, speed_mps;
};
struct SpacingTrace {
  std::string label;  // "leader - merging", "merging - follower".
  std::vector<double> t_rel_s, spacing_m;
};

struct MergePanel {
  std::string policy;
  std::string dir_name;
  bool found{false};
  std::string reason;  // Why not found.
  double merge_time_s{0.0};
  double peak_after_mps2{0.0};
  std::vector<std::pair<std::string, std::string>> roles;  // (role, vehicle), merging first.
  std::vector<MergeTrace> traces;                          // Those with rows in the window.
  std::vector<SpacingTrace> spacing;
};

struct MergeSelection {
  std::string absent_reason;  // Non-empty: nothing to draw.
  std::string vehicle;
  std::size_t reference{0};  // The run whose merges chose the vehicle.
  std::vector<MergePanel> panels;
  AxisRange accel, speed, spacing;  // Shared by every column, each at least a minimum span.
};

// The vehicle ids each run needs rows of: the chosen vehicle and its leader and follower there.
// Empty when there is no choice (no complete run, no merge with a peak).
[[nodiscard]] std::vector<std::vector<std::string>> MergeFigureVehicles(
    const std::vector<MergeFigureRun>& runs);

[[nodiscard]] MergeSelection SelectMergeFigure(const std::vector<MergeFigureRun>& runs,
                                               std::uint64_t seed);

// The script drawing a selection with a non-empty absent_reason is not asked for.
[[nodiscard]] std::string MergeFigureScript(const MergeSelection& s, const std::string& title);
// The data file of one found panel: one block per trace, then one per spacing trace.
[[nodiscard]] std::string MergeFigureData(const MergePanel& p, std::uint64_t seed,
                                          const std::string& vehicle);

// Reads the plot seed's runs, writes plots/merge.gp and its data files; drawn = false with the
// reason when there is nothing to draw. Adds the choice to `meta`.
[[nodiscard]] Figure MergeFigure(const BatchOutputs& b, const std::filesystem::path& dir,
                                 nlohmann::json* meta);

}  // namespace mergemu::cli
