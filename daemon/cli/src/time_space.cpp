#include "time_space.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/run_json.hpp"
#include "mergemu/config/trajectories_csv.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;

// A gnuplot single-quoted string.
std::string Quoted(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

}  // namespace

std::vector<std::pair<std::string, double>> ReadMergeTimes(const fs::path& file) {
  std::vector<std::pair<std::string, double>> merges;
  std::error_code error;
  if (!fs::exists(file, error)) return merges;
  long number = 0;
  config::ForEachLine(
      "merges file", file.string(), config::kDataFileLimitBytes, [&](const std::string& line) {
        ++number;
        const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded()) return;  // The torn last line of an interrupted run.
        const runtime::MergeRecord r =
            config::MergeRecordFromJson(j, file.string() + ":" + std::to_string(number));
        if (std::isfinite(r.actual_merge_time_s)) {
          merges.emplace_back(r.vehicle, r.actual_merge_time_s);
        }
      });
  return merges;
}

std::vector<TimeSpacePoint> ReadMainRoadPoints(const fs::path& file) {
  std::vector<TimeSpacePoint> points;
  config::ForEachTrajectoryRow(file.string(), [&](const runtime::TrajectoryRow& r) {
    if (r.road == runtime::Road::kMain) points.push_back({r.time_s, r.position_m, r.speed_mps});
  });
  return points;
}

std::string WriteTimeSpace(const fs::path& dir, const std::string& name, const std::string& title,
                           const std::vector<TimeSpacePoint>& points,
                           const std::vector<std::pair<std::string, double>>& merges) {
  std::ofstream data(dir / (name + ".dat"));
  data << "# t_s position_from_merge_m speed_mps (main road)\n";
  for (const TimeSpacePoint& p : points) {
    data << p.time_s << ' ' << p.position_m << ' ' << p.speed_mps << '\n';
  }
  std::ofstream marks(dir / (name + "_merges.dat"));
  marks << "# t_f_s position_m vehicle\n";
  for (const auto& [id, t] : merges) marks << t << " 0 " << id << '\n';
  std::ostringstream gp;
  gp << "set title " << Quoted(title) << "\n"
     << "set xlabel 'time (s)'\nset ylabel 'position from the merge point (m)'\n"
     << "set cblabel 'speed (m/s)'\nset palette rgb 33,13,10\n"
     << "set key below horizontal height 1.5\n"
     << "plot " << Quoted(name + ".dat")
     << " using 1:2:3 with points pt 7 ps 0.25 lc palette title 'main-road vehicle', \\\n"
     << "     " << Quoted(name + "_merges.dat")
     << " using 1:2 with points pt 6 ps 1.6 lw 2 lc rgb 'black' title 'merge'\n";
  return gp.str();
}

}  // namespace mergemu::cli
