#include "report_document.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "mergemu/batch/report.hpp"
#include "mergemu/config/atomic_file.hpp"

namespace mergemu::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using Row = std::vector<std::string>;

struct Table {
  Row header;
  std::vector<Row> rows;
};

std::string Fmt(double v, const char* format = "%.4g") {
  if (!std::isfinite(v)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

std::string WithInterval(double value, double lo, double hi, double scale, const char* format) {
  if (!std::isfinite(value)) return "-";
  return Fmt(scale * value, format) + " [" + Fmt(scale * lo, format) + ", " +
         Fmt(scale * hi, format) + "]";
}

// "1-3,5,7-9".
std::string SeedsText(const json& seeds) {
  std::vector<std::uint64_t> s;
  if (seeds.is_array())
    for (const json& v : seeds)
      if (v.is_number_unsigned() || v.is_number_integer()) s.push_back(v.get<std::uint64_t>());
  std::string text;
  for (std::size_t i = 0; i < s.size();) {
    std::size_t j = i;
    while (j + 1 < s.size() && s[j + 1] == s[j] + 1) ++j;
    text += (text.empty() ? "" : ",") + std::to_string(s[i]) +
            (j > i ? "-" + std::to_string(s[j]) : "");
    i = j + 1;
  }
  return text;
}

std::string MetaText(const json& v) {
  if (v.is_null()) return "-";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_float()) return Fmt(v.get<double>(), "%.6g");
  if (v.is_array()) {
    std::string text;
    for (const json& e : v) text += (text.empty() ? "" : ", ") + MetaText(e);
    return text;
  }
  if (v.is_object() && v.contains("shard"))
    return MetaText(v["shard"]) + " (" + MetaText(v.value("dir", json())) + ")";
  return v.dump();
}

void AddMetricRows(const batch::MetricComparison& m, const std::string& label, Table* table) {
  for (std::size_t p = 0; p < m.per_policy.size(); ++p) {
    const batch::SampleStats& s = m.per_policy[p].stats;
    Row row = {p == 0 ? label : "", m.per_policy[p].policy, std::to_string(s.count),
               Fmt(s.mean),         Fmt(s.median),          Fmt(s.sd),
               Fmt(s.iqr)};
    const auto vs = std::find_if(m.vs_baseline.begin(), m.vs_baseline.end(),
                                 [&](const auto& d) { return d.policy == m.per_policy[p].policy; });
    if (vs == m.vs_baseline.end()) {
      row.insert(row.end(), {"(baseline)", ""});
    } else {
      const batch::PairedDifference& d = vs->difference;
      row.push_back(WithInterval(d.mean_difference, d.ci_low, d.ci_high, 1.0, "%.4g"));
      row.push_back(WithInterval(d.relative_difference, d.relative_ci_low, d.relative_ci_high,
                                 100.0, "%+.1f"));
    }
    table->rows.push_back(std::move(row));
  }
}

std::string Markdown(const Table& t) {
  const auto line = [](const Row& r) {
    std::string s = "|";
    for (const std::string& c : r) {
      std::string cell;
      for (char ch : c) cell += ch == '|' ? std::string("\\|") : std::string(1, ch);
      s += " " + cell + " |";
    }
    return s + "\n";
  };
  std::string s = line(t.header) + "|";
  for (std::size_t i = 0; i < t.header.size(); ++i) s += "---|";
  s += "\n";
  for (const Row& r : t.rows) s += line(r);
  return s;
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Html(const Table& t) {
  std::string s = "<table>\n<tr>";
  for (const std::string& c : t.header) s += "<th>" + Escape(c) + "</th>";
  s += "</tr>\n";
  for (const Row& r : t.rows) {
    s += "<tr>";
    for (const std::string& c : r) s += "<td>" + Escape(c) + "</td>";
    s += "</tr>\n";
  }
  return s + "</table>\n";
}

std::string Base64(const std::string& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    std::uint32_t v = 0;
    for (std::size_t k = 0; k < 3; ++k)
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? kAlphabet[(v >> (18 - 6 * k)) & 0x3f] : '=';
  }
  return out;
}

std::string ReadBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// What report.md and report.html both say, in the order they say it.
struct ReportContent {
  std::string baseline;
  std::string status_line;
  std::vector<std::string> sentences;  // Each main metric of each policy against the baseline.
  std::string few_seeds;               // The warning when the sentences' intervals rest on few.
  Table main_table;
  Table other_table;
  Table failures;
  Table meta_table;
  std::string choice;  // Why the merge figure shows the merge it shows; empty
                       // without one.
};

std::vector<std::string> HeadlineSentences(const BatchOutputs& b,
                                           const batch::Comparison& comparison,
                                           const std::vector<MainMetric>& main) {
  std::vector<std::string> sentences;
  for (const MainMetric& m : main) {
    for (const batch::MetricComparison& c : comparison.metrics) {
      if (c.metric != m.name) continue;
      for (const batch::PolicyDifference& d : c.vs_baseline)
        sentences.push_back(
            m.name + ": " +
            batch::ChangeSentence(d.policy, m.subject, d.difference, b.bootstrap.confidence));
    }
  }
  return sentences;
}

// The differences the headline sentences state.
std::vector<batch::PairedDifference> HeadlineDifferences(const batch::Comparison& comparison,
                                                         const std::vector<MainMetric>& main) {
  std::vector<batch::PairedDifference> differences;
  for (const MainMetric& m : main)
    for (const batch::MetricComparison& c : comparison.metrics)
      if (c.metric == m.name)
        for (const batch::PolicyDifference& d : c.vs_baseline) differences.push_back(d.difference);
  return differences;
}

// The main metrics' table and the other metrics' (wall-clock metrics in
// neither).
void MetricTables(const BatchOutputs& b, const batch::Comparison& comparison,
                  const std::vector<MainMetric>& main, ReportContent* content) {
  const std::string level = Fmt(100.0 * b.bootstrap.confidence, "%.0f") + " % CI";
  const Row header = {"metric",
                      "policy",
                      "n",
                      "mean",
                      "median",
                      "sd",
                      "IQR",
                      "difference vs " + content->baseline + " [" + level + "]",
                      "change % [" + level + "]"};
  content->main_table = {header, {}};
  for (const MainMetric& m : main)
    for (const batch::MetricComparison& c : comparison.metrics)
      if (c.metric == m.name) AddMetricRows(c, m.name + " (" + m.unit + ")", &content->main_table);
  content->other_table = {header, {}};
  for (const batch::MetricComparison& c : comparison.metrics) {
    bool is_main = batch::IsWallClockMetric(c.metric);
    for (const MainMetric& m : main) is_main = is_main || m.name == c.metric;
    if (!is_main) AddMetricRows(c, c.metric, &content->other_table);
  }
}

Table FailuresTable(const BatchOutputs& b) {
  Table failures{{"seed", "policy", "status", "exit code", "reason (stderr tail)"}, {}};
  for (const BatchRun& r : b.runs) {
    if (r.summary) continue;
    std::string reason = r.reason;
    for (char& c : reason)
      if (c == '\n') c = ' ';
    failures.rows.push_back({std::to_string(r.seed), b.policies[r.policy].label, r.status,
                             std::to_string(r.exit_code), reason});
  }
  return failures;
}

Table MetaTable(const BatchOutputs& b) {
  const json& meta = b.meta;
  const auto get = [&](const char* key) { return meta.contains(key) ? meta[key] : json(); };
  Table meta_table{{"", ""}, {}};
  meta_table.rows = {
      {"mergemu git revision", MetaText(get("mergemu_git_revision"))},
      {"SUMO version", MetaText(get("sumo_version"))},
      {"config", MetaText(get("config"))},
      {"config hash", MetaText(get("config_hash"))},
      {"weights", MetaText(get("weights"))},
      {"weights hash", MetaText(get("weights_hash"))},
      {"seeds", SeedsText(get("seeds"))},
      {"policies (first: baseline)", MetaText(get("policies"))},
      {"shards", MetaText(get("shards"))},
      {"simulated time per run (s)", MetaText(get("duration_s"))},
      {"bootstrap", "percentile, paired resampling of seeds; " +
                        std::to_string(b.bootstrap.resamples) + " resamples, seed " +
                        std::to_string(b.bootstrap.seed) + ", confidence " +
                        Fmt(b.bootstrap.confidence)},
      {"wall time (s)", MetaText(get("wall_s"))},
      {"runs' own wall time, summed (s)", MetaText(get("runs_wall_s"))},
      {"plot seed", std::to_string(b.plot_seed)},
  };
  return meta_table;
}

// What the differences are taken against: the first policy, or in a penetration sweep the first
// policy at the same penetration.
std::string BaselineText(const std::vector<batch::PolicySpec>& policies) {
  const bool sweep = std::any_of(policies.begin(), policies.end(), [](const batch::PolicySpec& p) {
    return p.penetration.has_value();
  });
  if (!sweep) return policies.front().label;
  return policies.front().policy_label() + " at the same penetration";
}

ReportContent Content(const BatchOutputs& b, const batch::Comparison& comparison,
                      const PlotsResult& plots, const OutputsWritten& written) {
  const std::vector<MainMetric> main = MainMetrics(comparison);
  ReportContent content;
  content.baseline = BaselineText(b.policies);
  content.status_line =
      std::to_string(written.complete) + " of " + std::to_string(b.runs.size()) + " runs complete";
  if (written.not_complete > 0)
    content.status_line += "; " + std::to_string(written.not_complete) +
                           " not (listed under Failures; the statistics cover the complete ones)";
  content.sentences = HeadlineSentences(b, comparison, main);
  content.few_seeds = batch::FewSeedsWarning(HeadlineDifferences(comparison, main));
  MetricTables(b, comparison, main, &content);
  content.failures = FailuresTable(b);
  content.meta_table = MetaTable(b);
  if (plots.meta.contains("merge_choice"))
    content.choice = "Merge shown: " + plots.meta["merge_vehicle"].get<std::string>() +
                     ", chosen as the " + plots.meta["merge_choice"].get<std::string>() +
                     " (same seed, same demand, so the same vehicle merges under every "
                     "policy; "
                     "its leader and follower are each policy's own).";
  return content;
}

std::string ReportMarkdown(const BatchOutputs& b, const ReportContent& c,
                           const PlotsResult& plots) {
  std::ostringstream md;
  md << "# mergemu batch report\n\n";
  if (!b.partial_reason.empty()) md << "**Partial:** " << b.partial_reason << "\n\n";
  md << c.status_line << ".\n\n";
  if (!c.few_seeds.empty()) md << "**" << c.few_seeds << "**\n\n";
  for (const std::string& s : c.sentences) md << "- " << s << "\n";
  md << "\n## Main metrics\n\n"
     << (c.main_table.rows.empty() ? "None.\n" : Markdown(c.main_table))
     << "\nDifferences are paired by seed (policy minus " << c.baseline
     << "), with seeded percentile-bootstrap intervals.\n\n## Plots\n\n";
  if (!plots.note.empty()) md << "*" << plots.note << "*\n\n";
  for (const Figure& f : plots.figures) {
    md << "### " << f.title << "\n\n";
    if (f.drawn) {
      md << "![" << f.title << "](plots/" << f.name << ".png)\n\n"
         << f.caption << " SVG: [plots/" << f.name << ".svg](plots/" << f.name << ".svg).\n\n";
    } else {
      md << "*Absent: " << f.absent_reason << ".*\n\n";
    }
  }
  if (!c.choice.empty()) md << c.choice << "\n\n";
  md << "## Other metrics\n\n"
     << (c.other_table.rows.empty() ? "None.\n" : Markdown(c.other_table))
     << "\nWall-clock metrics (wall_s, *_us_per_step, steps_per_second) are in "
        "comparison.json "
        "and runs.csv only.\n\n## Failures\n\n"
     << (c.failures.rows.empty() ? "None.\n" : Markdown(c.failures)) << "\n## Metadata\n\n"
     << Markdown(c.meta_table);
  return md.str();
}

// Self-contained: the figures' PNGs inlined.
std::string ReportHtml(const BatchOutputs& b, const ReportContent& c, const PlotsResult& plots,
                       const fs::path& out_dir) {
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta "
          "charset=\"utf-8\">\n"
       << "<title>mergemu batch report</title>\n<style>\n"
       << "body{font-family:sans-serif;max-width:1400px;margin:2em "
          "auto;padding:0 1em}\n"
       << "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid "
          "#bbb;padding:2px "
          "6px;text-align:right}td:first-child,td:nth-child(2){text-align:left}"
          "\n"
       << "img{max-width:100%}.partial{color:#a00;font-weight:bold}\n</"
          "style>\n</head>\n<body>\n"
       << "<h1>mergemu batch report</h1>\n";
  if (!b.partial_reason.empty())
    html << "<p class=\"partial\">Partial: " << Escape(b.partial_reason) << "</p>\n";
  html << "<p>" << Escape(c.status_line) << ".</p>\n";
  if (!c.few_seeds.empty()) html << "<p class=\"partial\">" << Escape(c.few_seeds) << "</p>\n";
  html << "<ul>\n";
  for (const std::string& s : c.sentences) html << "<li>" << Escape(s) << "</li>\n";
  html << "</ul>\n<h2>Main metrics</h2>\n"
       << Html(c.main_table) << "<p>Differences are paired by seed (policy minus "
       << Escape(c.baseline)
       << "), with seeded percentile-bootstrap intervals.</p>\n<h2>Plots</h2>\n";
  if (!plots.note.empty()) html << "<p><em>" << Escape(plots.note) << "</em></p>\n";
  for (const Figure& f : plots.figures) {
    html << "<h3>" << Escape(f.title) << "</h3>\n";
    if (f.drawn) {
      html << "<figure><img alt=\"" << Escape(f.title) << "\" src=\"data:image/png;base64,"
           << Base64(ReadBytes(out_dir / "plots" / (f.name + ".png"))) << "\">\n<figcaption>"
           << Escape(f.caption) << "</figcaption></figure>\n";
    } else {
      html << "<p><em>Absent: " << Escape(f.absent_reason) << ".</em></p>\n";
    }
  }
  if (!c.choice.empty()) html << "<p>" << Escape(c.choice) << "</p>\n";
  html << "<h2>Other metrics</h2>\n"
       << Html(c.other_table) << "<h2>Failures</h2>\n"
       << (c.failures.rows.empty() ? "<p>None.</p>\n" : Html(c.failures)) << "<h2>Metadata</h2>\n"
       << Html(c.meta_table) << "</body>\n</html>\n";
  return html.str();
}

}  // namespace

void WriteReport(const BatchOutputs& b, const batch::Comparison& comparison,
                 const PlotsResult& plots, const OutputsWritten& written, const fs::path& out_dir) {
  const ReportContent content = Content(b, comparison, plots, written);
  config::WriteFileAtomically((out_dir / "report.md").string(), ReportMarkdown(b, content, plots));
  config::WriteFileAtomically((out_dir / "report.html").string(),
                              ReportHtml(b, content, plots, out_dir));
}

}  // namespace mergemu::cli
