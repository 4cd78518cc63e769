// What every figure of the batch report shares: the Figure record, running gnuplot as a child
// process on a script in DIR/plots/, and the pieces of a script (quoting, numbers, colours, one
// loop drawing NAME.png and NAME.svg from the same commands, axis ranges that do not magnify
// nothing).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace mergemu::cli {

struct Figure {
  std::string name;  // plots/<name>.png and plots/<name>.svg.
  std::string title;
  std::string caption;
  bool drawn{false};  // Scripted; after RunGnuplot: both files exist and are not empty.
  std::string absent_reason;
};

enum class GnuplotOutcome { kOk, kMissing, kFailed };

// Runs `gnuplot SCRIPT` (or $MERGEMU_GNUPLOT) in the script's directory with its output
// appended to LOG, and waits for it.
[[nodiscard]] GnuplotOutcome RunGnuplot(const std::filesystem::path& script,
                                        const std::filesystem::path& log);

// A gnuplot single-quoted string.
[[nodiscard]] std::string Quote(const std::string& text);
// A number for a script or data file; "?" (gnuplot's missing value here) when not finite.
[[nodiscard]] std::string Num(double v);
[[nodiscard]] std::string Colour(std::size_t i);

// The preamble of a script that draws NAME.png and NAME.svg from the same commands; the
// script ends with kCloseLoop.
[[nodiscard]] std::string OpenLoop(const std::string& name, int width_px, int height_px);
inline constexpr const char* kCloseLoop = "  set output\n}\n";

// An axis range around data in [lo, hi]: at least `min_span` wide (centred on the data), so
// that near-constant data (a merge gap of 1.99974 to 1.9999 s) is drawn flat rather than as
// spread, then padded by `pad` of the span on each side. Non-finite lo or hi: [0, min_span].
struct AxisRange {
  double lo{0.0};
  double hi{1.0};
};
[[nodiscard]] AxisRange PaddedRange(double lo, double hi, double min_span, double pad = 0.08);
// "set yrange [lo:hi]" for a script.
[[nodiscard]] std::string YRange(const AxisRange& r);

}  // namespace mergemu::cli
