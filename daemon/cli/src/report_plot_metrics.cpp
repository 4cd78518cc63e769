// Figure (b) of the batch report: box plots of the main metrics per policy over the seeds.
#include <algorithm>
#include <sstream>

#include "mergemu/config/atomic_file.hpp"
#include "report_plot_common.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// metrics.dat: a block per policy (gnuplot's index p), a row per complete run, seeds in order;
// returns each metric's extent over the runs.
std::vector<Extent> WriteMetricsData(const BatchOutputs& b, const std::vector<MainMetric>& metrics,
                                     const fs::path& file) {
  std::vector<Extent> extents(metrics.size());
  std::ostringstream data;
  data << "# policy index (1 = " << b.policies.front().label << "), seed";
  for (const MainMetric& m : metrics) data << ", " << m.name;
  data << "\n";
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    data << (p ? "\n\n" : "") << "# " << b.policies[p].label << "\n";
    for (const BatchRun& run : b.runs) {
      if (!run.summary || run.policy != p) continue;
      data << run.policy + 1 << " " << run.seed;
      const json& values = (*run.summary)["metrics"];
      for (std::size_t k = 0; k < metrics.size(); ++k) {
        const auto it = values.find(metrics[k].name);
        const bool number = it != values.end() && it->is_number();
        if (number) extents[k].Add(it->get<double>());
        data << " " << (number ? Num(it->get<double>()) : "?");
      }
      data << "\n";
    }
  }
  config::WriteFileAtomically(file.string(), data.str());
  return extents;
}

}  // namespace

// Figure (b): box plots of the main metrics per policy over the seeds.
Figure MetricsFigure(const BatchOutputs& b, const std::vector<MainMetric>& metrics,
                     const fs::path& dir) {
  Figure f{"metrics", "Main metrics per policy over the seeds", "", false, ""};
  if (metrics.empty()) {
    f.absent_reason = "no complete run";
    return f;
  }
  const std::vector<Extent> extents = WriteMetricsData(b, metrics, dir / "metrics.dat");
  const std::size_t columns = std::min<std::size_t>(3, metrics.size());
  const std::size_t rows = (metrics.size() + columns - 1) / columns;
  std::ostringstream gp;
  gp << OpenLoop("metrics", 440 * static_cast<int>(columns), 360 * static_cast<int>(rows))
     << "  set multiplot layout " << rows << "," << columns << " title " << Quote(f.title) << "\n"
     << "  set style fill solid 0.35 border -1\n  set style boxplot outliers pointtype 7\n"
     << "  set boxwidth 0.5\n  set grid ytics\n  unset key\n  set xrange [0.4:"
     << b.policies.size() + 0.6
     << "]\n"
     // More than three labels side by side overlap: slanted, they do not.
     << (b.policies.size() > 3 ? "  set xtics rotate by 30 right\n" : "") << "  set xtics (";
  for (std::size_t p = 0; p < b.policies.size(); ++p)
    gp << (p ? ", " : "") << Quote(b.policies[p].label) << " " << p + 1;
  gp << ")\n";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const std::size_t col = k + 3;
    gp << "  set title " << Quote(metrics[k].title) << "\n  set ylabel " << Quote(metrics[k].unit)
       << "\n"
       << YRange(extents[k].lo, extents[k].hi) << "  plot ";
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
      "for fewer than 4 seeds); dots: the seeds' values. An axis over values that hardly differ "
      "spans at least 10 % of their size (0.1 at 0), so that it does not magnify noise.";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli::plots
