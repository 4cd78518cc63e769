#include "report_plots.hpp"

#include <algorithm>
#include <ostream>

#include "figure_merge.hpp"
#include "figure_mu.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool NonEmpty(const fs::path& file) {
  std::error_code error;
  return fs::is_regular_file(file, error) && fs::file_size(file, error) > 0;
}

// Runs gnuplot on each scripted figure; a missing gnuplot is tried once.
void Draw(const fs::path& dir, PlotsResult& result, bool* missing, bool* failed) {
  const fs::path log = dir / "gnuplot.log";
  std::error_code error;
  fs::remove(log, error);
  for (Figure& f : result.figures) {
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

json FiguresMeta(const std::vector<Figure>& figures) {
  json out = json::array();
  for (const Figure& f : figures) {
    json j = {{"name", f.name}, {"drawn", f.drawn}};
    if (f.drawn) {
      j["png"] = "plots/" + f.name + ".png";
      j["svg"] = "plots/" + f.name + ".svg";
    } else {
      j["absent_reason"] = f.absent_reason;
    }
    out.push_back(j);
  }
  return out;
}

}  // namespace

PlotsResult WritePlots(const BatchOutputs& b, const batch::Comparison& comparison,
                       const std::vector<config::RunsCsvRow>& rows, const fs::path& dir,
                       std::ostream& err) {
  PlotsResult result;
  fs::create_directories(dir);
  result.meta["plot_seed"] = b.plot_seed;
  result.figures.push_back(MergeFigure(b, dir, &result.meta));
  result.figures.push_back(MetricsFigure(b, rows, MainMetrics(comparison), dir));
  result.figures.push_back(MuFigure(b, dir));

  bool missing = false;
  bool failed = false;
  Draw(dir, result, &missing, &failed);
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
  result.meta["figures"] = FiguresMeta(result.figures);
  return result;
}

}  // namespace mergemu::cli
