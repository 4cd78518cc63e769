#include "figure_merge.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "mergemu/batch/report.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/run_json.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kPanelWidthPx = 560;
constexpr int kPanelHeightPx = 330;
// The smallest spans the axes show: less would turn a flat line into apparent spread.
constexpr double kMinAccelSpanMps2 = 1.0;
constexpr double kMinSpeedSpanMps = 2.0;
constexpr double kMinSpacingSpanM = 10.0;

struct Choice {
  std::size_t reference{0};
  std::string vehicle;
};

std::optional<std::size_t> ReferenceRun(const std::vector<MergeFigureRun>& runs) {
  for (std::size_t p = 0; p < runs.size(); ++p)
    if (runs[p].complete) return p;
  return std::nullopt;
}

// The reference run and the vehicle of its largest peak after a merge; the reason when none.
std::optional<Choice> Choose(const std::vector<MergeFigureRun>& runs, std::uint64_t seed,
                             std::string* why) {
  const auto reference = ReferenceRun(runs);
  if (!reference) {
    *why = "no complete run of seed " + std::to_string(seed);
    return std::nullopt;
  }
  std::vector<double> peaks;
  for (const runtime::MergeRecord& r : runs[*reference].merges)
    peaks.push_back(r.peak_abs_accel_after_mps2);
  const auto chosen = batch::LargestPeakMerge(peaks);
  if (!chosen) {
    *why = "no merge with a peak acceleration in seed " + std::to_string(seed) + " under " +
           runs[*reference].policy;
    return std::nullopt;
  }
  return Choice{*reference, runs[*reference].merges[*chosen].vehicle};
}

const runtime::MergeRecord* RecordOf(const MergeFigureRun& run, const std::string& vehicle) {
  for (const runtime::MergeRecord& r : run.merges)
    if (r.vehicle == vehicle) return &r;
  return nullptr;
}

std::vector<std::pair<std::string, std::string>> Roles(const runtime::MergeRecord& r) {
  std::vector<std::pair<std::string, std::string>> roles = {{"merging", r.vehicle}};
  if (!r.leader.empty()) roles.emplace_back("leader", r.leader);
  if (!r.follower.empty()) roles.emplace_back("follower", r.follower);
  return roles;
}

// A vehicle's rows in time order.
std::vector<const runtime::TrajectoryRow*> RowsOf(const MergeFigureRun& run,
                                                  const std::string& vehicle) {
  std::vector<const runtime::TrajectoryRow*> rows;
  for (const runtime::TrajectoryRow& row : run.rows)
    if (row.vehicle == vehicle) rows.push_back(&row);
  std::stable_sort(rows.begin(), rows.end(),
                   [](const auto* a, const auto* b) { return a->time_s < b->time_s; });
  return rows;
}

bool InWindow(double t_rel) { return t_rel >= -kMergeBeforeS && t_rel <= kMergeAfterS; }

// Realised acceleration (v_k - v_{k-1}) / (t_k - t_{k-1}) and speed over the window.
MergeTrace Trace(const std::vector<const runtime::TrajectoryRow*>& rows, double t_merge) {
  MergeTrace trace;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double dt = rows[k]->time_s - rows[k - 1]->time_s;
    const double rel = rows[k]->time_s - t_merge;
    if (!(dt > 0.0) || !InWindow(rel)) continue;
    trace.t_rel_s.push_back(rel);
    trace.accel_mps2.push_back((rows[k]->speed_mps - rows[k - 1]->speed_mps) / dt);
    trace.speed_mps.push_back(rows[k]->speed_mps);
  }
  return trace;
}

// front - back at the times both have a row in the window.
SpacingTrace Spacing(std::string label, const std::vector<const runtime::TrajectoryRow*>& front,
                     const std::vector<const runtime::TrajectoryRow*>& back, double t_merge) {
  SpacingTrace s{std::move(label), {}, {}};
  std::map<double, double> back_at;
  for (const auto* row : back) back_at[row->time_s] = row->position_m;
  for (const auto* row : front) {
    const auto it = back_at.find(row->time_s);
    const double rel = row->time_s - t_merge;
    if (it == back_at.end() || !InWindow(rel)) continue;
    s.t_rel_s.push_back(rel);
    s.spacing_m.push_back(row->position_m - it->second);
  }
  return s;
}

