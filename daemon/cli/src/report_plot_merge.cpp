// Figure (a) of the batch report: acceleration and speed of a merging vehicle, its leader and its
// follower around the merge in the plot seed, each policy side by side (report_plots.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <sstream>

#include "mergemu/batch/report.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/trajectories_csv.hpp"
#include "report_plot_common.hpp"

namespace mergemu::cli::plots {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kBeforeMergeS = 10.0;
constexpr double kAfterMergeS = 30.0;  // The window over which merges.jsonl rates a merge.

struct Sample {
  double t_rel{0.0};
  double accel{0.0};
  double speed{0.0};
};

// Per wanted vehicle, (t - t_merge, realised acceleration, speed) over the window, from
// trajectories.csv read through the mapping that writes it (config/trajectories_csv.hpp).
std::map<std::string, std::vector<Sample>> ReadWindow(const fs::path& file,
                                                      const std::set<std::string>& vehicles,
                                                      double t_merge) {
  std::map<std::string, std::vector<Sample>> out;
  std::map<std::string, std::pair<double, double>> previous;  // vehicle -> (t, v).
  config::ForEachTrajectoryRow(file.string(), [&](const runtime::TrajectoryRow& row) {
    if (!vehicles.count(row.vehicle)) return;
    const double t = row.time_s;
    const double v = row.speed_mps;
    const auto prev = previous.find(row.vehicle);
    if (prev != previous.end() && t > prev->second.first) {
      const double rel = t - t_merge;
      if (rel >= -kBeforeMergeS && rel <= kAfterMergeS)
        out[row.vehicle].push_back({rel, (v - prev->second.second) / (t - prev->second.first), v});
    }
    previous[row.vehicle] = {t, v};
  });
  return out;
}

struct PolicyMerge {
  bool found{false};
  std::string reason;
  double t_merge{0.0};
  double peak_after{0.0};
  std::vector<std::pair<std::string, std::string>> vehicles;  // (role, id), merging first.
  std::map<std::string, std::vector<Sample>> samples;
};

// The merged vehicle `vehicle` in one policy's run of the plot seed: its merge, leader and
// follower, and their trajectory rows around the merge.
PolicyMerge FindMerge(const BatchRun* run, const std::string& vehicle) {
  PolicyMerge m;
  if (!run) {
    m.reason = "no complete run";
    return m;
  }
  if (!fs::exists(run->dir / "trajectories.csv")) {
    m.reason = "no trajectories.csv";
    return m;
  }
  for (const runtime::MergeRecord& r : ReadMergeRecords(run->dir / "merges.jsonl")) {
    if (r.vehicle != vehicle) continue;
    m.found = true;
    m.t_merge = r.actual_merge_time_s;
    m.peak_after = r.peak_abs_accel_after_mps2;
    m.vehicles.push_back({"merging", vehicle});
    if (!r.leader.empty()) m.vehicles.push_back({"leader", r.leader});
    if (!r.follower.empty()) m.vehicles.push_back({"follower", r.follower});
    break;
  }
  if (!m.found) {
    m.reason = vehicle + " did not merge";
    return m;
  }
  std::set<std::string> ids;
  for (const auto& [role, id] : m.vehicles) ids.insert(id);
  m.samples = ReadWindow(run->dir / "trajectories.csv", ids, m.t_merge);
  return m;
}

json MergeMeta(const PolicyMerge& m) {
  json pm = {{"found", m.found}};
  if (!m.found) {
    pm["reason"] = m.reason;
    return pm;
  }
  pm["merge_time_s"] = m.t_merge;
  pm["peak_abs_accel_after_mps2"] = std::isfinite(m.peak_after) ? json(m.peak_after) : json();
  for (const auto& [role, id] : m.vehicles) pm[role] = id;
  return pm;
}

// The y ranges of both panels over every policy's samples: {a_lo, a_hi, v_lo, v_hi}; v_lo is
// +inf when there is no sample.
std::array<double, 4> MergeRanges(const std::vector<PolicyMerge>& merges) {
  std::array<double, 4> r{0.0, 0.0, std::numeric_limits<double>::infinity(), 0.0};
  for (const PolicyMerge& m : merges) {
    for (const auto& [id, samples] : m.samples) {
      for (const Sample& s : samples) {
        r[0] = std::min(r[0], s.accel);
        r[1] = std::max(r[1], s.accel);
        r[2] = std::min(r[2], s.speed);
        r[3] = std::max(r[3], s.speed);
      }
    }
  }
  return r;
}

// One panel's plot command: a line per vehicle with rows, or a label saying why there is none.
void MergePanel(std::ostream& gp, const PolicyMerge& m, const std::string& data, bool accel) {
  std::vector<std::string> clauses;
  if (m.found) {
    std::size_t index = 0;
    for (std::size_t k = 0; k < m.vehicles.size(); ++k) {
      const auto it = m.samples.find(m.vehicles[k].second);
      if (it == m.samples.end() || it->second.empty()) continue;
      std::ostringstream c;
      c << Quote(data) << " index " << index++ << " using 1:" << (accel ? 2 : 3)
        << " with lines lw 2 lc rgb " << Quote(Colour(k)) << " title "
        << Quote(m.vehicles[k].first + " " + m.vehicles[k].second);
      clauses.push_back(c.str());
    }
  }
  if (clauses.empty()) {
    gp << "  set label 1 " << Quote(m.found ? "no trajectory rows" : m.reason)
       << " at graph 0.5, graph 0.5 center\n  plot 1/0 notitle\n  unset label 1\n";
    return;
  }
  gp << "  set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 2 lc rgb 'gray40'\n  plot ";
  for (std::size_t k = 0; k < clauses.size(); ++k) gp << (k ? ", \\\n       " : "") << clauses[k];
  gp << "\n  unset arrow 1\n";
}

std::string MergeScript(const BatchOutputs& b, const std::vector<PolicyMerge>& merges,
                        const std::string& title) {
  const std::array<double, 4> r = MergeRanges(merges);
  const double a_pad = 0.08 * std::max(r[1] - r[0], 0.5);
  const double v_pad = 0.08 * std::max(r[3] - r[2], 1.0);
  const std::size_t columns = b.policies.size();
  std::ostringstream gp;
  gp << OpenLoop("merge", kPanelWidthPx * static_cast<int>(columns), 2 * kPanelHeightPx)
     << "  set multiplot layout 2," << columns << " title " << Quote(title) << "\n"
     << "  set grid\n  set key below horizontal height 1.5\n  set xrange [" << -kBeforeMergeS << ":"
     << kAfterMergeS << "]\n";
  for (int row = 0; row < 2; ++row) {
    const bool accel = row == 0;
    gp << "  set yrange [" << Num(accel ? r[0] - a_pad : r[2] - v_pad) << ":"
       << Num(accel ? r[1] + a_pad : r[3] + v_pad) << "]\n"
       << "  set ylabel " << Quote(accel ? "realised acceleration (m/s^2)" : "speed (m/s)")
       << "\n  set xlabel 't - t_merge (s)'\n";
    for (std::size_t p = 0; p < columns; ++p) {
      gp << "  set title " << Quote(b.policies[p].label + (accel ? ": acceleration" : ": speed"))
         << "\n";
      MergePanel(gp, merges[p], "merge-" + b.policies[p].dir_name() + ".dat", accel);
    }
  }
  gp << "  unset multiplot\n" << kCloseLoop;
  return gp.str();
}

void WriteMergeData(const BatchOutputs& b, const std::vector<PolicyMerge>& merges,
                    const std::string& vehicle, const fs::path& dir) {
  for (std::size_t p = 0; p < merges.size(); ++p) {
    const PolicyMerge& m = merges[p];
    if (!m.found) continue;
    std::ostringstream data;
    data << "# t - t_merge (s), realised acceleration (m/s^2), speed (m/s); seed " << b.plot_seed
         << ", " << b.policies[p].label << ", merge of " << vehicle << " at t = " << Num(m.t_merge)
         << " s\n";
    for (const auto& [role, id] : m.vehicles) {
      const auto it = m.samples.find(id);
      if (it == m.samples.end() || it->second.empty()) continue;
      data << "# " << role << " " << id << "\n";
      for (const Sample& s : it->second)
        data << Num(s.t_rel) << " " << Num(s.accel) << " " << Num(s.speed) << "\n";
      data << "\n\n";
    }
    config::WriteFileAtomically((dir / ("merge-" + b.policies[p].dir_name() + ".dat")).string(),
                                data.str());
  }
}

}  // namespace

