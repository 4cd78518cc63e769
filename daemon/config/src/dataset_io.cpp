#include "mergemu/config/dataset_io.hpp"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>

#include "json_values.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {

using detail::ReadFinite;
using detail::ReadVector;
using detail::Required;
using detail::VectorJson;
using nlohmann::json;

namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

DataFormat DataFormatFor(const std::string& file, const std::string& flag) {
  const std::string lower = Lower(file);
  if (EndsWith(lower, ".csv")) return DataFormat::kCsv;
  if (EndsWith(lower, ".jsonl") || EndsWith(lower, ".ndjson")) return DataFormat::kJsonLines;
  throw ConfigError(flag, file, "a file name ending in .csv, .jsonl or .ndjson");
}

namespace {

json RecordJson(const DataRecord& d) {
  return {{"index", d.index},
          {"positions", VectorJson(d.state.position_m)},
          {"speeds", VectorJson(d.state.speed_mps)},
          {"mu_star", d.mu_star},
          {"cost_star", d.cost_star},
          {"feasible", d.feasible},
          {"status", d.status},
          {"violation", std::isfinite(d.violation_mps2) ? json(d.violation_mps2) : json(nullptr)},
          {"max_accel", d.max_accel_mps2},
          {"min_accel", d.min_accel_mps2},
          {"cost_0_5", d.cost_0_5},
          {"feasible_0_5", d.feasible_0_5}};
}

DataRecord RecordFromJson(const json& j, const std::string& path) {
  ObjectReader r(j, path);
  DataRecord d;
  const json& index = Required(r, "index", "an integer >= 0");
  if (!index.is_number_unsigned())
    throw ConfigError(r.PathOf("index"), Show(index), "an integer >= 0");
  d.index = index.get<std::uint64_t>();
  d.state.position_m = ReadVector(Required(r, "positions", "an array"), r.PathOf("positions"), -1);
  d.state.speed_mps =
      ReadVector(Required(r, "speeds", "an array"), r.PathOf("speeds"), d.state.position_m.size());
  if (d.state.position_m.size() == 0) {
    throw ConfigError(r.PathOf("positions"), "[]", "at least one vehicle");
  }
  d.mu_star = ReadFinite(Required(r, "mu_star", "a number"), r.PathOf("mu_star"));
  d.cost_star = ReadFinite(Required(r, "cost_star", "a number"), r.PathOf("cost_star"));
  r.Read("feasible", d.feasible);
  r.Read("status", d.status);
  const json& violation = Required(r, "violation", "a number or null");
  d.violation_mps2 = violation.is_null() ? std::numeric_limits<double>::infinity()
                                         : ReadFinite(violation, r.PathOf("violation"));
  d.max_accel_mps2 = ReadFinite(Required(r, "max_accel", "a number"), r.PathOf("max_accel"));
  d.min_accel_mps2 = ReadFinite(Required(r, "min_accel", "a number"), r.PathOf("min_accel"));
  d.cost_0_5 = ReadFinite(Required(r, "cost_0_5", "a number"), r.PathOf("cost_0_5"));
  r.Read("feasible_0_5", d.feasible_0_5);
  r.Finish();
  return d;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

std::vector<std::string> CsvHeader(int n) {
  std::vector<std::string> h{"index"};
  for (int i = 0; i < n; ++i) h.push_back("x" + std::to_string(i));
  for (int i = 0; i < n; ++i) h.push_back("v" + std::to_string(i));
  for (const char* c : {"mu_star", "cost_star", "feasible", "status", "violation", "max_accel",
                        "min_accel", "cost_0_5", "feasible_0_5"}) {
    h.emplace_back(c);
  }
  return h;
}

}  // namespace

void WriteDataSet(std::ostream& out, DataFormat format, const DataSet& data) {
  if (format == DataFormat::kJsonLines) {
    out << json{{"recipe", data.recipe}}.dump() << "\n";
    for (const DataRecord& d : data.records) out << RecordJson(d).dump() << "\n";
    return;
  }
  const int n =
      data.records.empty() ? 0 : static_cast<int>(data.records[0].state.position_m.size());
  out << "# " << data.recipe.dump() << "\n";
  const std::vector<std::string> header = CsvHeader(n);
  for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
  out << "\n" << std::setprecision(17);
  for (const DataRecord& d : data.records) {
    out << d.index;
    for (int i = 0; i < n; ++i) out << "," << d.state.position_m(i);
    for (int i = 0; i < n; ++i) out << "," << d.state.speed_mps(i);
    out << "," << d.mu_star << "," << d.cost_star << "," << (d.feasible ? 1 : 0) << "," << d.status
        << "," << d.violation_mps2 << "," << d.max_accel_mps2 << "," << d.min_accel_mps2 << ","
        << d.cost_0_5 << "," << (d.feasible_0_5 ? 1 : 0) << "\n";
  }
}

DataSet ReadDataSet(const std::string& file) {
  const DataFormat format = DataFormatFor(file, "data file");
  BoundedFileStream in("data file", file, kDataFileLimitBytes);
  DataSet data;
  std::string line;
  long number = 0;
  auto where = [&] { return file + ":" + std::to_string(number); };
  auto next_line = [&] {
    const LineRead read = ReadLine(in, &line);
    if (read == LineRead::kTooLong) {
      throw ConfigError(file + ":" + std::to_string(number + 1), Excerpt(line, kQuotedLimitBytes),
                        "a line of at most " + DescribeLimit(kInputLineLimitBytes));
    }
    return read == LineRead::kLine;
  };
  if (format == DataFormat::kJsonLines) {
    while (next_line()) {
      ++number;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      json j;
      try {
        j = json::parse(line);
      } catch (const json::exception& e) {
        throw ConfigError(where(), "(line)", "valid JSON (" + LibraryMessage(e.what()) + ")");
      }
      if (number == 1 && j.is_object() && j.contains("recipe")) {
        data.recipe = j["recipe"];
        continue;
      }
      data.records.push_back(RecordFromJson(j, where()));
    }
    return data;
  }
  std::vector<std::string> header;
  int n = -1;
  while (next_line()) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line.rfind("# ", 0) == 0) {
      try {
        data.recipe = json::parse(line.substr(2));
      } catch (const json::exception& e) {
        throw ConfigError(where(), "(recipe comment)",
                          "valid JSON (" + LibraryMessage(e.what()) + ")");
      }
      continue;
    }
    const std::vector<std::string> cells = SplitCsv(line);
    if (header.empty()) {
      header = cells;
      n = static_cast<int>((header.size() - 10) / 2);
      if (header.size() < 12 || CsvHeader(n) != header) {
        throw ConfigError(where(), Show(line), "the header written by mergemu dataset");
      }
      continue;
    }
    if (cells.size() != header.size()) {
      throw ConfigError(where(), std::to_string(cells.size()) + " columns",
                        std::to_string(header.size()) + " columns");
    }
    auto cell = [&](std::size_t c) {
      const std::string& text = cells[c];
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      const bool inf_ok = header[c] == "violation" && std::isinf(v);
      if (text.empty() || end != text.c_str() + text.size() || (!std::isfinite(v) && !inf_ok)) {
        throw ConfigError(where() + ": " + header[c], Show(json(text)), "a finite number");
      }
      return v;
    };
    DataRecord d;
    d.index = static_cast<std::uint64_t>(cell(0));
    d.state.position_m.resize(n);
    d.state.speed_mps.resize(n);
    for (int i = 0; i < n; ++i) {
      d.state.position_m(i) = cell(1 + i);
      d.state.speed_mps(i) = cell(1 + n + i);
    }
    std::size_t c = 1 + 2 * static_cast<std::size_t>(n);
    d.mu_star = cell(c++);
    d.cost_star = cell(c++);
    d.feasible = cell(c++) != 0.0;
    d.status = cells[c++];
    d.violation_mps2 = cell(c++);
    d.max_accel_mps2 = cell(c++);
    d.min_accel_mps2 = cell(c++);
    d.cost_0_5 = cell(c++);
    d.feasible_0_5 = cell(c++) != 0.0;
    data.records.push_back(std::move(d));
  }
  if (header.empty()) throw ConfigError("data file", file, "a header line and data rows");
  return data;
}

}  // namespace mergemu::config