MergePanel Panel(const MergeFigureRun& run, const std::string& vehicle) {
  MergePanel p;
  p.policy = run.policy;
  p.dir_name = run.dir_name;
  const runtime::MergeRecord* record = run.complete ? RecordOf(run, vehicle) : nullptr;
  if (!run.complete) {
    p.reason = "no complete run";
  } else if (!run.has_trajectories) {
    p.reason = "no trajectories.csv";
  } else if (record == nullptr) {
    p.reason = vehicle + " did not merge";
  }
  if (!p.reason.empty()) return p;
  p.found = true;
  p.merge_time_s = record->actual_merge_time_s;
  p.peak_after_mps2 = record->peak_abs_accel_after_mps2;
  p.roles = Roles(*record);
  std::map<std::string, std::vector<const runtime::TrajectoryRow*>> rows;
  for (const auto& [role, id] : p.roles) {
    rows[role] = RowsOf(run, id);
    MergeTrace t = Trace(rows[role], p.merge_time_s);
    t.role = role;
    t.vehicle = id;
    if (!t.t_rel_s.empty()) p.traces.push_back(std::move(t));
  }
  for (const auto& [front, back, label] :
       {std::tuple{"leader", "merging", "leader - merging"},
        std::tuple{"merging", "follower", "merging - follower"}}) {
    if (!rows.count(front) || !rows.count(back)) continue;
    SpacingTrace s = Spacing(label, rows[front], rows[back], p.merge_time_s);
    if (!s.t_rel_s.empty()) p.spacing.push_back(std::move(s));
  }
  return p;
}

struct Extent {
  double lo{std::numeric_limits<double>::infinity()};
  double hi{-std::numeric_limits<double>::infinity()};
  void Add(const std::vector<double>& values) {
    for (double v : values) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
};

}  // namespace

std::vector<std::vector<std::string>> MergeFigureVehicles(const std::vector<MergeFigureRun>& runs) {
  std::vector<std::vector<std::string>> ids(runs.size());
  std::string why;
  const auto choice = Choose(runs, 0, &why);
  if (!choice) return ids;
  for (std::size_t p = 0; p < runs.size(); ++p) {
    if (const runtime::MergeRecord* r = RecordOf(runs[p], choice->vehicle))
      for (const auto& [role, id] : Roles(*r)) ids[p].push_back(id);
  }
  return ids;
}

MergeSelection SelectMergeFigure(const std::vector<MergeFigureRun>& runs, std::uint64_t seed) {
  MergeSelection s;
  const auto choice = Choose(runs, seed, &s.absent_reason);
  if (!choice) return s;
  s.vehicle = choice->vehicle;
  s.reference = choice->reference;
  Extent accel, speed, spacing;
  accel.Add({0.0});  // The acceleration axis always shows a = 0.
  bool any = false;
  for (const MergeFigureRun& run : runs) {
    s.panels.push_back(Panel(run, s.vehicle));
    for (const MergeTrace& t : s.panels.back().traces) {
      accel.Add(t.accel_mps2);
      speed.Add(t.speed_mps);
      any = true;
    }
    for (const SpacingTrace& t : s.panels.back().spacing) spacing.Add(t.spacing_m);
  }
  if (!any) {
    s.absent_reason = "no trajectory rows of " + s.vehicle + " around its merge";
    return s;
  }
  s.accel = PaddedRange(accel.lo, accel.hi, kMinAccelSpanMps2);
  s.speed = PaddedRange(speed.lo, speed.hi, kMinSpeedSpanMps);
  s.spacing = PaddedRange(spacing.lo, spacing.hi, kMinSpacingSpanM);
  return s;
}

