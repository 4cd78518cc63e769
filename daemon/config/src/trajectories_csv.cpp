#include "mergemu/config/trajectories_csv.hpp"

#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

using runtime::TrajectoryRow;

// One column: its name, what a cell must be, and how a row's field is written to and read from
// the cell (read returns false when the cell is not what `expected` says).
struct Column {
  const char* name;
  const char* expected;
  void (*write)(std::string&, const TrajectoryRow&);
  bool (*read)(const std::string&, TrajectoryRow*);
};

// The whole cell as a number (strtod's forms, so the writer's "nan" and "inf" read back).
bool ParseNumber(const std::string& cell, double* value) {
  if (cell.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(cell.c_str(), &end);
  return end == cell.c_str() + cell.size() && errno != ERANGE;
}

// 9 significant digits (sub-millimetre positions over 10 km, microseconds over a day), as
// printf's %.9g writes them, through std::to_chars: an ostream's << took about 2 us a row.
constexpr int kSignificantDigits = 9;
void AppendNumber(std::string& out, double value) {
  char buffer[32];
  const std::to_chars_result r = std::to_chars(buffer, buffer + sizeof buffer, value,
                                               std::chars_format::general, kSignificantDigits);
  out.append(buffer, r.ptr);
}

template <double TrajectoryRow::*F>
void PutNumber(std::string& out, const TrajectoryRow& row) {
  AppendNumber(out, row.*F);
}
template <double TrajectoryRow::*F>
bool GetNumber(const std::string& cell, TrajectoryRow* row) {
  return ParseNumber(cell, &(row->*F));
}
// NaN ("none") is an empty cell.
template <double TrajectoryRow::*F>
void PutNumberOrNone(std::string& out, const TrajectoryRow& row) {
  if (std::isfinite(row.*F)) AppendNumber(out, row.*F);
}
template <double TrajectoryRow::*F>
bool GetNumberOrNone(const std::string& cell, TrajectoryRow* row) {
  if (cell.empty()) {
    row->*F = runtime::kNone;
    return true;
  }
  return ParseNumber(cell, &(row->*F)) && std::isfinite(row->*F);
}
template <std::string TrajectoryRow::*F>
void PutText(std::string& out, const TrajectoryRow& row) {
  out += row.*F;
}
template <std::string TrajectoryRow::*F>
bool GetText(const std::string& cell, TrajectoryRow* row) {
  row->*F = cell;
  return true;
}
template <std::string TrajectoryRow::*F>
bool GetId(const std::string& cell, TrajectoryRow* row) {
  row->*F = cell;
  return !cell.empty();
}

void PutRoad(std::string& out, const TrajectoryRow& row) { out += runtime::ToString(row.road); }
bool GetRoad(const std::string& cell, TrajectoryRow* row) {
  for (const runtime::Road road :
       {runtime::Road::kMain, runtime::Road::kRamp, runtime::Road::kOther}) {
    if (cell == runtime::ToString(road)) {
      row->road = road;
      return true;
    }
  }
  return false;
}

void PutLane(std::string& out, const TrajectoryRow& row) { out += std::to_string(row.lane); }
bool GetLane(const std::string& cell, TrajectoryRow* row) {
  double lane = 0.0;
  if (!ParseNumber(cell, &lane) || lane != std::floor(lane) || lane < 0.0 || lane > 1e6) {
    return false;
  }
  row->lane = static_cast<int>(lane);
  return true;
}

// The columns, in the file's order.
const Column kColumns[] = {
    {"t", "a number (s)", PutNumber<&TrajectoryRow::time_s>, GetNumber<&TrajectoryRow::time_s>},
    {"vehicle", "a vehicle id", PutText<&TrajectoryRow::vehicle>, GetId<&TrajectoryRow::vehicle>},
    {"road", "main, ramp or other", PutRoad, GetRoad},
    {"position", "a number (m)", PutNumber<&TrajectoryRow::position_m>,
     GetNumber<&TrajectoryRow::position_m>},
    {"speed", "a number (m/s)", PutNumber<&TrajectoryRow::speed_mps>,
     GetNumber<&TrajectoryRow::speed_mps>},
    {"accel_cmd", "a finite number (m/s^2) or nothing",
     PutNumberOrNone<&TrajectoryRow::accel_cmd_mps2>,
     GetNumberOrNone<&TrajectoryRow::accel_cmd_mps2>},
    {"mu", "a finite number or nothing", PutNumberOrNone<&TrajectoryRow::mu>,
     GetNumberOrNone<&TrajectoryRow::mu>},
    {"edge", "an edge id (empty where SUMO gives none)", PutText<&TrajectoryRow::edge>,
     GetText<&TrajectoryRow::edge>},
    {"lane", "a lane index", PutLane, GetLane},
    {"lane_position", "a number (m)", PutNumber<&TrajectoryRow::lane_position_m>,
     GetNumber<&TrajectoryRow::lane_position_m>},
    {"x", "a number (m)", PutNumber<&TrajectoryRow::x_m>, GetNumber<&TrajectoryRow::x_m>},
    {"y", "a number (m)", PutNumber<&TrajectoryRow::y_m>, GetNumber<&TrajectoryRow::y_m>},
};

std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> cells(1);
  for (const char c : line) {
    if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  return cells;
}

std::string At(const std::string& file, std::size_t number) {
  return file + ":" + std::to_string(number);
}

// The row of `line`, or the error that refuses it.
std::optional<ConfigError> ParseRow(const std::string& line, const std::string& where,
                                    TrajectoryRow* row) {
  const std::vector<std::string> cells = Cells(line);
  if (cells.size() != std::size(kColumns)) {
    return ConfigError(where, Excerpt(line),
                       std::to_string(std::size(kColumns)) + " cells: " + TrajectoryColumns());
  }
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (!kColumns[k].read(cells[k], row)) {
      return ConfigError(where + " " + kColumns[k].name, Excerpt(cells[k]), kColumns[k].expected);
    }
  }
  return std::nullopt;
}

