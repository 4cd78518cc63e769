#include "report_plots.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "mergemu/batch/report.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/run_json.hpp"

extern char** environ;

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kBeforeMergeS = 10.0;
constexpr double kAfterMergeS = 30.0;  // The window over which merges.jsonl rates a merge.
constexpr int kPanelWidthPx = 560;
constexpr int kPanelHeightPx = 360;

// A gnuplot single-quoted string.
std::string Quote(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

enum class GnuplotOutcome { kOk, kMissing, kFailed };

// Runs `gnuplot SCRIPT` (or $MERGEMU_GNUPLOT) with its output into LOG and waits for it.
GnuplotOutcome RunGnuplot(const fs::path& script, const fs::path& log) {
  const char* env = std::getenv("MERGEMU_GNUPLOT");
  const std::string binary = env && *env ? env : "gnuplot";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  // The scripts name their data files relative to their own directory.
  std::string cd = "cd " + Quote(script.parent_path().string());
  const std::string script_text = script.string();
  std::vector<char*> argv = {const_cast<char*>(binary.c_str()), const_cast<char*>("-e"), cd.data(),
                             const_cast<char*>(script_text.c_str()), nullptr};
  pid_t pid = 0;
  const int error = posix_spawnp(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (error == ENOENT || error == EACCES) return GnuplotOutcome::kMissing;
  if (error != 0) return GnuplotOutcome::kFailed;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return GnuplotOutcome::kFailed;
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) return GnuplotOutcome::kMissing;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? GnuplotOutcome::kOk
                                                       : GnuplotOutcome::kFailed;
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "?";
  std::ostringstream out;
  out << std::setprecision(10) << v;
  return out.str();
}

// The preamble of a script that draws NAME.png and NAME.svg from the same commands.
std::string OpenLoop(const std::string& name, int width, int height) {
  std::ostringstream s;
  s << "# Drawn by mergemu report; rerun with: gnuplot " << name << ".gp (in this directory)\n"
    << "set datafile missing '?'\n"
    << "do for [fmt in 'png svg'] {\n"
    << "  if (fmt eq 'png') { set terminal pngcairo noenhanced size " << width << "," << height
    << " font 'Sans,10' } else { set terminal svg noenhanced size " << width << "," << height
    << " font 'Sans,10' dynamic }\n"
    << "  set output '" << name << ".'.fmt\n";
  return s.str();
}
constexpr const char* kCloseLoop = "  set output\n}\n";

const char* const kColours[] = {"#1b6ac9", "#d1495b", "#2a9d8f", "#e9a23b", "#6d597a"};
std::string Colour(std::size_t i) { return kColours[i % std::size(kColours)]; }

// merges.jsonl's records, read back through the mapping that writes them (config/run_json.hpp);
// none when the file is absent. Read with the data-file limits (config/bounded_file.hpp): a FIFO
// or a device in a run's folder is refused by name. A line that is not JSON is the torn last line
// of an interrupted run and is skipped; a record of another format is an error naming its line.
std::vector<runtime::MergeRecord> ReadMergeRecords(const fs::path& file) {
  std::vector<runtime::MergeRecord> records;
  std::error_code error;
  if (!fs::exists(file, error)) return records;
  long number = 0;
  config::ForEachLine(
      "merges file", file.string(), config::kDataFileLimitBytes, [&](const std::string& line) {
        ++number;
        if (line.empty()) return;
        const json j = json::parse(line, nullptr, false);
        if (j.is_discarded()) return;
        records.push_back(
            config::MergeRecordFromJson(j, file.string() + ":" + std::to_string(number)));
      });
  return records;
}

double PeakAfter(const runtime::MergeRecord& r) { return r.peak_abs_accel_after_mps2; }
double MergeTime(const runtime::MergeRecord& r) { return r.actual_merge_time_s; }

struct Sample {
  double t_rel{0.0};
  double accel{0.0};
  double speed{0.0};
};

// Per wanted vehicle, (t - t_merge, realised acceleration, speed) over the window.
std::map<std::string, std::vector<Sample>> ReadWindow(const fs::path& file,
                                                      const std::set<std::string>& vehicles,
                                                      double t_merge) {
  std::map<std::string, std::vector<Sample>> out;
  std::error_code error;
  if (!fs::exists(file, error)) return out;
  config::LineReader in("trajectories file", file.string(), config::kDataFileLimitBytes);
  std::string line;
  if (!in.Next(&line)) return out;
  std::vector<std::string> header;
  {
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) header.push_back(cell);
  }
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t t_col = column("t");
  const std::size_t vehicle_col = column("vehicle");
  const std::size_t speed_col = column("speed");
  if (t_col >= header.size() || vehicle_col >= header.size() || speed_col >= header.size())
    return out;
  std::map<std::string, std::pair<double, double>> previous;  // vehicle -> (t, v).
  std::vector<std::string> cells;
  while (in.Next(&line)) {
    cells.clear();
    std::istringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    if (cells.size() <= std::max({t_col, vehicle_col, speed_col})) continue;
    const std::string& vehicle = cells[vehicle_col];
    if (!vehicles.count(vehicle)) continue;
    const double t = std::strtod(cells[t_col].c_str(), nullptr);
    const double v = std::strtod(cells[speed_col].c_str(), nullptr);
    const auto prev = previous.find(vehicle);
    if (prev != previous.end() && t > prev->second.first) {
      const double rel = t - t_merge;
      if (rel >= -kBeforeMergeS && rel <= kAfterMergeS)
        out[vehicle].push_back({rel, (v - prev->second.second) / (t - prev->second.first), v});
    }
    previous[vehicle] = {t, v};
  }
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

const BatchRun* RunOf(const BatchOutputs& b, std::uint64_t seed, std::size_t policy) {
  for (const BatchRun& r : b.runs)
    if (r.seed == seed && r.policy == policy && r.summary) return &r;
  return nullptr;
}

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
    m.t_merge = MergeTime(r);
    m.peak_after = PeakAfter(r);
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
     << "  set grid\n  set key top right\n  set xrange [" << -kBeforeMergeS << ":" << kAfterMergeS
     << "]\n";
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
  for (const runtime::MergeRecord& r : reference_merges) peaks.push_back(PeakAfter(r));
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
      const double t = MergeTime(r);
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

// demand.dat: a block per policy, a row per complete run that records its demand, sorted by
// it: policy index, seed, then kDemandColumns. False when no run records it or all share one.
constexpr const char* kDemandColumns[] = {"main_flow_vps", "throughput_vph", "ramp_delay_median_s",
                                          "ramp_delay_p95_s", "ramp_served_fraction"};

bool WriteDemandData(const BatchOutputs& b, const fs::path& file) {
  std::ostringstream data;
  data << "# policy index (1 = " << b.policies.front().label << "), seed";
  for (const char* c : kDemandColumns) data << ", " << c;
  data << "\n";
  std::set<double> levels;
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    data << (p ? "\n\n" : "") << "# " << b.policies[p].label << "\n";
    std::vector<std::pair<double, std::string>> rows;
    for (const BatchRun& run : b.runs) {
      if (!run.summary || run.policy != p) continue;
      const json& values = (*run.summary)["metrics"];
      const auto flow = values.find("main_flow_vps");
      if (flow == values.end() || !flow->is_number()) continue;
      levels.insert(flow->get<double>());
      std::ostringstream row;
      row << run.policy + 1 << " " << run.seed;
      for (const char* c : kDemandColumns) {
        const auto it = values.find(c);
        row << " " << (it != values.end() && it->is_number() ? Num(it->get<double>()) : "?");
      }
      rows.emplace_back(flow->get<double>(), row.str());
    }
    // gnuplot's "smooth unique" (the mean per demand level) wants them by demand.
    std::stable_sort(rows.begin(), rows.end(),
                     [](const auto& l, const auto& r) { return l.first < r.first; });
    for (const auto& row : rows) data << row.second << "\n";
  }
  if (levels.size() < 2) return false;
  config::WriteFileAtomically(file.string(), data.str());
  return true;
}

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
     << Quote(f.title) << "\n  set grid\n  set key top left\n"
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

