#include "mergemu/config/runs_csv.hpp"

#include <iomanip>
#include <sstream>

#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;

// The columns before the metrics'.
constexpr const char* kRunColumns = "seed,policy,status,exit_code";
constexpr std::size_t kRunColumnCount = 4;

std::string Cell(const json& v) {
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  std::ostringstream out;
  out << std::setprecision(12) << v.get<double>();
  return out.str();
}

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

// A JSON number spelled as the cell (the forms Cell writes), or null when it is not one.
json Number(const std::string& cell) {
  const json v = json::parse(cell, nullptr, false);
  return v.is_number() ? v : json();
}

std::vector<std::string> ReadHead(LineReader& in, const std::string& file) {
  std::string line;
  if (!in.Next(&line) || line != RunsVersionLine()) {
    throw ConfigError(file + ":1", Excerpt(line),
                      "\"" + RunsVersionLine() + "\" (runs.csv as this build writes it)");
  }
  const std::vector<std::string> head = in.Next(&line) ? Cells(line) : std::vector<std::string>{};
  if (head.size() < kRunColumnCount ||
      Cells(kRunColumns) !=
          std::vector<std::string>(head.begin(), head.begin() + kRunColumnCount)) {
    throw ConfigError(file + ":2", Excerpt(line),
                      std::string(kRunColumns) + " then the metrics' names (format_version " +
                          std::to_string(kRunsFormatVersion) + ")");
  }
  return {head.begin() + kRunColumnCount, head.end()};
}

RunsRow ReadRow(const std::vector<std::string>& cells, const std::vector<std::string>& metrics,
                const std::string& where) {
  RunsRow row;
  const json seed = Number(cells[0]);
  if (!seed.is_number_unsigned() && !(seed.is_number_integer() && seed.get<long>() >= 0)) {
    throw ConfigError(where + " seed", Excerpt(cells[0]), "an integer >= 0");
  }
  row.seed = seed.get<std::uint64_t>();
  row.policy = cells[1];
  row.status = cells[2];
  const json code = Number(cells[3]);
  if (!code.is_number_integer()) {
    throw ConfigError(where + " exit_code", Excerpt(cells[3]), "an integer");
  }
  row.exit_code = code.get<int>();
  for (std::size_t k = 0; k < metrics.size(); ++k) {
    const std::string& cell = cells[kRunColumnCount + k];
    if (cell.empty()) continue;
    const json value = Number(cell);
    if (value.is_null()) throw ConfigError(where + " " + metrics[k], Excerpt(cell), "a number");
    row.metrics[metrics[k]] = value;
  }
  return row;
}

}  // namespace

std::string RunsVersionLine() {
  return "# mergemu runs.csv format_version " + std::to_string(kRunsFormatVersion);
}

std::string RunsCsvText(const RunsTable& table) {
  std::ostringstream csv;
  csv << RunsVersionLine() << "\n" << kRunColumns;
  for (const std::string& name : table.metrics) csv << "," << name;
  csv << "\n";
  for (const RunsRow& row : table.rows) {
    csv << row.seed << "," << row.policy << "," << row.status << "," << row.exit_code;
    for (const std::string& name : table.metrics) {
      const auto it = row.metrics.find(name);
      csv << "," << (it == row.metrics.end() ? "" : Cell(it->second));
    }
    csv << "\n";
  }
  return csv.str();
}

RunsTable ReadRunsCsv(const std::string& file) {
  LineReader in("runs file", file, kRunDocumentLimitBytes);
  RunsTable table;
  table.metrics = ReadHead(in, file);
  std::string line;
  for (std::size_t number = 3; in.Next(&line); ++number) {
    const std::string where = file + ":" + std::to_string(number);
    const std::vector<std::string> cells = Cells(line);
    if (cells.size() != kRunColumnCount + table.metrics.size()) {
      throw ConfigError(where, Excerpt(line),
                        std::to_string(kRunColumnCount + table.metrics.size()) +
                            " cells, as the column line names");
    }
    table.rows.push_back(ReadRow(cells, table.metrics, where));
  }
  return table;
}

}  // namespace mergemu::config