// The version line and the column line, or the error naming the line that differs.
void ReadHead(LineReader& in, const std::string& file) {
  std::string line;
  const std::string version = TrajectoriesVersionLine();
  if (!in.Next(&line) || line != version) {
    throw ConfigError(At(file, 1), Excerpt(line),
                      "\"" + version + "\" (trajectories.csv as this build writes it)");
  }
  const std::string columns = TrajectoryColumns();
  if (!in.Next(&line) || line != columns) {
    throw ConfigError(At(file, 2), Excerpt(line),
                      "the columns " + columns + " (format_version " +
                          std::to_string(kTrajectoriesFormatVersion) + ")");
  }
}

}  // namespace

std::string TrajectoriesVersionLine() {
  return "# mergemu trajectories.csv format_version " + std::to_string(kTrajectoriesFormatVersion);
}

std::string TrajectoryColumns() {
  std::string names;
  for (const Column& c : kColumns) names += (names.empty() ? "" : ",") + std::string(c.name);
  return names;
}

void WriteTrajectoriesHead(std::ostream& csv) {
  csv << TrajectoriesVersionLine() << '\n' << TrajectoryColumns() << '\n';
}

void WriteTrajectoryRow(std::ostream& csv, const TrajectoryRow& row) {
  thread_local std::string line;  // Its capacity stays: no allocation a row.
  line.clear();
  for (std::size_t k = 0; k < std::size(kColumns); ++k) {
    if (k > 0) line += ',';
    kColumns[k].write(line, row);
  }
  line += '\n';
  csv.write(line.data(), static_cast<std::streamsize>(line.size()));
}

void ForEachTrajectoryRow(const std::string& file,
                          const std::function<void(const TrajectoryRow&)>& row_fn) {
  LineReader in("trajectories file", file, kDataFileLimitBytes);
  ReadHead(in, file);
  // A row is refused only once a line follows it: the last one may be torn.
  std::string line;
  std::string next;
  bool have = in.Next(&line);
  for (std::size_t number = 3; have; ++number) {
    const bool more = in.Next(&next);
    TrajectoryRow row;
    if (const std::optional<ConfigError> error = ParseRow(line, At(file, number), &row)) {
      if (more) throw *error;
    } else {
      row_fn(row);
    }
    line.swap(next);
    have = more;
  }
}

std::vector<TrajectoryRow> ReadTrajectories(const std::string& file) {
  std::vector<TrajectoryRow> rows;
  ForEachTrajectoryRow(file, [&](const TrajectoryRow& row) { rows.push_back(row); });
  return rows;
}

}  // namespace mergemu::config
