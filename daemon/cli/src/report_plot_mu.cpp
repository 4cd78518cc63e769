// Figure (c) of the batch report: the gains mu assigned at each merge of the plot seed.
#include <cmath>
#include <sstream>

#include "mergemu/config/atomic_file.hpp"
#include "report_plot_common.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;
using nlohmann::json;

// Figure (c): the gains assigned at each merge of the plot seed.
Figure MuFigure(const BatchOutputs& b, const fs::path& dir) {
  Figure f{"mu", "Seed " + std::to_string(b.plot_seed) + ": gains mu assigned at each merge", "",
           false, ""};
  std::vector<std::string> clauses;
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    const BatchRun* run = RunOf(b, b.plot_seed, p);
    if (!run) continue;
    std::ostringstream all, mean;
    std::size_t merges = 0;
    for (const runtime::MergeRecord& r : ReadMergeRecords(run->dir / "merges.jsonl")) {
      const double t = r.actual_merge_time_s;
      if (!std::isfinite(t) || r.assigned_mu.empty()) continue;
      double sum = 0.0;
      std::size_t n = 0;
      for (const double v : r.assigned_mu) {
        all << Num(t) << " " << Num(v) << "\n";
        sum += v;
        ++n;
      }
      if (n > 0) mean << Num(t) << " " << Num(sum / static_cast<double>(n)) << "\n";
      ++merges;
    }
    if (merges == 0) continue;
    const std::string data = "mu-" + b.policies[p].dir_name() + ".dat";
    config::WriteFileAtomically(
        (dir / data).string(),
        "# merge time (s), mu: every assigned value, then the mean per merge\n" + all.str() +
            "\n\n" + mean.str());
    const std::string colour = Quote(Colour(p));
    clauses.push_back(Quote(data) + " index 0 using 1:2 with points pt 7 ps 0.6 lc rgb " + colour +
                      " title " + Quote(b.policies[p].label + ": assigned"));
    clauses.push_back(Quote(data) + " index 1 using 1:2 with steps lw 2 lc rgb " + colour +
                      " title " + Quote(b.policies[p].label + ": mean per merge"));
  }
  if (clauses.empty()) {
    f.absent_reason = "no merge with assigned gains in seed " + std::to_string(b.plot_seed);
    return f;
  }
  std::ostringstream gp;
  gp << OpenLoop("mu", 1000, 420) << "  set title " << Quote(f.title)
     << "\n  set grid\n  set logscale y\n  set key outside right\n"
     << "  set xlabel 'merge time (s)'\n  set ylabel 'mu (log scale)'\n  plot ";
  for (std::size_t k = 0; k < clauses.size(); ++k) gp << (k ? ", \\\n       " : "") << clauses[k];
  gp << "\n" << kCloseLoop;
  config::WriteFileAtomically((dir / "mu.gp").string(), gp.str());
  f.caption =
      "Every gain the merge assigned to the control zone's vehicles (dots) and their "
      "mean (line), from merges.jsonl.";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli::plots
