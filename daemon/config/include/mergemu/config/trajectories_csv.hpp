// trajectories.csv, the run's row per vehicle and step (runtime::TrajectoryRow), written and read
// through one column list (trajectories_csv.cpp), so that a column cannot be written under one
// name and looked for under another. The file:
//   line 1   "# mergemu trajectories.csv format_version 1" (pandas' comment='#' and gnuplot skip
//            it)
//   line 2   the columns, TrajectoryColumns()
//   then     a row per vehicle and step; accel_cmd and mu empty where the loop does not drive the
//            vehicle or it has no gain (docs/daemon.md).
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "mergemu/runtime/records.hpp"

namespace mergemu::config {

inline constexpr int kTrajectoriesFormatVersion = 1;

// "# mergemu trajectories.csv format_version 1".
[[nodiscard]] std::string TrajectoriesVersionLine();
// "t,vehicle,road,position,speed,accel_cmd,mu,edge,lane,lane_position,x,y": the names of the
// column list the rows are written and read by.
[[nodiscard]] std::string TrajectoryColumns();

// The version line and the column line.
void WriteTrajectoriesHead(std::ostream& csv);
// One row; numbers with 9 significant digits (sub-millimetre positions over 10 km,
// microseconds over a day), as printf's %.9g writes them.
void WriteTrajectoryRow(std::ostream& csv, const runtime::TrajectoryRow& row);

// Calls `row_fn` with each row of `file` (read within kDataFileLimitBytes from a regular file,
// config/bounded_file.hpp). Throws ConfigError naming the file and line when the first line is
// not this build's version line, the second not TrajectoryColumns(), or a row does not parse
// ("FILE:N speed = abc: expected a number (m/s)"); a last line that does not parse is the torn
// end of an interrupted run and is skipped.
void ForEachTrajectoryRow(const std::string& file,
                          const std::function<void(const runtime::TrajectoryRow&)>& row_fn);
// Every row of `file`, as ForEachTrajectoryRow reads them.
[[nodiscard]] std::vector<runtime::TrajectoryRow> ReadTrajectories(const std::string& file);

}  // namespace mergemu::config
