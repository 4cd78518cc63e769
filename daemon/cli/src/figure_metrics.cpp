#include "figure_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "mergemu/config/atomic_file.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

// Relative floor of a span: 5 % of the values' magnitude.
constexpr double kMinRelativeSpan = 0.05;

double ValueOf(const config::RunsCsvRow& row, const std::string& metric) {
  const auto it = row.metrics.find(metric);
  return it == row.metrics.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
}

}  // namespace

std::vector<MainMetric> MainMetrics(const batch::Comparison& comparison) {
  const MainMetric wanted[] = {
      {"merged_peak_abs_accel_mean_mps2", "the merging vehicles' mean peak |a| after their merge",
       "Merging vehicles' peak |a| after the merge, mean per run", "m/s^2", 0.5},
      {"merged_peak_abs_accel_max_mps2", "the largest peak |a| of a merging vehicle",
       "Largest peak |a| of a merging vehicle", "m/s^2", 0.5},
      {"peak_abs_accel_mps2", "the peak |a| of any vehicle", "Peak |a| of any vehicle", "m/s^2",
       0.5},
      {"integral_sq_accel", "the integral of a^2 over all vehicles",
       "Integral of a^2 over all vehicles", "(m/s^2)^2 s", 0.0},
      {"min_spacing_m", "the minimum main-road spacing", "Smallest main-road spacing", "m", 2.0},
      {"min_merge_time_gap_s", "the minimum merge time gap", "Smallest time gap at a merge", "s",
       0.5},
  };
  std::vector<MainMetric> found;
  for (const MainMetric& m : wanted) {
    const bool present =
        std::any_of(comparison.metrics.begin(), comparison.metrics.end(),
                    [&](const batch::MetricComparison& c) { return c.metric == m.name; });
    if (present) found.push_back(m);
  }
  return found;
}

AxisRange MetricRange(const MainMetric& m, const std::vector<double>& values) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!std::isfinite(lo)) return PaddedRange(0.0, 0.0, std::max(m.min_span, 1.0));
  const double magnitude = std::max(std::abs(lo), std::abs(hi));
  return PaddedRange(lo, hi, std::max(m.min_span, kMinRelativeSpan * magnitude));
}

Figure MetricsFigure(const BatchOutputs& b, const std::vector<config::RunsCsvRow>& rows,
                     const std::vector<MainMetric>& metrics, const fs::path& dir) {
  Figure f{"metrics", "Main metrics per policy over the seeds", "", false, ""};
  if (metrics.empty()) {
    f.absent_reason = "no complete run";
    return f;
  }
  std::ostringstream data;
  data << "# policy index (1 = " << b.policies.front().label << "), seed";
  for (const MainMetric& m : metrics) data << ", " << m.name << " (" << m.unit << ")";
  data << "\n";
  std::vector<std::vector<double>> values(metrics.size());
  // One block per policy (gnuplot's index p), seeds in order.
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    data << (p ? "\n\n" : "") << "# " << b.policies[p].label << "\n";
    for (const config::RunsCsvRow& row : rows) {
      if (row.policy != b.policies[p].label || row.metrics.empty()) continue;
      data << p + 1 << " " << row.seed;
      for (std::size_t k = 0; k < metrics.size(); ++k) {
        values[k].push_back(ValueOf(row, metrics[k].name));
        data << " " << Num(values[k].back());
      }
      data << "\n";
    }
  }
  config::WriteFileAtomically((dir / "metrics.dat").string(), data.str());

  const std::size_t columns = std::min<std::size_t>(3, metrics.size());
  const std::size_t panel_rows = (metrics.size() + columns - 1) / columns;
  std::ostringstream gp;
  gp << OpenLoop("metrics", 440 * static_cast<int>(columns), 340 * static_cast<int>(panel_rows))
     << "  set multiplot layout " << panel_rows << "," << columns << " title " << Quote(f.title)
     << "\n"
     << "  set style fill solid 0.35 border -1\n  set style boxplot outliers pointtype 7\n"
     << "  set boxwidth 0.5\n  set grid ytics\n  unset key\n  set xrange [0.4:"
     << b.policies.size() + 0.6 << "]\n  set xtics (";
  for (std::size_t p = 0; p < b.policies.size(); ++p)
    gp << (p ? ", " : "") << Quote(b.policies[p].label) << " " << p + 1;
  gp << ")\n";
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const std::size_t col = k + 3;
    gp << "  set title " << Quote(metrics[k].title + " (" + metrics[k].unit + ")") << "\n"
       << YRange(MetricRange(metrics[k], values[k])) << "  set ylabel " << Quote(metrics[k].unit)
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
      "for fewer than 4 seeds); dots: the seeds' values. Each axis spans at least a fixed "
      "minimum, so values that agree are drawn as agreeing.";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli
