// Figure (b) of the batch report: box plots of the main metrics per policy over the seeds.
#include <algorithm>
#include <sstream>

#include "mergemu/config/atomic_file.hpp"
#include "report_plot_common.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;
using nlohmann::json;

// Figure (b): box plots of the main metrics per policy over the seeds.
Figure MetricsFigure(const BatchOutputs& b, const std::vector<MainMetric>& metrics,
                     const fs::path& dir) {
  Figure f{"metrics", "Main metrics per policy over the seeds", "", false, ""};
  if (metrics.empty()) {
    f.absent_reason = "no complete run";
    return f;
  }
  std::ostringstream data;
  data << "# policy index (1 = " << b.policies.front().label << "), seed";
  for (const MainMetric& m : metrics) data << ", " << m.name;
  data << "\n";
  // One block per policy (gnuplot's index p), seeds in order.
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    data << (p ? "\n\n" : "") << "# " << b.policies[p].label << "\n";
    for (const BatchRun& run : b.runs) {
      if (!run.summary || run.policy != p) continue;
      data << run.policy + 1 << " " << run.seed;
      const json& values = (*run.summary)["metrics"];
      for (const MainMetric& m : metrics) {
        const auto it = values.find(m.name);
        data << " " << (it != values.end() && it->is_number() ? Num(it->get<double>()) : "?");
      }
      data << "\n";
    }
  }
  config::WriteFileAtomically((dir / "metrics.dat").string(), data.str());

  const std::size_t columns = std::min<std::size_t>(3, metrics.size());
  const std::size_t rows = (metrics.size() + columns - 1) / columns;
  std::ostringstream gp;
  gp << OpenLoop("metrics", 440 * static_cast<int>(columns), 340 * static_cast<int>(rows))
     << "  set multiplot layout " << rows << "," << columns << " title " << Quote(f.title) << "\n"
     << "  set style fill solid 0.35 border -1\n  set style boxplot outliers pointtype 7\n"
     << "  set boxwidth 0.5\n  set grid ytics\n  unset key\n  set xrange [0.4:"
     << b.policies.size() + 0.6 << "]\n  set xtics (";
  for (std::size_t p = 0; p < b.policies.size(); ++p)
    gp << (p ? ", " : "") << Quote(b.policies[p].label) << " " << p + 1;
  gp << ")\n";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const std::size_t col = k + 3;
    gp << "  set title " << Quote(metrics[k].name) << "\n  set ylabel " << Quote(metrics[k].unit)
       << "\n  plot ";
    for (std::size_t p = 0; p < b.policies.size(); ++p) {
      gp << (p ? ", \\\n       " : "") << "'metrics.dat' index " << p << " using (" << p + 1
         << "):" << col << " with boxplot lc rgb " << Quote(Colour(p));
    }
    gp << ", \\\n       'metrics.dat' using ($1 + 0.32):" << col
       << " with points pt 7 ps 0.5 lc rgb 'black'\n";
  }
  gp << "  unset multiplot\n" << kCloseLoop;
  config::WriteFileAtomically((dir / "metrics.gp").string(), gp.str());
  f.caption =
      "Each box: quartiles and median over the seeds, whiskers to 1.5 IQR (gnuplot draws no box "
      "for fewer than 4 seeds); dots: the seeds' values.";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli::plots
