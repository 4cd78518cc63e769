#include "mergemu/config/batch_json.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

#include "mergemu/config/json_reader.hpp"

namespace mergemu::config {
namespace {

using nlohmann::json;

json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

}  // namespace

json ToJson(const batch::SampleStats& s) {
  return {{"count", s.count},     {"mean", Finite(s.mean)}, {"median", Finite(s.median)},
          {"sd", Finite(s.sd)},   {"q1", Finite(s.q1)},     {"q3", Finite(s.q3)},
          {"iqr", Finite(s.iqr)}, {"min", Finite(s.min)},   {"max", Finite(s.max)}};
}

json ToJson(const batch::PairedDifference& d) {
  json j = {{"status", batch::ToString(d.status)},
            {"pairs", d.pairs},
            {"baseline_mean", Finite(d.baseline_mean)},
            {"policy_mean", Finite(d.treatment_mean)},
            {"mean_difference", Finite(d.mean_difference)},
            {"ci_low", Finite(d.ci_low)},
            {"ci_high", Finite(d.ci_high)},
            {"relative_difference", Finite(d.relative_difference)},
            {"relative_ci_low", Finite(d.relative_ci_low)},
            {"relative_ci_high", Finite(d.relative_ci_high)}};
  if (!d.message.empty()) j["message"] = d.message;
  return j;
}

json ToJson(const batch::BootstrapParams& p) {
  return {{"method", "percentile, paired resampling of seeds"},
          {"resamples", p.resamples},
          {"confidence", p.confidence},
          {"seed", p.seed}};
}

json ToJson(const batch::Comparison& c) {
  json metrics = json::object();
  for (const batch::MetricComparison& m : c.metrics) {
    json per_policy = json::object();
    for (const batch::PolicyStats& p : m.per_policy) per_policy[p.policy] = ToJson(p.stats);
    json vs = json::object();
    for (const batch::PolicyDifference& p : m.vs_baseline) vs[p.policy] = ToJson(p.difference);
    metrics[m.metric] = {{"per_policy", per_policy}, {"vs_baseline", vs}};
  }
  return {{"baseline", c.policies.empty() ? json(nullptr) : json(c.policies.front())},
          {"policies", c.policies},
          {"metrics", metrics}};
}

namespace {

std::vector<std::string> SplitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream fields(line);
  while (std::getline(fields, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

std::string CsvNumber(double v) {
  std::ostringstream out;
  out << std::setprecision(12) << v;
  return out.str();
}

double ParseCell(const std::string& cell, const std::string& where) {
  char* end = nullptr;
  const double v = std::strtod(cell.c_str(), &end);
  if (cell.empty() || end != cell.c_str() + cell.size() || !std::isfinite(v))
    throw ConfigError(where, "\"" + cell + "\"", "a number or empty");
  return v;
}

}  // namespace

std::string RunsCsv(const std::vector<RunsCsvRow>& rows) {
  std::set<std::string> names;
  for (const RunsCsvRow& r : rows)
    for (const auto& [name, value] : r.metrics) names.insert(name);
  std::ostringstream csv;
  csv << kRunsCsvKeyColumns;
  for (const std::string& name : names) csv << "," << name;
  csv << "\n";
  for (const RunsCsvRow& r : rows) {
    csv << r.seed << "," << r.policy << "," << r.status << "," << r.exit_code;
    for (const std::string& name : names) {
      const auto it = r.metrics.find(name);
      csv << "," << (it == r.metrics.end() ? "" : CsvNumber(it->second));
    }
    csv << "\n";
  }
  return csv.str();
}

std::vector<RunsCsvRow> ReadRunsCsv(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw ConfigError(file, "unreadable", "a runs.csv file");
  std::string line;
  if (!std::getline(in, line) || line.rfind(std::string(kRunsCsvKeyColumns) + ",", 0) != 0) {
    throw ConfigError(file + ":1", "\"" + line.substr(0, 60) + "\"",
                      std::string("a header starting ") + kRunsCsvKeyColumns + ",");
  }
  const std::vector<std::string> header = SplitCells(line);
  std::vector<RunsCsvRow> rows;
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    const std::string where = file + ":" + std::to_string(n);
    const std::vector<std::string> cells = SplitCells(line);
    if (cells.size() != header.size())
      throw ConfigError(where, "\"" + line.substr(0, 60) + "\"",
                        std::to_string(header.size()) + " cells, as the header");
    RunsCsvRow r;
    char* end = nullptr;
    r.seed = std::strtoull(cells[0].c_str(), &end, 10);
    if (cells[0].empty() || *end != '\0')
      throw ConfigError(where + " seed", "\"" + cells[0] + "\"", "a seed");
    r.policy = cells[1];
    r.status = cells[2];
    r.exit_code = static_cast<int>(ParseCell(cells[3], where + " exit_code"));
    for (std::size_t k = 4; k < cells.size(); ++k)
      if (!cells[k].empty()) r.metrics[header[k]] = ParseCell(cells[k], where + " " + header[k]);
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace mergemu::config
