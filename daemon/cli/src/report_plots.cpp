// The batch report's figures: each scripted by its own source (report_plot_*.cpp), then drawn
// here by gnuplot as a child process, and listed in comparison.json's "plots".
#include "report_plots.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <ostream>

#include "report_plot_common.hpp"

extern char** environ;

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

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
  std::string cd = "cd " + plots::Quote(script.parent_path().string());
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

bool NonEmpty(const fs::path& file) {
  std::error_code error;
  return fs::is_regular_file(file, error) && fs::file_size(file, error) > 0;
}

// Has gnuplot draw every scripted figure into PNG and SVG (its output into dir/gnuplot.log); a
// figure it did not draw gets the reason. Stops trying once gnuplot is found missing.
void DrawFigures(std::vector<Figure>& figures, const fs::path& dir, bool* missing, bool* failed) {
  const fs::path log = dir / "gnuplot.log";
  std::error_code error;
  fs::remove(log, error);
  for (Figure& f : figures) {
    for (const char* ext : {".png", ".svg"}) fs::remove(dir / (f.name + ext), error);
    if (!f.drawn) continue;
    f.drawn = false;
    if (*missing) {
      f.absent_reason = "gnuplot not found";
      continue;
    }
    const GnuplotOutcome outcome = RunGnuplot(fs::absolute(dir / (f.name + ".gp")), log);
    if (outcome == GnuplotOutcome::kMissing) {
      *missing = true;
      f.absent_reason = "gnuplot not found";
      continue;
    }
    f.drawn = NonEmpty(dir / (f.name + ".png")) && NonEmpty(dir / (f.name + ".svg"));
    if (!f.drawn) {
      *failed = true;
      f.absent_reason = "gnuplot failed (see plots/gnuplot.log)";
    }
  }
}

// comparison.json's list of figures: each drawn one's files, each other's reason.
json FiguresJson(const std::vector<Figure>& figures) {
  json list = json::array();
  for (const Figure& f : figures) {
    json j = {{"name", f.name}, {"drawn", f.drawn}};
    if (f.drawn) {
      j["png"] = "plots/" + f.name + ".png";
      j["svg"] = "plots/" + f.name + ".svg";
    } else {
      j["absent_reason"] = f.absent_reason;
    }
    list.push_back(j);
  }
  return list;
}

}  // namespace

std::vector<MainMetric> MainMetrics(const batch::Comparison& comparison) {
  const MainMetric wanted[] = {
      {"merged_peak_abs_accel_mean", "the merging vehicles' mean peak |a| after their merge",
       "m/s^2", "mean peak |a| of a merging vehicle after its merge (m/s^2)"},
      {"merged_peak_abs_accel_max", "the largest peak |a| of a merging vehicle", "m/s^2",
       "largest peak |a| of a merging vehicle (m/s^2)"},
      {"peak_abs_accel", "the peak |a| of any vehicle", "m/s^2", "peak |a| of any vehicle (m/s^2)"},
      {"integral_sq_accel", "the integral of a^2 over all vehicles", "(m/s^2)^2 s",
       "integral of a^2 over all vehicles ((m/s^2)^2 s)"},
      {"min_spacing_m", "the minimum main-road spacing", "m", "minimum main-road spacing (m)"},
      {"min_merge_time_gap_s", "the minimum merge time gap", "s", "minimum merge time gap (s)"},
      // Served demand (docs/daemon.md).
      {"ramp_served_fraction", "the share of the ramp vehicles due that merged", "1",
       "share of the ramp vehicles due that merged"},
      {"ramp_delay_median_s", "the median ramp delay", "s", "median ramp delay (s)"},
      {"ramp_delay_p95_s", "the 95th percentile of the ramp delay", "s",
       "95th percentile of the ramp delay (s)"},
      {"throughput_vph", "the throughput through the merge", "veh/h",
       "throughput through the merge (veh/h)"},
      // Trips (docs/daemon.md, "Trips").
      {"settle_time_median_s", "the merged vehicles' median time to settle within 1 m/s of v*", "s",
       "median time to settle within 1 m/s of v* (s)"},
      {"settle_time_max_s", "the merged vehicles' longest time to settle within 1 m/s of v*", "s",
       "longest time to settle within 1 m/s of v* (s)"},
      {"unsettled_left", "the merged vehicles that left the road before settling", "1",
       "merged vehicles that left unsettled (count)"},
      {"time_loss_mean_s", "SUMO's mean time loss per vehicle", "s",
       "SUMO's mean time loss per vehicle (s)"},
  };
  std::vector<MainMetric> found;
  for (const MainMetric& m : wanted) {
    for (const std::string& name : {m.name, m.name + "_mps2"}) {
      const auto it =
          std::find_if(comparison.metrics.begin(), comparison.metrics.end(),
                       [&](const batch::MetricComparison& c) { return c.metric == name; });
      if (it != comparison.metrics.end()) {
        found.push_back({name, m.subject, m.unit, m.title});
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
  result.figures.push_back(plots::MergeFigure(b, dir, &result.meta));
  result.figures.push_back(plots::MetricsFigure(b, MainMetrics(comparison), dir));
  result.figures.push_back(plots::MuFigure(b, dir));
  for (std::size_t p = 0; p < b.policies.size(); ++p) {
    result.figures.push_back(plots::TimeSpaceFigure(b, p, dir));
  }
  // Only where the runs span several demand levels (batches merged by mergemu report).
  if (Figure demand = plots::DemandFigure(b, dir); demand.drawn) result.figures.push_back(demand);
  // Only where the runs span several penetration rates (mergemu batch --penetrations).
  if (Figure share = plots::PenetrationFigure(b, dir); share.drawn) result.figures.push_back(share);

  bool missing = false;
  bool failed = false;
  DrawFigures(result.figures, dir, &missing, &failed);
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
  result.meta["figures"] = FiguresJson(result.figures);
  return result;
}

}  // namespace mergemu::cli