bool NonEmpty(const fs::path& file) {
  std::error_code error;
  return fs::is_regular_file(file, error) && fs::file_size(file, error) > 0;
}

}  // namespace

std::vector<MainMetric> MainMetrics(const batch::Comparison& comparison) {
  const MainMetric wanted[] = {
      {"merged_peak_abs_accel_mean", "the merging vehicles' mean peak |a| after their merge",
       "m/s^2"},
      {"merged_peak_abs_accel_max", "the largest peak |a| of a merging vehicle", "m/s^2"},
      {"peak_abs_accel", "the peak |a| of any vehicle", "m/s^2"},
      {"integral_sq_accel", "the integral of a^2 over all vehicles", "(m/s^2)^2 s"},
      {"min_spacing_m", "the minimum main-road spacing", "m"},
      {"min_merge_time_gap_s", "the minimum merge time gap", "s"},
      // Served demand (docs/daemon.md).
      {"ramp_served_fraction", "the share of the ramp vehicles due that merged", "1"},
      {"ramp_delay_median_s", "the median ramp delay", "s"},
      {"ramp_delay_p95_s", "the 95th percentile of the ramp delay", "s"},
      {"throughput_vph", "the throughput through the merge", "veh/h"},
  };
  std::vector<MainMetric> found;
  for (const MainMetric& m : wanted) {
    for (const std::string& name : {m.name, m.name + "_mps2"}) {
      const auto it =
          std::find_if(comparison.metrics.begin(), comparison.metrics.end(),
                       [&](const batch::MetricComparison& c) { return c.metric == name; });
      if (it != comparison.metrics.end()) {
        found.push_back({name, m.subject, m.unit});
        break;
      }
    }
  }
  return found;
}

