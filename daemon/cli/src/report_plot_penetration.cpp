// Figure (e) of the batch report: the main metrics against the penetration rate, per policy.
#include <algorithm>
#include <iterator>
#include <set>
#include <sstream>
#include <utility>

#include "mergemu/config/atomic_file.hpp"
#include "report_plot_common.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The panels: a run metric and its axis label (words and the unit).
struct Panel {
  const char* metric;
  const char* label;
};
constexpr Panel kPanels[] = {
    {"merged_peak_abs_accel_mean", "mean peak |a| after a merge (m/s^2)"},
    {"min_spacing_m", "minimum main-road spacing (m)"},
    {"min_merge_time_gap_s", "minimum merge time gap (s)"},
    {"throughput_vph", "throughput through the merge (veh/h)"},
    {"ramp_delay_median_s", "median ramp delay (s)"},
    {"collisions", "collisions (count per run)"},
};

// The policies whatever their penetration ("learned" for learned@0.25 and learned@1), in order.
std::vector<std::string> PolicyNames(const BatchOutputs& b) {
  std::vector<std::string> names;
  for (const batch::PolicySpec& p : b.policies) {
    if (std::find(names.begin(), names.end(), p.policy_label()) == names.end()) {
      names.push_back(p.policy_label());
    }
  }
  return names;
}

// One row of penetration.dat for a complete run: seed, penetration, then kPanels' metrics.
// Widens `extents` (one per panel) by the run's values.
std::string Row(const BatchRun& run, double penetration, std::vector<Extent>& extents) {
  const json& values = (*run.summary)["metrics"];
  std::ostringstream row;
  row << run.seed << " " << Num(penetration);
  for (std::size_t k = 0; k < std::size(kPanels); ++k) {
    const auto it = values.find(kPanels[k].metric);
    const bool number = it != values.end() && it->is_number();
    if (number) extents[k].Add(it->get<double>());
    row << " " << (number ? Num(it->get<double>()) : "?");
  }
  return row.str();
}

// penetration.dat: a block per policy (whatever its penetration), a row per complete run that
// records its penetration, sorted by it. False when the runs share one penetration.
bool WritePenetrationData(const BatchOutputs& b, const std::vector<std::string>& names,
                          const fs::path& file, std::vector<Extent>& extents) {
  std::string header = "# seed, penetration";
  for (const Panel& p : kPanels) header += std::string(", ") + p.metric;
  std::vector<LevelBlock> blocks;
  for (const std::string& name : names) {
    LevelBlock& block = blocks.emplace_back(LevelBlock{name, {}});
    for (const BatchRun& run : b.runs) {
      if (!run.summary || b.policies[run.policy].policy_label() != name) continue;
      const auto share = (*run.summary)["metrics"].find("penetration");
      if (share == (*run.summary)["metrics"].end() || !share->is_number()) continue;
      block.rows.emplace_back(share->get<double>(), Row(run, share->get<double>(), extents));
    }
  }
  return WriteLevelBlocks(header, std::move(blocks), file);
}

}  // namespace

// Figure (e): the main metrics against the share of vehicles controlled, a point per run and the
// mean per penetration and policy (a line). `mergemu batch --penetrations` gives it.
Figure PenetrationFigure(const BatchOutputs& b, const fs::path& dir) {
  Figure f{"penetration", "Main metrics against the share of vehicles controlled", "", false, ""};
  const std::vector<std::string> names = PolicyNames(b);
  std::vector<Extent> extents(std::size(kPanels));
  if (!WritePenetrationData(b, names, dir / "penetration.dat", extents)) {
    f.absent_reason = "fewer than two penetration rates";
    return f;
  }
  std::ostringstream gp;
  gp << OpenLoop("penetration", 3 * kPanelWidthPx, 2 * kPanelHeightPx + 60)
     << "  set multiplot layout 2,3 title " << Quote(f.title) << "\n  set grid\n"
     << "  set key below horizontal height 1.5\n  set offsets 0, 0, graph 0.05, graph 0.05\n"
     << "  set xrange [-0.05:1.05]\n  set xlabel 'share of vehicles controlled (penetration)'\n";
  for (std::size_t k = 0; k < std::size(kPanels); ++k) {
    const std::size_t column = k + 3;
    gp << "  set ylabel " << Quote(kPanels[k].label) << "\n"
       << YRange(extents[k].lo, extents[k].hi) << "  plot ";
    for (std::size_t n = 0; n < names.size(); ++n) {
      const std::string colour = Quote(Colour(n));
      const std::string block = "'penetration.dat' index " + std::to_string(n);
      gp << (n ? ", \\\n       " : "") << block << " using 2:" << column
         << " with points pt 7 ps 0.5 lc rgb " << colour << " notitle, \\\n       " << block
         << " using 2:" << column << " smooth unique with linespoints pt 5 lw 2 lc rgb " << colour
         << " title " << Quote(names[n]);
    }
    gp << "\n";
  }
  gp << "  unset multiplot\n" << kCloseLoop;
  config::WriteFileAtomically((dir / "penetration.gp").string(), gp.str());
  f.caption =
      "A point per run; lines: the mean per penetration and policy. The vehicles not controlled "
      "drive SUMO's own car-following model (docs/daemon.md, \"Mixed traffic\").";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli::plots