namespace {

// Line style of each role: the merging vehicle solid and heavy, its neighbours dashed, so that
// lines lying on one another stay apart by their dashes.
std::string Style(const std::string& role) {
  if (role == "merging") return "lw 2.5 dt 1 lc rgb " + Quote(Colour(0));
  if (role == "leader") return "lw 1.8 dt 2 lc rgb " + Quote(Colour(1));
  return "lw 1.8 dt 4 lc rgb " + Quote(Colour(2));
}

std::string DataFile(const MergePanel& p) { return "merge-" + p.dir_name + ".dat"; }

struct Row {
  const char* name;
  const char* ylabel;
  const AxisRange* range;
};

void PanelPlot(std::ostringstream& gp, const MergePanel& p, int row) {
  static const char* const kWhat[] = {": acceleration", ": speed", ": spacing"};
  gp << "  set title " << Quote(p.policy + kWhat[row]) << "\n";
  std::vector<std::string> clauses;
  if (row < 2) {
    for (std::size_t k = 0; k < p.traces.size(); ++k) {
      clauses.push_back(Quote(DataFile(p)) + " index " + std::to_string(k) + " using 1:" +
                        (row == 0 ? "2" : "3") + " with lines " + Style(p.traces[k].role) +
                        " title " + Quote(p.traces[k].role + " " + p.traces[k].vehicle));
    }
  } else {
    for (std::size_t k = 0; k < p.spacing.size(); ++k) {
      clauses.push_back(
          Quote(DataFile(p)) + " index " + std::to_string(p.traces.size() + k) +
          " using 1:2 with lines " +
          Style(k == 0 && p.spacing[k].label.rfind("leader", 0) == 0 ? "leader" : "follower") +
          " title " + Quote(p.spacing[k].label));
    }
  }
  if (clauses.empty()) {
    const std::string note = !p.found  ? p.reason
                             : row < 2 ? std::string("no trajectory rows")
                                       : std::string("no leader or follower at the merge");
    gp << "  set label 1 " << Quote(note)
       << " at graph 0.5, graph 0.5 center\n  plot 1/0 notitle\n  unset label 1\n";
    return;
  }
  gp << "  set arrow 1 from 0, graph 0 to 0, graph 1 nohead dt 3 lc rgb 'gray40'\n  plot ";
  for (std::size_t k = 0; k < clauses.size(); ++k) gp << (k ? ", \\\n       " : "") << clauses[k];
  gp << "\n  unset arrow 1\n";
}

}  // namespace

std::string MergeFigureScript(const MergeSelection& s, const std::string& title) {
  const std::size_t columns = s.panels.size();
  std::ostringstream gp;
  gp << OpenLoop("merge", kPanelWidthPx * static_cast<int>(columns), 3 * kPanelHeightPx + 40)
     << "  set multiplot layout 3," << columns << " title " << Quote(title) << "\n"
     << "  set grid\n"
     // Below the axes, so no legend lies over a line.
     << "  set key outside below center horizontal samplen 3\n"
     << "  set xrange [" << -kMergeBeforeS << ":" << kMergeAfterS << "]\n"
     << "  set xlabel 'time from the merge, t - t_merge (s)'\n";
  const Row rows[] = {{"acceleration", "realised acceleration (m/s^2)", &s.accel},
                      {"speed", "speed (m/s)", &s.speed},
                      {"spacing", "spacing along the road (m)", &s.spacing}};
  for (int row = 0; row < 3; ++row) {
    gp << YRange(*rows[row].range) << "  set ylabel " << Quote(rows[row].ylabel) << "\n";
    for (const MergePanel& p : s.panels) PanelPlot(gp, p, row);
  }
  gp << "  unset multiplot\n" << kCloseLoop;
  return gp.str();
}

std::string MergeFigureData(const MergePanel& p, std::uint64_t seed, const std::string& vehicle) {
  std::ostringstream data;
  data << "# seed " << seed << ", " << p.policy << ", merge of " << vehicle
       << " at t = " << Num(p.merge_time_s) << " s\n"
       << "# vehicles: t - t_merge (s), realised acceleration (m/s^2), speed (m/s)\n"
       << "# then spacings: t - t_merge (s), spacing (m)\n";
  for (const MergeTrace& t : p.traces) {
    data << "# " << t.role << " " << t.vehicle << "\n";
    for (std::size_t k = 0; k < t.t_rel_s.size(); ++k)
      data << Num(t.t_rel_s[k]) << " " << Num(t.accel_mps2[k]) << " " << Num(t.speed_mps[k])
           << "\n";
    data << "\n\n";
  }
  for (const SpacingTrace& t : p.spacing) {
    data << "# spacing " << t.label << "\n";
    for (std::size_t k = 0; k < t.t_rel_s.size(); ++k)
      data << Num(t.t_rel_s[k]) << " " << Num(t.spacing_m[k]) << "\n";
    data << "\n\n";
  }
  return data.str();
}

