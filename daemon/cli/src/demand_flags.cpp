#include "demand_flags.hpp"

#include <charconv>

#include "args.hpp"
#include "mergemu/config/bounded_file.hpp"
#include "mergemu/config/demand.hpp"

namespace mergemu::cli {

double ParseFlowFlag(const std::string& flag, const std::string& text) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  // from_chars reads "nan" and "inf" too, which are then refused as not finite.
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  const std::string source = "--" + flag;
  if (ec != std::errc() || ptr != end) {
    throw UsageError(source + " = " + config::Excerpt(text, config::kQuotedLimitBytes / 2) +
                     ": expected a rate in veh/s (a finite number >= 0)");
  }
  if (const auto error = config::CheckFlowRate(source, v)) throw UsageError(error->Message());
  return v;
}

}  // namespace mergemu::cli