PlotsResult WritePlots(const BatchOutputs& b, const batch::Comparison& comparison,
                       const fs::path& dir, std::ostream& err) {
  PlotsResult result;
  fs::create_directories(dir);
  result.meta["plot_seed"] = b.plot_seed;
  result.figures.push_back(MergeFigure(b, dir, &result.meta));
  result.figures.push_back(MetricsFigure(b, MainMetrics(comparison), dir));
  result.figures.push_back(MuFigure(b, dir));
  // Only where the runs span several demand levels (batches merged by mergemu report).
  if (Figure demand = DemandFigure(b, dir); demand.drawn) result.figures.push_back(demand);

  const fs::path log = dir / "gnuplot.log";
  std::error_code error;
  fs::remove(log, error);
  bool missing = false;
  bool failed = false;
  for (Figure& f : result.figures) {
    for (const char* ext : {".png", ".svg"}) fs::remove(dir / (f.name + ext), error);
    if (!f.drawn) continue;
    f.drawn = false;
    if (missing) {
      f.absent_reason = "gnuplot not found";
      continue;
    }
    const GnuplotOutcome outcome = RunGnuplot(fs::absolute(dir / (f.name + ".gp")), log);
    if (outcome == GnuplotOutcome::kMissing) {
      missing = true;
      f.absent_reason = "gnuplot not found";
      continue;
    }
    f.drawn = NonEmpty(dir / (f.name + ".png")) && NonEmpty(dir / (f.name + ".svg"));
    if (!f.drawn) {
      failed = true;
      f.absent_reason = "gnuplot failed (see plots/gnuplot.log)";
    }
  }
  result.drawn = std::all_of(result.figures.begin(), result.figures.end(),
                             [](const Figure& f) { return f.drawn; });
  if (missing) {
    result.note =
        "gnuplot not found (install Debian's gnuplot-nox, or set MERGEMU_GNUPLOT): the "
        "plots are not drawn; their data and scripts are in " +
        dir.string();
    err << "mergemu: " << result.note << "\n";
  } else if (failed) {
    result.note = "gnuplot failed on some plots; see " + (dir / "gnuplot.log").string();
    err << "mergemu: " << result.note << "\n";
  }
  json figures = json::array();
  for (const Figure& f : result.figures) {
    json j = {{"name", f.name}, {"drawn", f.drawn}};
    if (f.drawn) {
      j["png"] = "plots/" + f.name + ".png";
      j["svg"] = "plots/" + f.name + ".svg";
    } else {
      j["absent_reason"] = f.absent_reason;
    }
    figures.push_back(j);
  }
  result.meta["figures"] = figures;
  return result;
}

}  // namespace mergemu::cli
