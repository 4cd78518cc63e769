// DIR/report.md and DIR/report.html: the headline sentences, the comparison tables, the figures
// (linked from the Markdown, inline as base64 PNG data URIs in the HTML page), the runs that did
// not complete and the batch's metadata. Both written atomically.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "mergemu/batch/statistics.hpp"
#include "report_outputs.hpp"
#include "report_plots.hpp"

namespace mergemu::cli {

// The cautions the report opens with (e.g. intervals over fewer than 10 paired seeds), also
// listed under "warnings" in comparison.json.
[[nodiscard]] std::vector<std::string> ReportWarnings(const batch::Comparison& comparison);

void WriteReport(const BatchOutputs& batch, const batch::Comparison& comparison,
                 const PlotsResult& plots, const OutputsWritten& written,
                 const std::filesystem::path& out_dir);

}  // namespace mergemu::cli
