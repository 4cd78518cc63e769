#include "mergemu/batch/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <utility>

namespace mergemu::batch {
namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string Format(double v, const char* format) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, v);
  const std::string text = buffer;
  // "-0.0" says a sign the rounded value does not have.
  if (text.find_first_of("123456789") == std::string::npos && text[0] == '-') return text.substr(1);
  return text;
}

// The first metric, in name order, on which two complete copies of a run differ.
std::optional<std::string> FirstDifference(const RunResult& a, const RunResult& b) {
  std::map<std::string, std::pair<std::optional<double>, std::optional<double>>> values;
  for (const auto& [name, v] : a.metrics)
    if (!IsWallClockMetric(name)) values[name].first = v;
  for (const auto& [name, v] : b.metrics)
    if (!IsWallClockMetric(name)) values[name].second = v;
  for (const auto& [name, pair] : values) {
    const auto& [x, y] = pair;
    const bool same = x && y && (*x == *y || (std::isnan(*x) && std::isnan(*y)));
    if (!same) return name;
  }
  return std::nullopt;
}

std::string ValueText(const RunResult& r, const std::string& metric) {
  const auto it = r.metrics.find(metric);
  return it == r.metrics.end() ? "absent" : Format(it->second, "%.17g");
}

}  // namespace

bool IsWallClockMetric(const std::string& name) {
  return name == "wall_s" || EndsWith(name, "_wall_s") || EndsWith(name, "_us_per_step") ||
         name == "steps_per_second";
}

std::optional<std::vector<std::size_t>> Deduplicate(const std::vector<RunResult>& runs,
                                                    const std::vector<std::string>& sources,
                                                    const std::vector<std::string>& policies,
                                                    std::string* message) {
  const auto policy_index = [&](const std::string& p) {
    return static_cast<std::size_t>(std::find(policies.begin(), policies.end(), p) -
                                    policies.begin());
  };
  std::map<std::pair<std::uint64_t, std::size_t>, std::size_t> chosen;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunResult& r = runs[k];
    const auto [it, inserted] = chosen.emplace(std::make_pair(r.seed, policy_index(r.policy)), k);
    if (inserted) continue;
    const RunResult& kept = runs[it->second];
    if (kept.complete && r.complete) {
      if (const auto metric = FirstDifference(kept, r)) {
        *message = "seed " + std::to_string(r.seed) + " policy " + r.policy +
                   " appears twice with different results: " + *metric + " = " +
                   ValueText(kept, *metric) + " in " + sources[it->second] + ", " +
                   ValueText(r, *metric) + " in " + sources[k];
        return std::nullopt;
      }
    } else if (r.complete) {
      it->second = k;
    }
  }
  std::vector<std::size_t> indices;
  for (const auto& [key, k] : chosen) indices.push_back(k);
  return indices;
}

std::optional<std::size_t> LargestPeakMerge(const std::vector<double>& peak_abs_accel_after_mps2) {
  std::optional<std::size_t> best;
  for (std::size_t i = 0; i < peak_abs_accel_after_mps2.size(); ++i) {
    const double v = peak_abs_accel_after_mps2[i];
    if (std::isfinite(v) && (!best || v > peak_abs_accel_after_mps2[*best])) best = i;
  }
  return best;
}

std::string ChangeSentence(const std::string& policy, const std::string& subject,
                           const PairedDifference& d, double confidence) {
  const std::string level = Format(100.0 * confidence, "%.0f");
  if (d.status != PairedStatus::kOk || !std::isfinite(d.relative_difference)) {
    return "The change of " + subject + " under " + policy +
           " cannot be stated: " + (d.message.empty() ? "the baseline mean is 0" : d.message) + ".";
  }
  if (d.mean_difference == 0.0 && d.ci_low == 0.0 && d.ci_high == 0.0) {
    return policy + " leaves " + subject + " unchanged (equal in each of " +
           std::to_string(d.pairs) + " paired seed" + (d.pairs == 1 ? "" : "s") + ").";
  }
  const bool lower = d.relative_difference < 0.0;
  const double sign = lower ? -100.0 : 100.0;
  double lo = sign * d.relative_ci_low;
  double hi = sign * d.relative_ci_high;
  if (lo > hi) std::swap(lo, hi);
  const std::string interval =
      std::isfinite(lo) && std::isfinite(hi)
          ? level + " % CI [" + Format(lo, "%.1f") + " %, " + Format(hi, "%.1f") + " %]"
          : "no interval: a resampled baseline mean was 0";
  std::string sentence = policy + (lower ? " lowers " : " raises ") + subject + " by " +
                         Format(sign * d.relative_difference, "%.1f") + " % (" + interval + ", " +
                         std::to_string(d.pairs) + " paired seed" + (d.pairs == 1 ? "" : "s") + ")";
  if (std::isfinite(d.relative_ci_low) && d.relative_ci_low <= 0.0 && d.relative_ci_high >= 0.0)
    sentence += "; the interval includes no change";
  return sentence + ".";
}

std::string FewSeedsWarning(const std::vector<PairedDifference>& differences) {
  std::size_t with_interval = 0;
  std::size_t few = 0;
  std::size_t fewest = 0;
  for (const PairedDifference& d : differences) {
    if (d.status != PairedStatus::kOk || !std::isfinite(d.ci_low) || !std::isfinite(d.ci_high))
      continue;
    ++with_interval;
    if (d.pairs >= kMinPairedSeeds) continue;
    fewest = few == 0 ? d.pairs : std::min(fewest, d.pairs);
    ++few;
  }
  if (few == 0) return "";
  return "Warning: " + std::to_string(few) + " of the " + std::to_string(with_interval) +
         " intervals rest on fewer than " + std::to_string(kMinPairedSeeds) +
         " paired seeds (the fewest: " + std::to_string(fewest) +
         "); a percentile bootstrap over so few seeds understates the uncertainty, so read them "
         "as indications and run more seeds for a comparison.";
}

std::optional<AxisRange> WidenedRange(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo) return std::nullopt;
  const double span =
      std::max(kMinRelativeSpan * std::max(std::abs(lo), std::abs(hi)), kMinAbsoluteSpan);
  if (hi - lo >= span) return std::nullopt;
  const double centre = 0.5 * (lo + hi);
  return AxisRange{centre - 0.5 * span, centre + 0.5 * span};
}

}  // namespace mergemu::batch
