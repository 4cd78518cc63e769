#include "figure_mu.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/run_json.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

constexpr double kLogPad = 1.15;

const BatchRun* RunOf(const BatchOutputs& b, std::uint64_t seed, std::size_t policy) {
  for (const BatchRun& r : b.runs)
    if (r.seed == seed && r.policy == policy && r.summary) return &r;
  return nullptr;
}

}  // namespace

AxisRange LogRange(double lo, double hi, double min_ratio) {
  if (!(lo > 0.0) || !(hi >= lo) || !std::isfinite(hi)) return {0.05, 2.0};
  if (hi / lo < min_ratio) {
    const double mid = std::sqrt(lo * hi);
    lo = mid / std::sqrt(min_ratio);
    hi = mid * std::sqrt(min_ratio);
  }
  return {lo / kLogPad, hi * kLogPad};
}

Figure MuFigure(const BatchOutputs& b, const fs::path& dir) {
  Figure f{"mu", "Seed " + std::to_string(b.plot_seed) + ": gains mu assigned at each merge", "",
           false, ""};
  std::vector<std::string> clauses;
  double lo = std::numeric_limits<double>::infinity();
  double hi = 0.0;
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    const BatchRun* run = RunOf(b, b.plot_seed, p);
    if (!run) continue;
    std::vector<runtime::MergeRecord> merges;
    try {
      merges = config::ReadMergeRecords((run->dir / "merges.jsonl").string());
    } catch (const config::ConfigError& e) {
      f.absent_reason = e.what();
      return f;
    }
    std::ostringstream all, mean;
    std::size_t drawn = 0;
    for (const runtime::MergeRecord& r : merges) {
      const double t = r.actual_merge_time_s;
      if (!std::isfinite(t) || r.assigned_mu.empty()) continue;
      double sum = 0.0;
      for (double mu : r.assigned_mu) {
        all << Num(t) << " " << Num(mu) << "\n";
        sum += mu;
        lo = std::min(lo, mu);
        hi = std::max(hi, mu);
      }
      mean << Num(t) << " " << Num(sum / static_cast<double>(r.assigned_mu.size())) << "\n";
      ++drawn;
    }
    if (drawn == 0) continue;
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
     << "\n  set grid\n  set logscale y\n  set key outside right top\n"
     << YRange(LogRange(lo, hi)) << "  set xlabel 'merge time (s)'\n"
     << "  set ylabel 'gain mu (dimensionless, log scale)'\n  plot ";
  for (std::size_t k = 0; k < clauses.size(); ++k) gp << (k ? ", \\\n       " : "") << clauses[k];
  gp << "\n" << kCloseLoop;
  config::WriteFileAtomically((dir / "mu.gp").string(), gp.str());
  f.caption =
      "Every gain the merge assigned to the control zone's vehicles (dots) and their "
      "mean (line), from merges.jsonl.";
  f.drawn = true;
  return f;
}

}  // namespace mergemu::cli
