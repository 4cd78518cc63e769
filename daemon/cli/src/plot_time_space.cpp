// mergemu plot RUN_DIR --out DIR: one run's figures from its trajectories.csv and merges.jsonl,
// drawn by gnuplot from data files and scripts written into DIR (rerun with `gnuplot NAME.gp`
// there):
// * time_space.png: every main-road vehicle's position along the main road (from the merge
//   point, negative before it) against time, each point coloured by its speed, each merge a
//   black circle at (actual t_f, 0);
// * vehicles.png: speed and realised acceleration, (v_k - v_{k-1}) / (t_k - t_{k-1}), of chosen
//   vehicles (--vehicles, or the first three merged vehicles), on both roads.
#include <sys/wait.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "args.hpp"
#include "commands.hpp"
#include "mergemu/config/trajectories_csv.hpp"
#include "time_space.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

const std::vector<FlagSpec> kFlags = {
    {"out", "DIR", "where the figures, their data and gnuplot scripts go (default: RUN_DIR/plots)"},
    {"vehicles", "ID,ID", "vehicles for the speed and acceleration figure (default: 3 merged)"},
};

constexpr const char* kHelp =
    "usage: mergemu plot RUN_DIR [--out DIR] [--vehicles ID,ID,...]\n\n"
    "Draws one run (the outputs of mergemu run in RUN_DIR): a time-space diagram of the main\n"
    "road (position from the merge point against time, coloured by speed, merges marked;\n"
    "time_space.png) and the speed and realised acceleration of chosen vehicles\n"
    "(vehicles.png). Needs gnuplot (Debian's gnuplot-nox). Exit 2 when RUN_DIR has no\n"
    "trajectories.csv, 1 when gnuplot fails.\n\nflags:\n";

// A gnuplot single-quoted string.
std::string Quote(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

struct Row {
  double t;
  std::string vehicle;
  std::string road;
  double position;
  double speed;
};

// trajectories.csv's rows, read through the mapping that writes them
// (config/trajectories_csv.hpp), of the columns the figures draw.
std::vector<Row> ReadRows(const fs::path& file) {
  std::vector<Row> rows;
  config::ForEachTrajectoryRow(file.string(), [&](const runtime::TrajectoryRow& r) {
    rows.push_back({r.time_s, r.vehicle, runtime::ToString(r.road), r.position_m, r.speed_mps});
  });
  return rows;
}

int RunGnuplot(const fs::path& dir, const std::string& script) {
  const char* env = std::getenv("MERGEMU_GNUPLOT");
  const std::string binary = env && *env ? env : "gnuplot";
  const std::string command =
      "cd " + Quote(dir.string()) + " && " + binary + " " + Quote(script) + " > gnuplot.log 2>&1";
  return std::system(command.c_str());
}

void WriteVehicles(const fs::path& out, const std::vector<Row>& rows,
                   const std::vector<std::string>& ids) {
  std::ofstream gp(out / "vehicles.gp");
  gp << "# Drawn by mergemu plot; rerun with: gnuplot vehicles.gp (in this directory)\n"
     << "set terminal pngcairo noenhanced size 1100,800 font 'Sans,10'\n"
     << "set output 'vehicles.png'\nset multiplot layout 2,1\nset key outside right\n"
     << "set xlabel 'time (s)'\n";
  std::string speed = "plot ", accel = "plot ";
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const std::string file = "vehicle_" + std::to_string(k) + ".dat";
    std::ofstream data(out / file);
    data << "# t_s speed_mps realised_accel_mps2 (" << ids[k] << ")\n";
    const Row* previous = nullptr;
    for (const Row& r : rows) {
      if (r.vehicle != ids[k]) continue;
      if (previous != nullptr && r.t > previous->t) {
        data << r.t << ' ' << r.speed << ' ' << (r.speed - previous->speed) / (r.t - previous->t)
             << '\n';
      }
      previous = &r;
    }
    const std::string sep = k + 1 < ids.size() ? ", " : "\n";
    speed += Quote(file) + " using 1:2 with lines lw 2 title " + Quote(ids[k]) + sep;
    accel += Quote(file) + " using 1:3 with lines lw 2 title " + Quote(ids[k]) + sep;
  }
  gp << "set title 'Speed of the chosen vehicles'\nset ylabel 'speed (m/s)'\n"
     << speed << "set title 'Realised acceleration of the chosen vehicles'\n"
     << "set ylabel 'acceleration (m/s^2)'\n"
     << accel << "unset multiplot\n";
}

}  // namespace

int RunPlot(const std::vector<std::string>& argv, Io io) {
  const Args args(argv, kFlags, 1);
  if (args.help()) {
    io.out << kHelp << FlagHelp(kFlags);
    return kExitOk;
  }
  if (args.positional().size() != 1) throw UsageError("expected one RUN_DIR");
  const fs::path run = args.positional()[0];
  std::error_code error;
  // Something that is not a regular file is refused by name by ReadRows, before --out is made.
  if (!fs::exists(run / "trajectories.csv", error)) {
    throw UsageError("RUN_DIR = " + run.string() +
                     ": expected the outputs of mergemu run (no trajectories.csv there)");
  }
  const std::vector<Row> rows = ReadRows(run / "trajectories.csv");
  const auto merges = ReadMergeTimes(run / "merges.jsonl");
  const fs::path out = args.Get("out") ? fs::path(*args.Get("out")) : run / "plots";
  fs::create_directories(out, error);
  if (!fs::is_directory(out)) throw UsageError("--out = " + out.string() + ": expected a folder");
  std::vector<std::string> ids;
  if (const auto chosen = args.Get("vehicles")) {
    std::istringstream items(*chosen);
    for (std::string id; std::getline(items, id, ',');) {
      if (!id.empty()) ids.push_back(id);
    }
  } else {
    for (std::size_t k = 0; k < merges.size() && ids.size() < 3; ++k)
      ids.push_back(merges[k].first);
  }
  if (ids.empty() && !rows.empty()) ids.push_back(rows.front().vehicle);
  std::vector<TimeSpacePoint> main_road;
  for (const Row& r : rows) {
    if (r.road == "main") main_road.push_back({r.t, r.position, r.speed});
  }
  std::ofstream(out / "time_space.gp")
      << "# Drawn by mergemu plot; rerun with: gnuplot time_space.gp (in this directory)\n"
      << "set terminal pngcairo noenhanced size 1100,700 font 'Sans,10'\n"
      << "set output 'time_space.png'\n"
      << WriteTimeSpace(out, "time_space",
                        "Time-space diagram of the main road (points coloured by speed; circles: "
                        "merges at the merge point)",
                        main_road, merges);
  WriteVehicles(out, rows, ids);
  for (const char* script : {"time_space.gp", "vehicles.gp"}) {
    if (RunGnuplot(out, script) != 0) {
      io.err << "mergemu plot: gnuplot failed on " << (out / script).string() << " (see "
             << (out / "gnuplot.log").string() << ")\n";
      return kExitFailure;
    }
  }
  io.out << "mergemu plot: " << (out / "time_space.png").string() << ", "
         << (out / "vehicles.png").string() << " (" << ids.size() << " vehicles, " << merges.size()
         << " merges)\n";
  return kExitOk;
}

}  // namespace mergemu::cli