namespace {

const BatchRun* RunOf(const BatchOutputs& b, std::uint64_t seed, std::size_t policy) {
  for (const BatchRun& r : b.runs)
    if (r.seed == seed && r.policy == policy && r.summary) return &r;
  return nullptr;
}

// The plot seed's runs: merges of each complete run, rows of the vehicles shown.
std::vector<MergeFigureRun> ReadRuns(const BatchOutputs& b) {
  std::vector<MergeFigureRun> runs(b.policies.size());
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    runs[p].policy = b.policies[p].label;
    runs[p].dir_name = b.policies[p].dir_name();
    const BatchRun* run = RunOf(b, b.plot_seed, p);
    if (!run) continue;
    runs[p].complete = true;
    runs[p].has_trajectories = fs::exists(run->dir / "trajectories.csv");
    runs[p].merges = config::ReadMergeRecords((run->dir / "merges.jsonl").string());
  }
  const std::vector<std::vector<std::string>> ids = MergeFigureVehicles(runs);
  for (std::size_t p = 0; p < runs.size(); ++p) {
    if (!runs[p].has_trajectories || ids[p].empty()) continue;
    const std::set<std::string, std::less<>> wanted(ids[p].begin(), ids[p].end());
    runs[p].rows = config::ReadTrajectoryCsv(
        (RunOf(b, b.plot_seed, p)->dir / "trajectories.csv").string(),
        [&](std::string_view vehicle) { return wanted.count(vehicle) > 0; });
  }
  return runs;
}

json PanelMeta(const MergePanel& p) {
  json pm = {{"found", p.found}};
  if (!p.found) {
    pm["reason"] = p.reason;
    return pm;
  }
  pm["merge_time_s"] = p.merge_time_s;
  pm["peak_abs_accel_after_mps2"] =
      std::isfinite(p.peak_after_mps2) ? json(p.peak_after_mps2) : json();
  for (const auto& [role, id] : p.roles) pm[role] = id;
  return pm;
}

}  // namespace

Figure MergeFigure(const BatchOutputs& b, const fs::path& dir, json* meta) {
  Figure f{"merge", "", "", false, ""};
  f.title = "Seed " + std::to_string(b.plot_seed) +
            ": acceleration, speed and spacing of a merging vehicle and its neighbours";
  std::vector<MergeFigureRun> runs;
  try {
    runs = ReadRuns(b);
  } catch (const config::ConfigError& e) {
    f.absent_reason = e.what();
    return f;
  }
  const MergeSelection s = SelectMergeFigure(runs, b.plot_seed);
  if (!s.vehicle.empty()) {
    const std::string under = b.policies[s.reference].label;
    (*meta)["merge_vehicle"] = s.vehicle;
    (*meta)["merge_chosen_under"] = under;
    (*meta)["merge_choice"] = "largest peak |a| of the merged vehicle after its merge under " +
                              under + "; the same vehicle id under the other policies";
    json per_policy = json::object();
    for (const MergePanel& p : s.panels) per_policy[p.policy] = PanelMeta(p);
    (*meta)["merge_per_policy"] = per_policy;
  }
  if (!s.absent_reason.empty()) {
    f.absent_reason = s.absent_reason;
    return f;
  }
  for (const MergePanel& p : s.panels) {
    if (p.found)
      config::WriteFileAtomically((dir / DataFile(p)).string(),
                                  MergeFigureData(p, b.plot_seed, s.vehicle));
  }
  config::WriteFileAtomically((dir / "merge.gp").string(), MergeFigureScript(s, f.title));
  f.caption = "Seed " + std::to_string(b.plot_seed) + ", merge of " + s.vehicle +
              " (the largest peak |a| after a merge under " + b.policies[s.reference].label +
              "); t = 0 is its merge under each policy (dotted line). Spacing: front-to-front "
              "distance along the road, leader - merging and merging - follower; before the "
              "merge the ramp vehicle's position is its distance to the merge point, so this is "
              "the gap it is planned into.";
  f.drawn = true;  // Scripted; RunGnuplot decides whether it is drawn.
  return f;
}

}  // namespace mergemu::cli
