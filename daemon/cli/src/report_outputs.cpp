#include "report_outputs.hpp"

#include <fstream>
#include <map>
#include <ostream>
#include <set>
#include <sstream>

#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/batch_json.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/json_reader.hpp"
#include "mergemu/config/runs_csv.hpp"
#include "report_document.hpp"
#include "report_plots.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr std::size_t kTailLines = 3;
constexpr std::size_t kTailChars = 600;

std::map<std::string, json> NumericMetrics(const json& summary) {
  std::map<std::string, json> metrics;
  for (const auto& [name, value] : summary["metrics"].items()) {
    if (value.is_number()) metrics[name] = value;
  }
  return metrics;
}

}  // namespace

bool IsComplete(const std::optional<json>& summary) {
  return summary && summary->value("complete", false) && summary->contains("metrics") &&
         (*summary)["metrics"].is_object();
}

std::string Tail(const fs::path& file) {
  std::string end;
  try {
    end = config::ReadFileTail("stderr log", file.string(), config::kLogTailBytes);
  } catch (const config::ConfigError& e) {
    std::error_code error;
    return fs::exists(file, error) ? e.what() : "";
  }
  std::istringstream in(end);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) lines.push_back(line);
  }
  std::string tail;
  const std::size_t first = lines.size() > kTailLines ? lines.size() - kTailLines : 0;
  for (std::size_t i = first; i < lines.size(); ++i) tail += (tail.empty() ? "" : "\n") + lines[i];
  if (tail.size() > kTailChars) tail = tail.substr(tail.size() - kTailChars);
  return tail;
}

std::string RunDirName(const batch::PolicySpec& policy, std::uint64_t seed) {
  return policy.dir_name() + "-" + std::to_string(seed);
}

OutputsWritten WriteBatchOutputs(const BatchOutputs& b, const fs::path& out_dir,
                                 std::ostream& err) {
  fs::create_directories(out_dir);
  std::vector<std::string> labels;
  for (const batch::PolicySpec& p : b.policies) labels.push_back(p.label);

  OutputsWritten written;
  std::set<std::string> metric_names;
  std::vector<batch::RunResult> results;
  json failures = json::array();
  std::map<std::string, std::size_t> by_status;
  for (const BatchRun& run : b.runs) {
    batch::RunResult r;
    r.seed = run.seed;
    r.policy = labels[run.policy];
    r.complete = run.summary.has_value();
    ++by_status[run.status];
    if (run.summary) {
      ++written.complete;
      for (const auto& [name, value] : NumericMetrics(*run.summary)) {
        metric_names.insert(name);
        r.metrics[name] = value.get<double>();
      }
    } else {
      ++written.not_complete;
      failures.push_back({{"seed", run.seed},
                          {"policy", r.policy},
                          {"status", run.status},
                          {"exit_code", run.exit_code},
                          {"stderr_tail", run.reason}});
    }
    results.push_back(std::move(r));
  }

  config::RunsTable table;
  table.metrics.assign(metric_names.begin(), metric_names.end());
  for (const BatchRun& run : b.runs) {
    table.rows.push_back(
        {run.seed, labels[run.policy], run.status, run.exit_code,
         run.summary ? NumericMetrics(*run.summary) : std::map<std::string, json>{}});
  }
  config::WriteFileAtomically((out_dir / "runs.csv").string(), config::RunsCsvText(table));

  const batch::Comparison comparison =
      batch::Compare(results, labels, b.bootstrap, batch::BaselineIndices(b.policies));
  const PlotsResult plots = WritePlots(b, comparison, out_dir / "plots", err);
  written.plots_drawn = plots.drawn;

  json c = config::ToJson(comparison);
  c["bootstrap"] = config::ToJson(b.bootstrap);
  c["meta"] = b.meta;
  c["partial"] = !b.partial_reason.empty();
  if (!b.partial_reason.empty()) c["partial_reason"] = b.partial_reason;
  c["runs"] = {{"total", b.runs.size()},
               {"complete", written.complete},
               {"failed", written.not_complete},
               {"by_status", by_status}};
  c["failures"] = failures;
  c["plots"] = plots.meta;
  config::WriteFileAtomically((out_dir / "comparison.json").string(), c.dump(1) + "\n");

  WriteReport(b, comparison, plots, written, out_dir);
  return written;
}

}  // namespace mergemu::cli
