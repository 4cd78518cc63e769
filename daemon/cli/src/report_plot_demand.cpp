// Figure (d) of the batch report: throughput, ramp delay and the share of the ramp served against
// the main road's demand.
#include <algorithm>
#include <set>
#include <sstream>
#include <utility>

#include "mergemu/config/atomic_file.hpp"
#include "report_plot_common.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// demand.dat: a block per policy, a row per complete run that records its demand, sorted by
// it: policy index, seed, then kDemandColumns. False when no run records it or all share one.
constexpr const char* kDemandColumns[] = {"main_flow_vps", "throughput_vph", "ramp_delay_median_s",
                                          "ramp_delay_p95_s", "ramp_served_fraction"};

bool WriteDemandData(const BatchOutputs& b, const fs::path& file) {
  std::ostringstream header;
  header << "# policy index (1 = " << b.policies.front().label << "), seed";
  for (const char* c : kDemandColumns) header << ", " << c;
  std::vector<LevelBlock> blocks;
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    LevelBlock& block = blocks.emplace_back(LevelBlock{b.policies[p].label, {}});
    for (const BatchRun& run : b.runs) {
      if (!run.summary || run.policy != p) continue;
      const json& values = (*run.summary)["metrics"];
      const auto flow = values.find("main_flow_vps");
      if (flow == values.end() || !flow->is_number()) continue;
      std::ostringstream row;
      row << run.policy + 1 << " " << run.seed;
      for (const char* c : kDemandColumns) {
        const auto it = values.find(c);
        row << " " << (it != values.end() && it->is_number() ? Num(it->get<double>()) : "?");
      }
      block.rows.emplace_back(flow->get<double>(), row.str());
    }
  }
  return WriteLevelBlocks(header.str(), std::move(blocks), file);
}

}  // namespace

// Figure (d): throughput through the merge, ramp delay (median, p95) and the share of the ramp
// served, against the main road's demand: a point per run, the mean per level and policy.
// Batches at several --main-flow levels (distinct seeds) merged by mergemu report give it.
Figure DemandFigure(const BatchOutputs& b, const fs::path& dir) {
  Figure f{"demand", "Throughput and ramp delay against main-road demand", "", false, ""};
  if (!WriteDemandData(b, dir / "demand.dat")) {
    f.absent_reason = "fewer than two main-road demand levels (main_flow_vps)";
    return f;
  }
  std::ostringstream gp;
  gp << OpenLoop("demand", 3 * kPanelWidthPx, kPanelHeightPx) << "  set multiplot layout 1,3 title "
     << Quote(f.title) << "\n  set grid\n  set key below horizontal height 1.5\n"
     << "  set xlabel 'main-road demand (veh/s)'\n";
  const std::pair<int, std::string> panels[] = {
      {4, "throughput through the merge (veh/h)"},
      {5, "ramp delay (s): median (dots, line), p95 (crosses)"},
      {7, "ramp vehicles merged / due"}};
  for (const auto& [col, label] : panels) {
    gp << "  set ylabel " << Quote(label) << "\n  plot ";
    for (std::size_t p = 0; p < b.policies.size(); ++p) {
      const std::string colour = Quote(Colour(p));
      const std::string block = "'demand.dat' index " + std::to_string(p);
      gp << (p ? ", \\\n       " : "") << block << " using 3:" << col
         << " with points pt 7 ps 0.5 lc rgb " << colour << " notitle, \\\n       " << block
         << " using 3:" << col << " smooth unique with lines lw 2 lc rgb " << colour << " title "
         << Quote(b.policies[p].label);
      if (col == 5) {
        gp << ", \\\n       " << block << " using 3:6 with points pt 2 ps 0.6 lc rgb " << colour
           << " notitle, \\\n       " << block << " using 3:6 smooth unique with lines dt 2 lc rgb "
           << colour << " notitle";
      }
    }
    gp << "\n";
  }
  gp << "  unset multiplot\n" << kCloseLoop;
  config::WriteFileAtomically((dir / "demand.gp").string(), gp.str());
  f.caption =
      "A point per run; lines: the mean per demand level and policy (dashed: p95). Delay: merge "
      "time minus entry into the ramp's control zone minus the free-flow time; due: the ramp "
      "rate times the simulated time (docs/daemon.md).";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli::plots
