#include "report_plot_common.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iterator>
#include <set>
#include <sstream>

#include "mergemu/batch/report.hpp"
#include "mergemu/config/atomic_file.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/run_json.hpp"

namespace mergemu::cli::plots {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const char* const kColours[] = {"#1b6ac9", "#d1495b", "#2a9d8f", "#e9a23b", "#6d597a"};

}  // namespace

std::string Quote(const std::string& text) {
  std::string q = "'";
  for (char c : text) q += c == '\'' ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "?";
  std::ostringstream out;
  out << std::setprecision(10) << v;
  return out.str();
}

std::string OpenLoop(const std::string& name, int width, int height) {
  std::ostringstream s;
  s << "# Drawn by mergemu report; rerun with: gnuplot " << name << ".gp (in this directory)\n"
    << "set datafile missing '?'\n"
    << "do for [fmt in 'png svg'] {\n"
    << "  if (fmt eq 'png') { set terminal pngcairo noenhanced size " << width << "," << height
    << " font 'Sans,10' } else { set terminal svg noenhanced size " << width << "," << height
    << " font 'Sans,10' dynamic }\n"
    << "  set output '" << name << ".'.fmt\n";
  return s.str();
}

std::string YRange(double lo, double hi) {
  const std::optional<batch::AxisRange> r = batch::WidenedRange(lo, hi);
  if (!r) return "  set autoscale y\n";
  return "  set yrange [" + Num(r->lo) + ":" + Num(r->hi) + "]\n";
}

void Extent::Add(double v) {
  if (!std::isfinite(v)) return;
  lo = std::isnan(lo) ? v : std::min(lo, v);
  hi = std::isnan(hi) ? v : std::max(hi, v);
}

bool WriteLevelBlocks(const std::string& header, std::vector<LevelBlock> blocks,
                      const std::filesystem::path& file) {
  std::ostringstream data;
  data << header << "\n";
  std::set<double> levels;
  for (std::size_t n = 0; n < blocks.size(); ++n) {
    data << (n ? "\n\n" : "") << "# " << blocks[n].name << "\n";
    auto& rows = blocks[n].rows;
    for (const auto& row : rows) levels.insert(row.first);
    std::stable_sort(rows.begin(), rows.end(),
                     [](const auto& l, const auto& r) { return l.first < r.first; });
    for (const auto& row : rows) data << row.second << "\n";
  }
  if (levels.size() < 2) return false;
  config::WriteFileAtomically(file.string(), data.str());
  return true;
}

std::string Colour(std::size_t i) { return kColours[i % std::size(kColours)]; }

std::vector<runtime::MergeRecord> ReadMergeRecords(const fs::path& file) {
  std::vector<runtime::MergeRecord> records;
  std::error_code error;
  if (!fs::exists(file, error)) return records;
  long number = 0;
  config::ForEachLine(
      "merges file", file.string(), config::kDataFileLimitBytes, [&](const std::string& line) {
        ++number;
        if (line.empty()) return;
        const json j = json::parse(line, nullptr, false);
        if (j.is_discarded()) return;
        records.push_back(
            config::MergeRecordFromJson(j, file.string() + ":" + std::to_string(number)));
      });
  return records;
}

const BatchRun* RunOf(const BatchOutputs& b, std::uint64_t seed, std::size_t policy) {
  for (const BatchRun& r : b.runs)
    if (r.seed == seed && r.policy == policy && r.summary) return &r;
  return nullptr;
}

}  // namespace mergemu::cli::plots
