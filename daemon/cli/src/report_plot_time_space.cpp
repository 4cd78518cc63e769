// Figure (f) of the batch report: the time-space diagram of the plot seed's run under each
// policy, drawn by the code `mergemu plot` draws it with (time_space.hpp).
#include <string>

#include "mergemu/config/atomic_file.hpp"
#include "report_plot_common.hpp"
#include "time_space.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;

Figure TimeSpaceFigure(const BatchOutputs& b, std::size_t policy, const fs::path& dir) {
  const batch::PolicySpec& spec = b.policies[policy];
  Figure f{"time_space-" + spec.dir_name(),
           "Seed " + std::to_string(b.plot_seed) + ", " + spec.label +
               ": time-space diagram of the main road",
           "", false, ""};
  const BatchRun* run = RunOf(b, b.plot_seed, policy);
  std::error_code error;
  if (run == nullptr || !fs::exists(run->dir / "trajectories.csv", error)) {
    f.absent_reason = "no complete run of the plot seed with its trajectories.csv";
    return f;
  }
  const std::string commands =
      WriteTimeSpace(dir, f.name, f.title, ReadMainRoadPoints(run->dir / "trajectories.csv"),
                     ReadMergeTimes(run->dir / "merges.jsonl"));
  config::WriteFileAtomically(
      (dir / (f.name + ".gp")).string(),
      OpenLoop(f.name, 2 * kPanelWidthPx, 2 * kPanelHeightPx) + commands + kCloseLoop);
  f.caption =
      "Every main-road vehicle's position from the merge point (negative before it) against "
      "time, coloured by its speed; circles: the merges, at the merge point (as mergemu plot "
      "draws a run).";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli::plots
