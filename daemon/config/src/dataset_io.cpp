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

namespace {

// A data file's lines, numbered from 1; a line over kInputLineLimitBytes is an error naming it.
class DataLines {
 public:
  explicit DataLines(const std::string& file)
      : file_(file), in_("data file", file, kDataFileLimitBytes) {}
  // The next line into line(); false at the end.
  bool Next() {
    const LineRead read = ReadLine(in_, &line_);
    if (read == LineRead::kTooLong) {
      throw ConfigError(file_ + ":" + std::to_string(number_ + 1),
                        Excerpt(line_, kQuotedLimitBytes),
                        "a line of at most " + DescribeLimit(kInputLineLimitBytes));
    }
    if (read != LineRead::kLine) return false;
    ++number_;
    return true;
  }
  std::string& line() { return line_; }
  [[nodiscard]] long number() const { return number_; }
  [[nodiscard]] std::string Where() const { return file_ + ":" + std::to_string(number_); }
  [[nodiscard]] const std::string& file() const { return file_; }

 private:
  std::string file_;
  BoundedFileStream in_;
  std::string line_;
  long number_{0};
};

// The recipe line (first), then a record per non-blank line.
void ReadJsonLines(DataLines& lines, DataSet* data) {
  while (lines.Next()) {
    const std::string& line = lines.line();
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception& e) {
      throw ConfigError(lines.Where(), "(line)", "valid JSON (" + LibraryMessage(e.what()) + ")");
    }
    if (lines.number() == 1 && j.is_object() && j.contains("recipe")) {
      data->recipe = j["recipe"];
      continue;
    }
    data->records.push_back(RecordFromJson(j, lines.Where()));
  }
}

// One CSV row under `header` (n vehicles), every cell but status a finite number (violation may
// be infinite: no feasible mu).
DataRecord CsvRecord(const std::vector<std::string>& cells, const std::vector<std::string>& header,
                     int n, const std::string& where) {
  auto cell = [&](std::size_t c) {
    const std::string& text = cells[c];
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    const bool inf_ok = header[c] == "violation" && std::isinf(v);
    if (text.empty() || end != text.c_str() + text.size() || (!std::isfinite(v) && !inf_ok)) {
      throw ConfigError(where + ": " + header[c], Show(json(text)), "a finite number");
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
  return d;
}

// "# <recipe JSON>" comment lines, the header CsvHeader(n) wrote, then a record per row.
void ReadCsvLines(DataLines& lines, DataSet* data) {
  std::vector<std::string> header;
  int n = -1;
  while (lines.Next()) {
    std::string& line = lines.line();
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line.rfind("# ", 0) == 0) {
      try {
        data->recipe = json::parse(line.substr(2));
      } catch (const json::exception& e) {
        throw ConfigError(lines.Where(), "(recipe comment)",
                          "valid JSON (" + LibraryMessage(e.what()) + ")");
      }
      continue;
    }
    const std::vector<std::string> cells = SplitCsv(line);
    if (header.empty()) {
      header = cells;
      n = static_cast<int>((header.size() - 10) / 2);
      if (header.size() < 12 || CsvHeader(n) != header) {
        throw ConfigError(lines.Where(), Show(line), "the header written by mergemu dataset");
      }
      continue;
    }
    if (cells.size() != header.size()) {
      throw ConfigError(lines.Where(), std::to_string(cells.size()) + " columns",
                        std::to_string(header.size()) + " columns");
    }
    data->records.push_back(CsvRecord(cells, header, n, lines.Where()));
  }
  if (header.empty()) throw ConfigError("data file", lines.file(), "a header line and data rows");
}

}  // namespace

DataSet ReadDataSet(const std::string& file) {
  const DataFormat format = DataFormatFor(file, "data file");
  DataLines lines(file);
  DataSet data;
  if (format == DataFormat::kJsonLines) {
    ReadJsonLines(lines, &data);
  } else {
    ReadCsvLines(lines, &data);
  }
  return data;
}

}  // namespace mergemu::config
