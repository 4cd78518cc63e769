// The time-space diagram of one run, as `mergemu plot` and the batch report both draw it: every
// main-road row of trajectories.csv as a point (time, position from the merge point, negative
// before it) coloured by its speed, each merge of merges.jsonl a black circle at (actual t_f, 0).
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace mergemu::cli {

struct TimeSpacePoint {
  double time_s{0.0};
  double position_m{0.0};
  double speed_mps{0.0};
};

// (vehicle, actual t_f) of every merge in a merges.jsonl (none when the file is absent; a torn
// last line is skipped, a record of another format is an error naming its line).
[[nodiscard]] std::vector<std::pair<std::string, double>> ReadMergeTimes(
    const std::filesystem::path& file);

// The main-road rows of a trajectories.csv, read through the mapping that writes them.
[[nodiscard]] std::vector<TimeSpacePoint> ReadMainRoadPoints(const std::filesystem::path& file);

// Writes DIR/NAME.dat (t, position, speed) and DIR/NAME_merges.dat (t_f, 0, vehicle) and returns
// the gnuplot commands that draw them under `title` on whatever terminal the caller set.
[[nodiscard]] std::string WriteTimeSpace(const std::filesystem::path& dir, const std::string& name,
                                         const std::string& title,
                                         const std::vector<TimeSpacePoint>& points,
                                         const std::vector<std::pair<std::string, double>>& merges);

}  // namespace mergemu::cli