// Figure (a). Returns the figure with drawn = false when it has nothing to draw.
Figure MergeFigure(const BatchOutputs& b, const fs::path& dir, json* meta) {
  Figure f{"merge", "", "", false, ""};
  f.title = "Seed " + std::to_string(b.plot_seed) +
            ": acceleration and speed of a merging vehicle and its neighbours";
  // The reference merge: under the baseline, else the first policy with a complete run.
  std::optional<std::size_t> reference;
  for (std::size_t p = 0; p < b.policies.size() && !reference; ++p)
    if (RunOf(b, b.plot_seed, p)) reference = p;
  if (!reference) {
    f.absent_reason = "no complete run of seed " + std::to_string(b.plot_seed);
    return f;
  }
  const std::vector<runtime::MergeRecord> reference_merges =
      ReadMergeRecords(RunOf(b, b.plot_seed, *reference)->dir / "merges.jsonl");
  std::vector<double> peaks;
  for (const runtime::MergeRecord& r : reference_merges)
    peaks.push_back(r.peak_abs_accel_after_mps2);
  const auto chosen = batch::LargestPeakMerge(peaks);
  if (!chosen) {
    f.absent_reason = "no merge with a peak acceleration in seed " + std::to_string(b.plot_seed) +
                      " under " + b.policies[*reference].label;
    return f;
  }
  const std::string vehicle = reference_merges[*chosen].vehicle;
  const std::string under = b.policies[*reference].label;
  (*meta)["merge_vehicle"] = vehicle;
  (*meta)["merge_chosen_under"] = under;
  (*meta)["merge_choice"] = "largest peak |a| of the merged vehicle after its merge under " +
                            under + "; the same vehicle id under the other policies";

  std::vector<PolicyMerge> merges;
  json per_policy = json::object();
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    merges.push_back(FindMerge(RunOf(b, b.plot_seed, p), vehicle));
    per_policy[b.policies[p].label] = MergeMeta(merges.back());
  }
  (*meta)["merge_per_policy"] = per_policy;
  if (!std::isfinite(MergeRanges(merges)[2])) {
    f.absent_reason = "no trajectory rows of " + vehicle + " around its merge";
    return f;
  }
  WriteMergeData(b, merges, vehicle, dir);
  config::WriteFileAtomically((dir / "merge.gp").string(), MergeScript(b, merges, f.title));
  f.caption = "Seed " + std::to_string(b.plot_seed) + ", merge of " + vehicle +
              " (the largest peak |a| after a merge under " + under +
              "); t = 0 is its merge under each policy; dashed line: the merge.";
  f.drawn = true;  // Scripted; RunGnuplot decides whether it is drawn.
  return f;
}

}  // namespace mergemu::cli::plots
